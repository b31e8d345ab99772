import dataclasses

import pytest
from hypothesis import settings

from fggrl.model.tables import build_tables
from fggrl.specs.robot import load_robot

# Property tests judge behaviour, never speed: no per-example deadline (on a loaded machine a fast
# example can be slow, and hypothesis would call that flaky); a failure prints the blob that replays it.
settings.register_profile("fggrl", deadline=None, print_blob=True)
settings.load_profile("fggrl")


def pytest_configure(config):
    """Under pytest-xdist (the README's ``-n auto``), the controller has the episode kernel compiled, or found
    in the cache, before the workers start: no two workers compile it at once, and no test's stderr holds the
    "compiling" line because it happened to run first on its worker."""
    if getattr(config.option, "numprocesses", None) and not hasattr(config, "workerinput"):
        from fggrl.episode import Setup
        from fggrl.kernel.learner import warm_up
        from fggrl.kernel.run import load_compiled
        from fggrl.runtime.models import compiled

        setup = Setup.load()
        load_compiled(setup, compiled())
        warm_up(setup)


@pytest.fixture(scope="session")
def installed(tmp_path_factory):
    """A plain install of the checkout (tests/plain_install.py), built afresh once a session."""
    from plain_install import build, stable_folder

    return build(stable_folder() / "site", tmp_path_factory.mktemp("build"))


@pytest.fixture(scope="session")
def robot():
    return load_robot()


@pytest.fixture(scope="module")
def specs():
    """The shipped hardware spec and its [physics] table (the physics tests; they skip without mujoco)."""
    from fggrl.hardware.spec import load_physics

    return load_physics()


@pytest.fixture(scope="module")
def physics(robot, specs):
    """The MuJoCo robot built from ``specs``."""
    from fggrl.physics.robot import PhysicsRobot

    return PhysicsRobot(robot, *specs, seed=0)


@pytest.fixture(scope="session")
def tables(robot):
    return build_tables(robot)


@pytest.fixture(scope="session")
def hw():
    """The shipped hardware spec with short moves, so that an iteration on the virtual robot takes ~0.2 s."""
    from fggrl.hardware import load_hardware

    h = load_hardware()
    return dataclasses.replace(
        h, moves=dataclasses.replace(h.moves, swing_ms=15, touchdown_ms=15, lift_ms=15, retract_ms=20, settle_ms=120),
        serial=dataclasses.replace(h.serial, poll_ms=5, reply_timeout_ms=150, version_timeout_ms=300,
                                   move_timeout_ms=300),
        stand_up=tuple(dataclasses.replace(p, ms=15) for p in h.stand_up),
        virtual=dataclasses.replace(h.virtual, tip_ms=80))


@pytest.fixture
def fast_hardware_file(tmp_path):
    """``make(on_stop=...)``: the shipped hardware spec as a file with moves of a few ms (for `fggrl run`)."""
    import re

    from fggrl.hardware import load_hardware

    def make(on_stop: str = "hold") -> str:
        text = open(load_hardware().source).read()
        text = re.sub(r"(?m)^((?:swing|touchdown|lift|retract|settle)_ms\s*=\s*)\d+", r"\g<1>20", text)
        text = re.sub(r"(?m)^(ms\s*=\s*)\d+", r"\g<1>20", text)
        text = re.sub(r"(?m)^(tip_ms\s*=\s*)\d+", r"\g<1>10", text)
        text = re.sub(r'(?m)^on_stop\s*=\s*"\w+"', f'on_stop = "{on_stop}"', text)
        path = tmp_path / f"fast-hardware-{on_stop}.toml"
        path.write_text(text)
        return str(path)

    return make


SHORT_EXPERIMENT = """\
name = "short"
description = "six legs at two speeds, then five legs: every kind of step in 40 steps"
robot = "ea308.toml"
learning = "learning.toml"
epochs = [
    { name = "A", steps = 12, speed = 1 },
    { name = "B", steps = 8, speed = 4 },
    { name = "E", steps = 20, speed = 1, deficient_legs = [6], keep_speed_until_first_fall = true },
]
"""


@pytest.fixture(scope="session")
def short_log(tmp_path_factory):
    """A 40-step simulated run (seed 4) with a speed change, falls and resets, for the evidence tests."""
    from fggrl.cli import main

    d = tmp_path_factory.mktemp("short")
    (d / "short.toml").write_text(SHORT_EXPERIMENT)
    out = d / "short.mcap"
    assert main(["run", "--experiment", str(d / "short.toml"), "--seed", "4", "--out", str(out), "--no-plot"]) == 0
    return out


@pytest.fixture(scope="session")
def chunked_log(tmp_path_factory):
    """Table 1, seed 3, rewritten with chunks closed by size only (16 KB), never by the flush thread's
    clock: where a cut of the file falls, and so what a reader recovers from it, is the same every time."""
    from fggrl.cli import main
    from fggrl.log import LogWriter
    from fggrl.log.reader import read_log

    d = tmp_path_factory.mktemp("chunked")
    assert main(["run", "--seed", "3", "--out", str(d / "run.mcap"), "--no-plot"]) == 0
    contents = read_log(d / "run.mcap")
    out = d / "chunked.mcap"
    with LogWriter(out, metadata=dict(contents.metadata), chunk_size=16 * 1024, flush_interval=3600) as w:
        for name, attachment in contents.attachments.items():
            w.attach(name, attachment.data, attachment.media_type)
        for topic, ns, message in contents.messages:
            w.write(topic, message, ns)
    return out
