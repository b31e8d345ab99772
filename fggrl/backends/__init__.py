"""Robot backends: the simulated robot, the serial robot and the MuJoCo robot behind one small interface."""

BACKENDS = ("sim", "serial", "mujoco")  # what ``fggrl run --backend`` takes, and a log's metadata names
