"""``fggrl physics sensitivity``: each tolerance alone at its bounds, and the shift of the 50 % crossing."""

import json
import math

import numpy as np
import pytest

from fggrl.cli import main
from fggrl.physics.border import fitted_shift
from fggrl.physics.sensitivity import PARAMETERS, bounds
from fggrl.physics.variation import NOMINAL


def test_each_bound_moves_its_own_parameter_only(specs):
    _, phys = specs
    t = phys.tolerances
    assert set(PARAMETERS) == set(t.ranges())  # every drawn parameter has its bounds
    for name in PARAMETERS:
        lo, hi = bounds(t, name)
        assert hi != NOMINAL
        changed = {f for f in NOMINAL.__dataclass_fields__ if getattr(hi, f) != getattr(NOMINAL, f)}
        assert changed and changed <= {"link_cm", "mass_scale", "friction", "servo_offset_rad", "backlash_rad",
                                       "floor_slope_rad", "floor_direction_rad", "com_offset_m", "battery_v",
                                       "gain_scale", "deadband_rad", "latency_s", "contact_scale",
                                       "switch_force_scale"}
    lo, hi = bounds(t, "link_cm")
    assert np.allclose(lo.link_cm, -t.link_m * 100) and np.allclose(hi.link_cm, t.link_m * 100)
    assert bounds(t, "latency_ms")[0] == NOMINAL and bounds(t, "latency_ms")[1].latency_s == t.latency_s
    assert bounds(t, "floor_slope_deg")[1].floor_direction_rad == pytest.approx(math.pi / 2)


def test_the_shift_of_identical_trials_is_zero_and_of_moved_ones_is_the_move():
    margins = np.repeat(np.arange(-3.0, 6.0), 20)
    rng = np.random.default_rng(4)
    base = rng.random(margins.size) < 1 / (1 + np.exp(2 * (margins - 1)))
    same = fitted_shift(margins, base, base)
    assert same["shift_cm"] == 0 and same["band_cm"] == [0, 0]
    moved = rng.random(margins.size) < 1 / (1 + np.exp(2 * (margins - 2)))  # the border 1 cm higher
    out = fitted_shift(margins, base, moved)
    assert 0.4 < out["shift_cm"] < 1.6 and out["band_cm"][0] <= out["shift_cm"] <= out["band_cm"][1]


def test_physics_sensitivity_json(capsys):
    assert main(["physics", "sensitivity", "--parameters", "latency_ms,com_offset_cm", "--samples", "45",
                 "--transitions", "0", "--jobs", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["robots"] == 4 and [p["parameter"] for p in out["parameters"]] == ["latency_ms", "com_offset_cm"]
    latency = out["parameters"][0]["bounds"]
    assert latency[0]["nominal"] and latency[0]["standing"]["shift"]["shift_cm"] == 0  # a latency of 0 is nominal
    for p in out["parameters"]:
        for b in p["bounds"]:
            assert p["range"][0] <= b["value"] <= p["range"][1]
            sh = b["standing"]["shift"]
            if sh["shift_cm"] is not None:
                assert sh["band_cm"][0] <= sh["shift_cm"] <= sh["band_cm"][1]


@pytest.mark.parametrize("argv,named", [(["--parameters", "colour"], "--parameters"),
                                        (["--samples", "0"], "--samples"), (["--speed", "5"], "--speed")])
def test_bad_sensitivity_arguments_are_one_line_and_exit_2(capsys, argv, named):
    assert main(["physics", "sensitivity", "--transitions", "0", "--jobs", "1", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and named in err
