"""Bad input gets one line naming the file and the key, exit code 2, never a traceback."""

import json
import re

import pytest

from fggrl.cli import main
from fggrl.specs.paths import SPECS_DIR

ROBOT = (SPECS_DIR / "ea308.toml").read_text()
LEARNING = (SPECS_DIR / "learning.toml").read_text()


def run_cli(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize("edit,key,expect", [
    (lambda t: t.replace('unit_cm = 2.0', 'unit_cm = 2.0\nwheel_cm = 3'), "wheel_cm", "unknown key"),
    (lambda t: t.replace('unit_cm = 2.0', 'unit_cm = "two"'), "unit_cm", "expected a number"),
    (lambda t: t.replace('side = "right"\nrow = "rear"', 'side = "up"\nrow = "rear"'), "legs[5].side", "expected one of"),
    (lambda t: t[:t.rindex("[[legs]]")], "legs", "expected 6 entries"),
    (lambda t: t.replace('number = 6', 'number = 5'), "legs", "missing leg 6"),
    (lambda t: t.replace('x_cm = 10.0\ny_cm = -17.0', 'x_cm = -10.0\ny_cm = -17.0'), "legs[5].x_cm", "right leg"),
    (lambda t: t.replace('name = "Robot-EA308"', 'name = "Robot-EA308'), "", "not valid TOML"),
    (lambda t: t.replace('landing_rule = "touchdown-then-retract"', 'landing_rule = "hop"'), "landing_rule",
     "expected one of"),
])
def test_malformed_robot_spec_names_file_and_key(tmp_path, capsys, edit, key, expect):
    bad = tmp_path / "bad.toml"
    bad.write_text(edit(ROBOT))
    code, out, err = run_cli(capsys, "verify", "--robot", str(bad))
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err
    assert str(bad) in lines[0] and expect in lines[0]
    if key:
        assert f": {key}:" in lines[0]


def test_missing_spec_file(capsys, tmp_path):
    code, _, err = run_cli(capsys, "verify", "--robot", str(tmp_path / "nope.toml"))
    assert code == 2 and "no such file" in err


def test_stroke_longer_than_pitch_is_legal_but_theorem1_fails(tmp_path, capsys):
    bad = tmp_path / "long-stroke.toml"
    bad.write_text(ROBOT.replace("unit_cm = 2.0", "unit_cm = 5.0"))  # R = 20 cm > P = 17 cm
    code, out, err = run_cli(capsys, "verify", "--robot", str(bad), "--json")
    data = json.loads(out)
    assert code == 1 and err == ""
    assert data["claims"]["theorem1_ssrn_margin_at_least_(P-R)/2"] is False
    assert any("Theorem 1 does not apply" in p for p in data["problems"])


@pytest.mark.parametrize("argv,expect", [
    (["state", "3-0-3-0-3"], "not a robot state"),
    (["state", "3-0-3-0-3-7"], "not a robot state"),
    (["state", "3-0-3-0-3-3", "--speed", "5"], "unknown speed"),
    (["state", "3-0-3-0-3-3", "--speed", "fast"], "unknown speed"),
])
def test_bad_state_or_speed_is_one_line(capsys, argv, expect):
    code, _, err = run_cli(capsys, *argv)
    assert code == 2 and expect in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("edit,key", [
    (lambda t: t.replace("lift_probability = [0.2, 0.3, 0.4, 0.5, 0.6]", "lift_probability = [0.2, -0.3, 0.4, 0.5, 0.6]"),
     "fsg.lift_probability[1]"),
    (lambda t: t.replace("evaporation = 0.9 ", "evaporation = 1.9 "), "utilities.evaporation"),
    (lambda t: t.replace('p_u = "mean"', 'p_u = "median"'), "readings.p_u"),
    (lambda t: t.replace("attempts = 3", "tries = 3"), "five_legged.tries"),
])
def test_malformed_learning_spec_names_file_and_key(tmp_path, edit, key):
    from fggrl.errors import SpecError
    from fggrl.specs.learning import load_learning

    bad = tmp_path / "learning.toml"
    bad.write_text(edit(LEARNING))
    with pytest.raises(SpecError) as exc:
        load_learning(bad)
    assert exc.value.key == key and re.match(re.escape(str(bad)), str(exc.value))


def test_shipped_specs_load():
    from fggrl.episode import Setup

    s = Setup.load()
    assert s.experiment.total_steps == 500 and s.robot.pitch_cm == 17.0 and s.learning.attempts == 3
