"""The compiled kernel (fggrl.kernel) and the readable Python reference (tests/reference.py, built on
its free state generation, utility table and selection) give the same StepRecords, step for step, under every reading.

Both draw the uniforms of docs/kernel.md in the same order, so every field must be equal, floats bit
for bit: states, speeds, sources, margins, rewards, attempts, falls and the table's sizes.
"""

from __future__ import annotations

import json
from functools import lru_cache

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from reference import run_episode
from fggrl.batch.overrides import setup_with
from fggrl.kernel.run import KernelSetup
from fggrl.runtime.models import compiled
from fggrl.rng import episode_seeds
from fggrl.specs.learning import READING_TYPES
from fggrl.specs.paths import SPECS_DIR

RUN_SEED = 90210


def _values(kind) -> list:
    return [False, True] if kind is bool else [m.value for m in kind]


READING_VALUES = {f"learning.readings.{name}": _values(kind) for name, kind in READING_TYPES.items()}
EACH_VALUE = [(key, value) for key, values in READING_VALUES.items() for value in values]


@lru_cache(maxsize=None)
def _setup(key: str):
    return setup_with(json.loads(key))


def _same(overrides: dict, episodes: int, steps: int | None = None) -> set:
    """Assert kernel == engine on ``episodes`` episodes; the (legs, source) kinds they went through."""
    setup = _setup(json.dumps(overrides, sort_keys=True))
    ks = KernelSetup(setup, steps, compiled())
    kinds = set()
    for i, seed in enumerate(episode_seeds(RUN_SEED, episodes)):
        want, got = run_episode(setup, seed, i, steps=steps), ks.records(seed, i)
        if want != got:
            first = next(((a, b) for a, b in zip(want, got) if a != b), (len(want), len(got)))
            pytest.fail(f"{overrides}, episode {i}: engine {first[0]}\n kernel {first[1]}")
        kinds |= {(r.legs, r.source) for r in want}
    return kinds


def test_default_readings_over_many_seeds():
    kinds = _same({}, 40)
    assert {("six", "memorized-transition"), ("six", "memorized-state"), ("six", "fsg"),
            ("five", "memorized-transition"), ("five", "memorized-state"), ("five", "fsg"),
            ("five", "reset")} <= kinds


@pytest.mark.parametrize("key, value", EACH_VALUE, ids=[f"{k.rsplit('.', 1)[1]}={v}" for k, v in EACH_VALUE])
def test_each_reading_value(key, value):
    _same({key: value}, 4)


@pytest.mark.parametrize("overrides", [
    {"robot.landing_rule": "touchdown-only"},
    {"robot.landing_rule": "section2-sentence"},
    {"experiment.epochs.E.deficient_legs": [1]},
    {"learning.five_legged.attempts": 1},
    {"learning.utilities.history": 2, "learning.utilities.learning_rate": 0.5},
    {"learning.utilities.evaporation": 0.8, "learning.selection.memorized_state_probability": 0.9,
     "learning.fsg.lift_probability": [0.1, 0.2, 0.3, 0.4, 0.5], "learning.fsg.restore_probability": 0.3},
], ids=["touchdown-only", "section2-sentence", "deficient-1", "attempts-1", "history-2", "constants"])
def test_other_spec_values(overrides):
    _same(overrides, 3)


def test_another_experiment_and_a_longer_run():
    setup = setup_with(experiment=SPECS_DIR / "experiments" / "other-speeds-left-rear.toml")
    ks = KernelSetup(setup, 700, compiled())
    for i, seed in enumerate(episode_seeds(RUN_SEED, 3)):
        assert ks.records(seed, i) == run_episode(setup, seed, i, steps=700)


def _same_summaries(overrides: dict, episodes: int, steps: int | None = None) -> None:
    """Assert the compiled judge's summaries == the reference's (fggrl.batch.summary on the engine's records)."""
    from fggrl.batch.summary import summarize

    setup = _setup(json.dumps(overrides, sort_keys=True))
    ks = KernelSetup(setup, steps, compiled())
    for i, seed in enumerate(episode_seeds(RUN_SEED, episodes)):
        want, got = summarize(run_episode(setup, seed, i, steps=steps), setup, i), ks.summary(seed, i)
        assert got == want, f"{overrides}, episode {i}"


def test_the_compiled_summary_is_the_reference_summary_over_many_seeds():
    _same_summaries({}, 60)


@pytest.mark.parametrize("key", ["learning.readings.success_margin", "learning.readings.five_legged_success",
                                 "learning.readings.success_bound", "learning.readings.judged_steps"])
def test_the_compiled_judge_under_each_reading_of_success(key):
    for value in READING_VALUES[key]:
        _same_summaries({key: value}, 12)


