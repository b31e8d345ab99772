"""A five-legged learning episode on the serial backend against the virtual SSC-32 robot.

With leg 6 disabled on the virtual robot, the real-robot path must fall exactly where the simulated
robot predicts, so the episode equals the batch engine's for the same seed; its log passes
``fggrl check`` and replays against the simulated robot. A virtual robot whose legs all work,
while the model expects leg 6 to fail, shows up as falls that differ from the model's.
"""


import pytest

from fggrl.audit.check import check_contents
from fggrl.audit.replay import replay_contents
from fggrl.backends.serial import SerialBackend
from reference import run_episode as batch_episode
from fggrl.episode import Setup
from fggrl.hardware.virtual import VirtualRobotServer, VirtualSSC32
from fggrl.log.reader import read_log
from fggrl.runtime.recorder import Recorder, open_log, run_event
from fggrl.runtime.runner import run_episode
from fggrl.runtime.models import load_machines

FIVE = """name = "five-short"
robot = "ea308.toml"
learning = "learning.toml"
[[epochs]]
name = "E"
steps = 10
speed = 1
deficient_legs = [6]
success = { kind = "five-legged-stable", last_steps = 5 }
"""


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    spec = tmp_path_factory.mktemp("exp") / "five.toml"
    spec.write_text(FIVE)
    return Setup.load(spec)


def serial_run(setup, hw, seed, disabled, path):
    server = VirtualRobotServer(VirtualSSC32(setup.robot, hw, disabled_legs=disabled))
    url = server.start()
    machines = load_machines()
    try:
        with open_log(path, setup, machines, seed=seed, command="test", backend="serial") as writer:
            rec = Recorder(writer)
            backend = SerialBackend(setup.robot, hw, url, events=rec)
            run_event(rec, "start", "test")
            try:
                records = run_episode(setup, seed, backend=backend, recorder=rec, machines=machines)
            finally:
                backend.close()
            run_event(rec, "end", "test")  # a complete log ends its run, as fggrl run does
            return records
    finally:
        server.stop()


def test_virtual_robot_falls_where_the_model_predicts(setup, hw, tmp_path):
    seed = 4
    log = tmp_path / "serial.mcap"
    records = serial_run(setup, hw, seed, (6,), log)
    assert sum(r.falls for r in records) > 0
    assert records == batch_episode(setup, seed)
    contents = read_log(log)
    assert contents.complete and any(t == "/fggrl/serial" for t, _, _ in contents.messages)
    assert check_contents(contents).ok
    report = replay_contents(contents, "sim")
    assert report.identical and report.fall_differences == []


def test_replay_reports_where_the_real_robot_fell_differently(setup, hw, tmp_path):
    log = tmp_path / "serial-all-legs.mcap"
    records = serial_run(setup, hw, 4, (), log)  # every leg works, the experiment says leg 6 fails
    report = replay_contents(read_log(log), "sim")
    assert report.identical
    assert report.fall_differences, "the model predicts falls that a robot on six legs never has"
    assert all(fell is False and predicted is True for *_, fell, predicted in report.fall_differences)
    assert sum(r.falls for r in records) == 0


def test_fggrl_replay_of_a_serial_log_needs_no_option(setup, hw, tmp_path, capsys):
    """As --help says: the default replays a serial run on the simulated robot, with the falls it had."""
    from fggrl.cli import main

    log = tmp_path / "serial-all-legs.mcap"
    serial_run(setup, hw, 4, (), log)
    assert main(["replay", str(log)]) == 0
    out = capsys.readouterr().out
    assert "replay identical" in out and "the serial robot's falls differ from the model's" in out
