"""``fggrl physics gaits``: fixed gaits walked in physics, with speed, cost of transport and fall rate."""

import json

import numpy as np
import pytest

from fggrl.cli import main
from fggrl.model.state import decode
from fggrl.physics.gaits import catalogue, walk
from fggrl.physics.robot import PhysicsRobot


def test_the_catalogue_has_the_classic_optimum_and_paper_cycles(tables):
    six = {g.name: g for g in catalogue(tables)}
    assert set(six) == {"tripod", "ripple", "optimum-v1", "optimum-v2", "optimum-v3", "optimum-v4", "fig4", "fig7"}
    assert (six["tripod"].speed, six["ripple"].speed) == (4, 2)
    assert six["fig4"].deficient == (6,) and len(six["fig4"].cycle) == 5 and len(six["fig7"].cycle) == 3
    five = {g.name for g in catalogue(tables, deficient=6)}
    assert "wave" in five and "optimum-v1" in five  # the five-legged wave needs a leg off
    locked = {g.name: g for g in catalogue(tables, locked=1, locked_at=2)}
    assert locked["tripod"].locked == ((1, 2),) and locked["tripod"].deficient == ()


def test_the_tripod_walks_forward_at_the_speed_its_strides_give_and_does_work(robot, specs, tables):
    hw, phys = specs
    tripod = {g.name: g for g in catalogue(tables)}["tripod"]
    out = walk(PhysicsRobot(robot, hw, phys, seed=0), tripod, 4)
    assert out["falls"] == 0 and out["steps"] == 4
    assert out["distance_m"] * 100 == pytest.approx(4 * 4 * robot.unit_cm, abs=2.0)  # 4 strides of v = 4 units
    assert out["seconds"] > 4 * 0.5 and out["energy_j"] > 0
    assert out["mass_kg"] == pytest.approx(phys.body_mass_kg + 6 * sum(phys.link_masses_kg))


def test_a_locked_leg_stays_planted_at_its_position_and_is_dragged(robot, specs, tables):
    hw, phys = specs
    pr = PhysicsRobot(robot, hw, phys, seed=0)
    gait = {g.name: g for g in catalogue(tables, locked=2, locked_at=3)}["tripod"]
    pr.stand(decode(gait.cycle[0]), (), dict(gait.locked))
    before = pr.foot_positions_cm()[2]
    out = walk(pr, gait, 2)
    assert np.allclose(before, pr.foot_positions_cm()[2], atol=0.3)  # relative to the body: still at its position
    assert 2 in pr.judge().feet_down  # on the floor, bearing weight
    assert out["distance_m"] > 0


def test_physics_gaits_json_rows(capsys):
    assert main(["physics", "gaits", "--gaits", "tripod,fig7", "--robots", "2", "--steps", "3", "--jobs", "2",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [r["gait"] for r in out["gaits"]] == ["tripod", "fig7"] and out["fall_rule"] == "switch"
    for r in out["gaits"]:
        assert r["robots"] == 2 and r["steps"] == 6 and 0 <= r["falls"] <= 6
        lo, hi = r["fall_rate"]["ci95"]
        assert 0 <= lo <= r["fall_rate"]["rate"] <= hi <= 1
        for key in ("cm_per_s", "body_lengths_per_s", "cost_of_transport"):
            d = r[key]
            assert d["mean"] is None or d["ci95"][0] <= d["mean"] <= d["ci95"][1]
        assert r["cm_per_s"]["mean"] > 0
    tripod = out["gaits"][0]
    assert tripod["speed"] == 4 and tripod["body_lengths_per_s"]["mean"] == pytest.approx(
        tripod["cm_per_s"]["mean"] / 40, rel=1e-2)


@pytest.mark.parametrize("argv,named", [(["--gaits", "gallop"], "--gaits"), (["--robots", "0"], "--robots"),
                                        (["--steps", "100001"], "--steps"), (["--locked-at", "0"], "--locked-at"),
                                        (["--deficient", "6", "--locked", "1"], "--locked"),
                                        (["--gaits", "wave"], "--gaits")])  # no wave on six legs
def test_bad_gaits_arguments_are_one_line_and_exit_2(capsys, argv, named):
    assert main(["physics", "gaits", "--steps", "1", "--robots", "1", "--jobs", "1", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and named in err
