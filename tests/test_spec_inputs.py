"""Hostile specs (issue 11): every one is refused at load time in one line naming the file and the key,
exit code 2, never a traceback, never a hang: non-finite or out-of-range numbers, sets with repeats,
values that would livelock free state generation or eat the memory, paths that are not regular files."""

import os
import re

import pytest

from fggrl.cli import main
from fggrl.errors import SpecError
from fggrl.specs import learning as learning_spec
from fggrl.specs.paths import SPECS_DIR
from fggrl.specs.schema import MAX_BYTES, MAX_DEPTH
from work import no_work

ROBOT = (SPECS_DIR / "ea308.toml").read_text()
LEARNING = (SPECS_DIR / "learning.toml").read_text()
EXPERIMENT = (SPECS_DIR / "experiments" / "paper-table1.toml").read_text()
HARDWARE = (SPECS_DIR / "ea308-hardware.toml").read_text()


def sub(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


def one_line_error(capsys, argv, path, key: str, expect: str) -> None:
    with no_work():  # refused at load time, not after running
        code = main(argv)
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert str(path) in err and expect in err, err
    if key:
        assert f": {key}: " in err, err


def cli_for(kind: str, path, tmp_path) -> list[str]:
    if kind == "robot":
        return ["verify", "--robot", str(path), "--no-hardware"]
    if kind == "hardware":
        return ["verify", "--hardware", str(path)]
    return ["run", f"--{kind}", str(path), "--steps", "1", "--no-plot", "--out", str(tmp_path / "run.mcap")]


CASES = {  # name: (spec kind, edit, key, what the line says)
    # item 6: finite numbers, in range
    "robot-nan-margin": ("robot", lambda t: sub(t, "min_margin_cm = 2.0", "min_margin_cm = nan"),
                         "min_margin_cm", "expected a finite number, got nan"),
    "robot-inf-leg": ("robot", lambda t: sub(t, "x_cm = -10.0", "x_cm = -inf"), "legs[0].x_cm", "finite"),
    "robot-huge-unit": ("robot", lambda t: sub(t, "unit_cm = 2.0", "unit_cm = 1e300"), "unit_cm", "<= 10000.0"),
    "robot-400-digits": ("robot", lambda t: sub(t, "unit_cm = 2.0", "unit_cm = " + "9" * 400), "unit_cm",
                         "expected a number of at most"),
    "robot-zero-nominal": ("robot", lambda t: sub(t, "nominal_margin_cm = 7.0", "nominal_margin_cm = 0.0"),
                           "nominal_margin_cm", "expected a value >= 1e-06"),
    "robot-negative-minimum": ("robot", lambda t: sub(t, "min_margin_cm = 2.0", "min_margin_cm = -1.0"),
                               "min_margin_cm", "expected a value >= 0.0"),
    "robot-400-digit-name": ("robot", lambda t: sub(t, 'name = "Robot-EA308"', "name = " + "9" * 400), "name",
                             "expected a string, got 9999999999999999999999999999999999999999... (400 characters)"),
    "robot-newline-key": ("robot", lambda t: sub(t, "unit_cm = 2.0", 'unit_cm = 2.0\n"a\\nb\\u001b[2J" = 1'),
                          "a\\nb\\x1b[2J", "unknown key"),
    "hardware-huge-servo-gain": ("hardware", lambda t: sub(t, "us_per_rad = 636.6", "us_per_rad = 1e9"),
                                 "legs[0].coxa.us_per_rad", "expected a value <= 100000.0"),
    "experiment-name-with-path": ("experiment", lambda t: sub(t, 'name = "paper-table1"', 'name = "../../x"'),
                                  "name", "it names the run's log"),
    "epoch-name-with-dot": ("experiment", lambda t: sub(t, 'name = "A"', 'name = "A.1"'), "epochs[0].name",
                            "a sweep key"),
    "experiment-negative-margin": ("experiment", lambda t: sub(t, "margin_cm = 6.0", "margin_cm = -6.0"),
                                   "epochs[0].success.margin_cm", "expected a value >= 0.0"),
    "learning-nan": ("learning", lambda t: sub(t, "evaporation = 0.9 ", "evaporation = nan "),
                     "utilities.evaporation", "finite"),
    "learning-nan-in-list": ("learning", lambda t: sub(t, "[0.2, 0.3, 0.4, 0.5, 0.6]", "[0.2, 0.3, nan, 0.5, 0.6]"),
                             "fsg.lift_probability[2]", "finite"),
    "learning-rate-1e308": ("learning", lambda t: sub(t, "learning_rate = 0.8", "learning_rate = 1e308"),
                            "utilities.learning_rate", "expected a value <= 1.0"),
    "learning-rate-zero": ("learning", lambda t: sub(t, "learning_rate = 0.8", "learning_rate = 0.0"),
                           "utilities.learning_rate", "must be above 0"),
    "history-overflows-weights": ("learning", lambda t: sub(sub(t, "learning_rate = 0.8", "learning_rate = 0.1"),
                                                           "history = 5 ", "history = 400 "),
                                  "utilities.history", "overflows"),
    "reward-huge": ("learning", lambda t: sub(t, "give_up = -1.5", "give_up = -1e300"), "reward.give_up", "expected a value >= -1000000.0"),
    "hardware-nan-servo": ("hardware", lambda t: sub(t, "us_per_rad = 636.6", "us_per_rad = nan"),
                           "legs[0].coxa.us_per_rad", "finite"),
    "hardware-hour-timeout": ("hardware", lambda t: sub(t, "reply_timeout_ms = 200", "reply_timeout_ms = 3600000"),
                              "serial.reply_timeout_ms", "a hang"),
    "hardware-endless-stand-up": ("hardware", lambda t: t + "".join(
        f'[[stand_up]]\nname = "p{i}"\nstate = "target"\nms = 65535\n' for i in range(20)),
        "stand_up", "expected 1..16 entries, got 23"),
    "hardware-joint-limit-angle": ("hardware", lambda t: re.sub(r"coxa = \[[^\]]*\]", "coxa = [-1e9, 90.0]", t, 1),
                                   "joint_limits_deg.coxa[0]", "expected a value >= -360.0"),
    "experiment-repeated-leg": ("experiment", lambda t: sub(t, "deficient_legs = [6]", "deficient_legs = [6, 6]"),
                                "epochs[4].deficient_legs[1]", "leg 6 is listed twice"),
    "experiment-six-deficient": ("experiment", lambda t: sub(t, "deficient_legs = [6]",
                                                             "deficient_legs = [1, 2, 3, 4, 5, 6]"),
                                 "epochs[4].deficient_legs", "at most 1 leg can be deficient"),
    "experiment-nan-margin": ("experiment", lambda t: sub(t, "margin_cm = 6.0", "margin_cm = nan"),
                              "epochs[0].success.margin_cm", "finite"),
    "experiment-bool-success": ("experiment", lambda t: sub(t, "A = 891", "A = true"), "paper.success.A",
                                "expected a count of episodes"),
    # item 5: what cannot work, or only slowly
    "lift-all-zero": ("learning", lambda t: sub(t, "[0.2, 0.3, 0.4, 0.5, 0.6]", "[0, 0, 0, 0, 0]"),
                      "fsg.lift_probability[0]", "bounded time"),
    "lift-zero-at-5": ("learning", lambda t: sub(t, "[0.2, 0.3, 0.4, 0.5, 0.6]", "[0.2, 0.3, 0.4, 0.5, 0]"),
                       "fsg.lift_probability[4]", "bounded time"),
    "restore-1e-9": ("learning", lambda t: sub(t, "restore_probability = 0.5", "restore_probability = 1e-9"),
                     "fsg.restore_probability", "restore probability >= 0.1 to end in bounded time"),
    "history-1e12": ("learning", lambda t: sub(t, "history = 5 ", "history = 1000000000000 "),
                     "utilities.history", "expected a value <= 1000"),
    "attempts-1e9": ("learning", lambda t: sub(t, "attempts = 3", "attempts = 1000000000"),
                     "five_legged.attempts", "expected a value <= 100"),
    "epoch-1e18-steps": ("experiment", lambda t: sub(t, "steps = 100  ", "steps = 1000000000000000000  "),
                         "epochs[0].steps", "expected a value <= 1000000"),
    "experiment-too-long": ("experiment", lambda t: t.replace("steps = 100  ", "steps = 999999  "),
                            "epochs", "an experiment has at most 1000000"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_hostile_spec_value_is_one_line(tmp_path, capsys, case):
    kind, edit, key, expect = CASES[case]
    text = {"robot": ROBOT, "learning": LEARNING, "experiment": EXPERIMENT, "hardware": HARDWARE}[kind]
    bad = tmp_path / f"{kind}.toml"
    bad.write_text(edit(text))
    if kind == "experiment":  # the experiment names its robot and learning specs relative to its folder
        for name in ("ea308.toml", "learning.toml"):
            (tmp_path / name).write_text((SPECS_DIR / name).read_text())
    one_line_error(capsys, cli_for(kind, bad, tmp_path), bad, key, expect)


def _fifo(tmp_path):
    p = tmp_path / "fifo.toml"
    os.mkfifo(p)
    return p


def _loop(tmp_path):
    a, b = tmp_path / "a.toml", tmp_path / "b.toml"
    a.symlink_to(b)
    b.symlink_to(a)
    return a


def _write(name, text):
    def make(tmp_path):
        p = tmp_path / name
        p.write_text(text)
        return p
    return make


PATHS = {  # name: (make the path, what the line says)
    "fifo": (_fifo, "not a regular file"),
    "dev-zero": (lambda tmp_path: "/dev/zero", "not a regular file"),
    "directory": (lambda tmp_path: tmp_path, "is a directory"),
    "symlink-loop": (_loop, "cannot open (too many levels of symbolic links)"),
    "missing": (lambda tmp_path: tmp_path / "nope.toml", "no such file"),
    "deep-nesting": (_write("deep.toml", "a = " + "[" * 100_000 + "]" * 100_000), f"deeper than {MAX_DEPTH}"),
    "nesting-past-the-bound": (_write("deep.toml", "a = " + "[" * (MAX_DEPTH + 1) + "]" * (MAX_DEPTH + 1)),
                               f"deeper than {MAX_DEPTH}"),
    "deep-tables": (_write("deep.toml", "a = " + "{b = " * 5000 + "1" + "}" * 5000), f"deeper than {MAX_DEPTH}"),
    "5000-digits": (_write("big.toml", "unit_cm = " + "9" * 5000), "not valid TOML (Exceeds the limit"),
    "huge-file": (_write("huge.toml", "# " + "x" * MAX_BYTES + "\n"), f"larger than {MAX_BYTES} bytes"),
    "binary": (lambda tmp_path: (tmp_path / "bin.toml").write_bytes(b"\xff\xfe\x00") and tmp_path / "bin.toml",
               "not a text file"),
}


def _loaders():
    from fggrl.batch.sweep import load_sweep
    from fggrl.hardware import load_hardware
    from fggrl.runtime.models import load_machine
    from fggrl.specs.experiment import load_experiment
    from fggrl.specs.robot import load_robot

    return {"robot": load_robot, "learning": learning_spec.load_learning, "experiment": load_experiment,
            "hardware": load_hardware, "sweep": load_sweep, "machine": load_machine}


@pytest.mark.parametrize("case", sorted(PATHS))
def test_spec_path_that_is_no_spec_is_one_line(tmp_path, capsys, case):
    make, expect = PATHS[case]
    path = make(tmp_path)
    one_line_error(capsys, cli_for("robot", path, tmp_path), path, "", expect)


@pytest.mark.parametrize("case", sorted(PATHS))
@pytest.mark.parametrize("kind", ["robot", "learning", "experiment", "hardware", "sweep", "machine"])
def test_every_loader_refuses_a_path_that_is_no_spec(tmp_path, case, kind):
    make, expect = PATHS[case]
    path = make(tmp_path)
    with pytest.raises(SpecError) as err:  # (a loader that waited on the FIFO for a writer would hang here)
        _loaders()[kind](path)
    msg = str(err.value)
    assert msg.startswith(str(path)) and expect in msg and "\n" not in msg, msg


@pytest.mark.parametrize("case", ["fifo", "symlink-loop", "deep-nesting", "huge-file"])
def test_machine_path_that_is_no_spec_is_one_line(tmp_path, capsys, case):
    make, expect = PATHS[case]
    path = make(tmp_path)
    one_line_error(capsys, ["machines", "show", str(path)], path, "", expect)


def test_machines_option_names_a_folder(tmp_path, capsys):
    leg = SPECS_DIR.parent / "machines" / "leg.toml"
    code = main(["run", "--machines", str(leg), "--steps", "1", "--no-plot", "--out", str(tmp_path / "r.mcap")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "not a folder" in err and not (tmp_path / "r.mcap").exists()


@pytest.mark.parametrize("where,expect", [("/etc/passwd", "not a folder"), ("/proc/none/x", "cannot create")])
def test_plots_folder_is_checked_before_the_run(capsys, where, expect):
    with no_work():  # refused before 50 episodes run
        code = main(["montecarlo", "--episodes", "50", "--jobs", "1", "--plots", where])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and expect in err and where in err


def test_sweep_out_folder_is_checked_before_the_run(capsys):
    code = main(["sweep", str(SPECS_DIR / "sweeps" / "paper-readings.toml"), "--episodes", "50", "--jobs", "1",
                 "--out", "/etc/passwd"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "--out /etc/passwd: not a folder" in err


def test_any_os_error_is_one_line(tmp_path, capsys):
    (tmp_path / "a-file").write_text("a file where the log's folder would be")
    out = tmp_path / "a-file" / "run.mcap"  # a missing folder is made; one under a file cannot be
    code = main(["run", "--steps", "1", "--no-plot", "--out", str(out)])
    err = capsys.readouterr().err
    assert code != 0 and err.count("\n") == 1 and "Traceback" not in err and "a-file" in err
    assert not out.exists()


def test_fsg_at_the_floor_ends_in_bounded_time(tables):
    """The floor of learning.FSG_FLOOR: from sampled good states at every speed, free state generation with
    every probability at the floor ends within a bounded number of cycles (at 0.01 it takes ~10^6)."""
    import numpy as np

    from fggrl.specs.learning import FsgParams
    from reference import free_state_generation
    from fggrl.rng import uniforms_for

    f = learning_spec.FSG_FLOOR
    rng, u = np.random.default_rng(0), uniforms_for(3)
    for params in (FsgParams((f,) * 5, f), FsgParams((1 - f,) * 5, 1.0)):
        for v in (1, 2, 3, 4):
            good = np.flatnonzero(np.frombuffer(tables.good_lookup[v], dtype=np.uint8))
            for code in rng.choice(good, 40, replace=False):
                cycles = [free_state_generation(int(code), v, tables, params, u)[1] for _ in range(3)]
                assert np.mean(cycles) < 20_000, (code, v, params)


def test_floor_values_load(tmp_path):
    f = learning_spec.FSG_FLOOR
    p = tmp_path / "learning.toml"
    p.write_text(sub(sub(LEARNING, "[0.2, 0.3, 0.4, 0.5, 0.6]", f"[{f}, {f}, {f}, {1 - f}, {1 - f}]"),
                     "restore_probability = 0.5", f"restore_probability = {f}"))
    L = learning_spec.load_learning(p)
    assert L.fsg.restore_probability == f and L.fsg.lift_probability[4] == 1 - f
    with pytest.raises(SpecError):
        p.write_text(sub(LEARNING, "restore_probability = 0.5", f"restore_probability = {f / 2}"))
        learning_spec.load_learning(p)

