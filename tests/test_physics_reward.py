"""Section 8's future work as a named reading: a stood five-legged step's reward blended with the model's margin."""

import dataclasses

import pytest
from hypothesis import given
from hypothesis import strategies as st

from reference import run_episode as batch_episode
from fggrl.cli import main
from fggrl.episode import Setup
from fggrl.learning import reward_stood_five
from fggrl.runtime.runner import run_episode
from fggrl.specs.learning import FiveLeggedReward, load_learning
from fggrl.specs.paths import SPECS_DIR

LEARNING = load_learning()
BLENDED = dataclasses.replace(LEARNING, readings=dataclasses.replace(LEARNING.readings,
                                                                     five_legged_reward=FiveLeggedReward.BLENDED))


@given(st.one_of(st.none(), st.floats(-25, 25)))
def test_eq5_rewards_every_stood_step_alike(margin):
    assert reward_stood_five(margin, LEARNING, 2.0, 7.0) == LEARNING.stable_reward


@given(st.floats(-25, 25), st.floats(-25, 25))
def test_the_blend_grows_with_the_margin_and_stays_within_eq5(a, b):
    ra, rb = (reward_stood_five(m, BLENDED, 2.0, 7.0) for m in (a, b))
    if a <= b:
        assert ra <= rb
    w = BLENDED.blend_weight
    assert (1 - 2 * w) * BLENDED.stable_reward - 1e-12 <= ra <= BLENDED.stable_reward + 1e-12


def test_the_blend_at_its_anchors():
    w = BLENDED.blend_weight
    assert reward_stood_five(2.0, BLENDED, 2.0, 7.0) == pytest.approx(1 - w)  # on the border: the robot's half only
    assert reward_stood_five(7.0, BLENDED, 2.0, 7.0) == pytest.approx(1.0)  # at the nominal margin: all of Eq. (5)
    assert reward_stood_five(None, BLENDED, 2.0, 7.0) == pytest.approx(1 - 2 * w)


def test_a_blended_run_passes_check_and_the_batch_engine_agrees(tmp_path, capsys):
    spec = tmp_path / "learning-blended.toml"
    text = (SPECS_DIR / "learning.toml").read_text()
    spec.write_text(text.replace('five_legged_reward = "eq5"', 'five_legged_reward = "blended"'))
    experiment = SPECS_DIR / "experiments" / "robot-study.toml"
    setup = Setup.load(experiment, learning=spec)
    assert setup.learning.readings.five_legged_reward is FiveLeggedReward.BLENDED
    records = run_episode(setup, 4, steps=80)
    assert records == batch_episode(setup, 4, steps=80)
    stood = [r for r in records if r.legs == "five" and r.source != "reset"]
    assert stood and len({r.reward for r in stood}) > 1  # the reward now depends on the margin
    out = tmp_path / "blend.mcap"
    assert main(["run", "--experiment", str(experiment), "--learning", str(spec), "--seed", "4", "--steps", "80",
                 "--no-plot", "--out", str(out)]) == 0
    capsys.readouterr()
    assert main(["check", str(out)]) == 0
    assert "all rules hold" in capsys.readouterr().out
