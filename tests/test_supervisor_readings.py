"""The supervisor's readings of section 4.3, on episodes of the compiled kernel: a slowed step (v = 1 while
P(n) is not good at the commanded speed) is paid Eq. (1)'s third line, -1.5, and chooses by free state
generation; the readings slowdown_reward = "margin" and slowdown_selection = "table" change exactly that."""

from functools import lru_cache

import pytest

from fggrl.batch.overrides import SpecBase
from fggrl.kernel.run import KernelSetup
from fggrl.learning import reward_eq1
from fggrl.rng import episode_seeds
from fggrl.runtime.models import compiled
from fggrl.specs.paths import SPECS_DIR

EPISODES = 40


@lru_cache(maxsize=None)
def slowed_steps(**readings) -> list:
    base = SpecBase(SPECS_DIR / "experiments" / "paper-table1.toml")  # the default readings, but for ``readings``
    setup = base.setup({f"learning.readings.{k}": v for k, v in readings.items()})
    ks = KernelSetup(setup, None, compiled())
    six = setup.tables.margin
    out = []
    for i, seed in enumerate(episode_seeds(7, EPISODES)):
        out += [(r, float(six[r.next])) for r in ks.records(seed, i) if r.v_used != r.v_commanded]
    assert out, "no slowed step in these episodes"
    return out


def test_a_slowed_step_is_paid_minus_1_5_and_generated_by_fsg():
    for r, _ in slowed_steps():
        assert r.v_used == 1 and r.reward == -1.5 and r.source == "fsg"


def test_slowdown_reward_margin_pays_a_slowed_step_by_its_margin():
    nominal, slow = 7.0, -1.5
    for r, m in slowed_steps(slowdown_reward="margin"):
        assert r.reward == pytest.approx(reward_eq1(m, r.v_commanded, r.v_commanded, nominal, slow))
        assert r.reward != -1.5


def test_slowdown_selection_table_lets_a_slowed_step_recall():
    sources = {r.source for r, _ in slowed_steps(slowdown_selection="table")}
    assert sources - {"fsg"}, sources  # a memorized transition or state, at v = 1
