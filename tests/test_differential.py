"""The event-driven supervisor and the batch engine walk the same trajectory for the same seed (docs/design.md section 5).

Both draw from one uniform stream per seed (fggrl.rng) in the same order, so every StepRecord must be
equal: states, speeds, sources, margins, rewards, table sizes, attempts and falls.
"""

import pytest

from reference import run_episode as batch_episode
from fggrl.episode import Setup
from fggrl.runtime.recorder import MemoryWriter, Recorder
from fggrl.runtime.runner import run_episode
from fggrl.specs.paths import SPECS_DIR

SPECS = ("paper-table1.toml", "other-speeds-left-rear.toml")
SEEDS = range(1, 21)


@pytest.fixture(scope="module", params=SPECS)
def setup(request):
    return Setup.load(SPECS_DIR / "experiments" / request.param)


def _diff(a, b) -> str:
    for x, y in zip(a, b):
        if x != y:
            return f"first difference at step {x.step}:\n batch   {x}\n runtime {y}"
    return f"{len(a)} batch records, {len(b)} runtime records"


def test_same_records_as_the_batch_engine(setup):
    kinds = set()
    for seed in SEEDS:
        batch, runtime = batch_episode(setup, seed), run_episode(setup, seed)
        assert batch == runtime, f"seed {seed}: {_diff(batch, runtime)}"
        kinds |= {(r.legs, r.source, r.v_used == r.v_commanded) for r in batch}
    # the seeds exercise every path: table, free generation, slowdown, five legs, resets
    assert {("six", "memorized-transition", True), ("six", "memorized-state", True), ("six", "fsg", False),
            ("five", "memorized-transition", True), ("five", "fsg", True), ("five", "reset", True)} <= kinds


@pytest.mark.parametrize("seed", [3, 17])
def test_logging_does_not_change_the_trajectory(setup, seed):
    assert run_episode(setup, seed, recorder=Recorder(MemoryWriter())) == batch_episode(setup, seed)


def test_other_spec_fails_the_left_rear_leg():
    setup = Setup.load(SPECS_DIR / "experiments" / "other-speeds-left-rear.toml")
    assert [(e.speed, e.deficient_legs) for e in setup.experiment.epochs] == [
        (2, ()), (3, ()), (1, ()), (4, ()), (1, (1,))]