@pytest.mark.parametrize("overrides, steps", [({"learning.five_legged.attempts": 1}, None),
                                              ({"experiment.epochs.E.success.last_steps": 40}, None),
                                              ({}, 450), ({}, 230)],
                         ids=["attempts-1", "last-40", "cut-in-E", "cut-in-C"])
def test_the_compiled_summary_of_short_and_odd_episodes(overrides, steps):
    _same_summaries(overrides, 6, steps)


readings = st.fixed_dictionaries({key: st.sampled_from(values) for key, values in READING_VALUES.items()})


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(overrides=readings, seed=st.integers(0, 2 ** 32 - 1))
def test_random_combinations_of_readings(overrides, seed):
    from fggrl.batch.summary import summarize

    setup = _setup(json.dumps(overrides, sort_keys=True))
    ks, want = KernelSetup(setup, None, compiled()), run_episode(setup, seed, 5)
    assert ks.records(seed, 5) == want
    assert ks.summary(seed, 5) == summarize(want, setup, 5)


# --- the compiled judge on records no episode would give: every branch of section 6's criteria --------

SHORT = {"experiment.epochs.A.steps": 12, "experiment.epochs.B.steps": 3, "experiment.epochs.C.steps": 12,
         "experiment.epochs.D.steps": 3, "experiment.epochs.E.steps": 30}
MARGINS = [float("nan"), 5.9, 6.0, 6.0000001, 6.3, 7.5, 12.0]  # around section 6's 6 cm


def _as_arrays(records, setup):
    """Records laid out as the kernel writes them (fggrl.kernel.episode's R and RF)."""
    import numpy as np

    from fggrl.episode import SOURCES
    from fggrl.kernel import rules as k

    names = [e.name for e in setup.experiment.epochs]
    R, RF = np.zeros((len(records), 12), dtype=np.int32), np.zeros((len(records), 2))
    for i, r in enumerate(records):
        R[i, [k.R_STEP, k.R_EPOCH, k.R_FIVE, k.R_STATE, k.R_NEXT, k.R_SOURCE, k.R_ATTEMPTS, k.R_FALLS, k.R_VCMD,
              k.R_V]] = (r.step, names.index(r.epoch), r.legs == "five", r.state, r.next, SOURCES.index(r.source),
                         r.attempts, r.falls, r.v_commanded, r.v_used)
        RF[i] = (float("nan") if r.margin is None else r.margin), r.reward
    return R, RF


@st.composite
def judged_records(draw, setup):
    """Records of a whole (short) experiment: a first fall somewhere, then five legs; states from a small
    alphabet so that cycles form; falls, resets, retries and margins around 6 cm anywhere."""
    from fggrl.episode import SOURCES, StepRecord

    exp = setup.experiment
    n = draw(st.integers(1, exp.total_steps))
    fall = draw(st.integers(1, n + 1))
    period = draw(st.integers(1, 4))
    alphabet = draw(st.lists(st.integers(0, 46655), min_size=period, max_size=period, unique=True))
    noisy = draw(st.booleans())
    states = [alphabet[i % period] if not noisy or draw(st.integers(0, 5)) else draw(st.integers(0, 46655))
              for i in range(n + 1)]
    out = []
    for step in range(1, n + 1):
        five = step >= fall
        clean = five and draw(st.integers(0, 3)) > 0
        attempts = 1 if clean or not five else draw(st.integers(1, 3))
        source = draw(st.sampled_from(SOURCES if five and not clean else SOURCES[:3]))
        falls = draw(st.integers(0, attempts if five else 0))
        margin = draw(st.sampled_from(MARGINS)) if draw(st.integers(0, 2)) else 7.5
        v_used = 2 if five or draw(st.integers(0, 4)) else 1  # a slowed six-legged step now and then (4.3)
        out.append(StepRecord(0, step, exp.epoch_at(step).name, "five" if five else "six", states[step - 1],
                              states[step], 2, v_used, source, None if margin != margin else margin, 0.0, attempts,
                              falls, 0, 0))
    return out


@pytest.mark.parametrize("readings", [
    {"learning.readings.success_margin": m, "learning.readings.five_legged_success": f}
    for m in READING_VALUES["learning.readings.success_margin"]
    for f in READING_VALUES["learning.readings.five_legged_success"]] + [
    {"learning.readings.success_bound": b, "learning.readings.judged_steps": j}
    for b in READING_VALUES["learning.readings.success_bound"]
    for j in READING_VALUES["learning.readings.judged_steps"]], ids=lambda d: "/".join(d.values()))
def test_the_compiled_judge_on_any_records(readings):
    from fggrl.batch.summary import summarize

    setup = _setup(json.dumps({**SHORT, **readings}, sort_keys=True))
    ks = KernelSetup(setup, None, compiled())

    @settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(records=judged_records(setup))
    def check(records):
        R, RF = _as_arrays(records, setup)
        assert ks.summary_of(len(records), R, RF) == summarize(records, setup, 0)

    check()
