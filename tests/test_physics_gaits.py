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


def test_fggrls_learned_cycle_is_a_legal_five_legged_cycle(robot):
    """The first pattern an episode of the robot study learns on the model's robot, in walking order: a cycle
    of legal moves at v = 1, leg 6 deficient (its command left as the pattern had it)."""
    from fggrl.model.stepping import successors
    from fggrl.physics.gaits import learned_gaits

    (gait,) = learned_gaits(1)
    assert gait.name == "fggrl-learned" and gait.speed == 1 and gait.deficient == (6,)
    cycle = list(gait.cycle)
    assert len(cycle) >= 2 and len(set(cycle)) == len(cycle) and cycle[0] == min(cycle)
    for p, q in zip(cycle, cycle[1:] + cycle[:1]):
        assert q in set(int(c) for c in successors(decode(p), 1, robot.landing_rule))


def test_a_pattern_cycle_is_read_in_walking_order_from_its_smallest_state():
    from fggrl.episode import StepRecord
    from fggrl.physics.study import load_study, pattern_cycle

    spec = load_study()

    def rec(step, state, nxt):
        return StepRecord(0, step, "E", "five", state, nxt, 1, 1, "memorized-state", 2.0, 1.0, 1, 0, 1, 1)

    walk = [30, 20, 10, 40] * 4  # a cycle 30 -> 20 -> 10 -> 40 -> 30 walked at first attempts
    records = [rec(k + 1, a, b) for k, (a, b) in enumerate(zip(walk, walk[1:]))]
    assert pattern_cycle(records, spec.pattern_steps) == (10, 40, 30, 20)
    assert pattern_cycle(records[:3], spec.pattern_steps) is None  # too short to be a pattern
