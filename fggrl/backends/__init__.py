"""Robot backends: the simulated robot and the serial robot behind one small interface."""
