"""FGGRL (the paper's learner) as a benchmark agent, through one adapter.

``fggrl_episode`` is the only place the benchmark and the fault table run FGGRL: today the batch
engine's public episode API, ``fggrl.batch.engine.run_episode(setup, seed, episode)``; a compiled
kernel with the same API can take its place here. ``task_setup`` poses a benchmark task as a
one-epoch experiment (section 6's epochs, with another length), so FGGRL walks exactly what the
environments pose.

Action sets (``ACTION_SETS``, the environments' masks): under ``"good"`` FGGRL is the paper's, free
state generation outputting only states good at the speed (section 3.2, Step 4: neither -1 nor -2,
rule of neighbourhood). Under ``"legal"`` it is an ablation of section 3.2 (``EveryLegalSuccessor``):
free state generation draws uniformly among every legal successor at the speed, and the memorized
states it may recall on six legs are any legal successor too; the rest of FGGRL (utilities, p_u,
falls, Steps 1-6 of section 5) is unchanged.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from fggrl.agents.metrics import Step
from fggrl.episode import Setup, StepRecord
from fggrl.learning import Selector
from fggrl.model.state import RETURN
from fggrl.specs.experiment import Epoch

ACTION_SETS = ("legal", "good")  # as the environments' masks (fggrl.gym.envs.MASKS)


class _LegalSets:
    """Successor sets that ignore ``good_only``: every legal successor at v."""

    def __init__(self, succ):
        self._succ = succ

    def get(self, state: int, v: int, good_only: bool) -> frozenset[int]:
        return self._succ.get(state, v, False)


class EveryLegalSuccessor(Selector):
    """Section 3.2 ablated: free state generation is a uniform draw among every legal successor at v
    (one uniform of the episode's stream), not Steps 1-4's good states (module doc)."""

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self.succ = _LegalSets(self.succ)
        self._ordered: dict[tuple[int, int], tuple[int, ...]] = {}

    def _fsg(self, p: int, v: int) -> int:
        cands = self._ordered.get((p, v))
        if cands is None:
            cands = self._ordered[(p, v)] = tuple(sorted(self.succ.get(p, v, False)))
        q = cands[min(int(self.uniform() * len(cands)), len(cands) - 1)]
        if self.trace is not None:
            self._note(q, "fsg", True, f"drawn among {len(cands)} legal successors")
        return q


class _HeldLegTables:
    """The tables of ``base`` but for one failed leg, whose foot stays at ``held`` (fggrl.optimum)."""

    def __init__(self, base, leg: int, held: int):
        from fggrl.optimum import failed_leg_margins

        m = failed_leg_margins(base, leg, held)
        self._base, self._key = base, (leg,)
        self._entry = (m, [None if np.isnan(x) else float(x) for x in m.tolist()])

    def __getattr__(self, name):
        return getattr(self._base, name)

    def margins_with_deficient(self, deficient):
        if tuple(sorted(deficient)) == self._key:
            return self._entry
        return self._base.margins_with_deficient(deficient)


_HELD: dict = {}


def fggrl_episode(setup: Setup, seed, episode: int = 0, held: int = RETURN,
                  action_set: str = "good", learned: list | None = None) -> list[StepRecord]:
    """One FGGRL episode of ``setup``. ``held`` = s in 1..5: the deficient leg of the experiment is
    locked with its foot at support position s instead of lifted (only the geometry changes).
    ``action_set``: "good" (the paper's FGGRL) or "legal" (the ablation of section 3.2, module doc).
    ``learned``: a list, to which the episode's utility table (fggrl.learning.UtilityTable, section
    4.1) is appended; after the episode it holds what the episode learned (the final policy that
    fggrl.agents.evaluation.frozen_walk evaluates)."""
    if action_set not in ACTION_SETS:
        raise ValueError(f"action set {action_set!r} (expected one of: {', '.join(ACTION_SETS)})")
    from fggrl.batch.engine import run_episode

    if held != RETURN:
        legs = {leg for e in setup.experiment.epochs for leg in e.deficient_legs}
        if len(legs) != 1:
            raise ValueError("a locked leg needs an experiment with exactly one deficient leg")
        key = (setup.robot, legs.pop(), held)
        tables = _HELD.get(key)
        if tables is None:
            tables = _HELD[key] = _HeldLegTables(setup.tables, key[1], held)
        setup = Setup(setup.robot, setup.learning, setup.experiment, dict(setup.paths))
        setup.__dict__["tables"] = tables  # Setup.tables is a cached property: this is its value
    selector = Selector if action_set == "good" else EveryLegalSuccessor
    if learned is not None:
        selector = _keeping_table(selector, learned)
    return run_episode(setup, seed, episode, selector=selector)


def _keeping_table(selector: type[Selector], learned: list) -> type[Selector]:
    """``selector``, appending the utility table it is given to ``learned`` (the table the episode updates)."""

    class Keeping(selector):
        def __init__(self, tables, learning, table, *args, **kw):
            super().__init__(tables, learning, table, *args, **kw)
            learned.append(table)

    return Keeping


def task_setup(setup: Setup, speed: int, steps: int, deficient: int = 0) -> Setup:
    """``setup`` with one epoch: ``steps`` steps at ``speed``, leg ``deficient`` failed from the start."""
    epoch = Epoch(name="task", first_step=1, steps=steps, speed=speed,
                  deficient_legs=(deficient,) if deficient else (), keep_speed_until_first_fall=False,
                  success=None)
    experiment = replace(setup.experiment, name=f"benchmark-v{speed}-leg{deficient}", epochs=(epoch,), paper=None)
    return Setup(setup.robot, setup.learning, experiment, dict(setup.paths))


def failing_leg_setup(setup: Setup, leg: int) -> Setup:
    """``setup`` with leg ``leg`` failing wherever the experiment makes a leg fail (Table 1: epoch E)."""
    epochs = tuple(replace(e, deficient_legs=(leg,)) if e.deficient_legs else e for e in setup.experiment.epochs)
    return Setup(setup.robot, setup.learning, replace(setup.experiment, epochs=epochs), dict(setup.paths))


def as_steps(records: list[StepRecord]) -> list[Step]:
    return [Step(r.next, r.margin, r.falls, r.source == "reset", r.legs == "six") for r in records]


def memory_profile(setup: Setup, seeds, action_set: str = "good", last: int = 1000) -> dict:
    """What FGGRL holds and where its steps come from, over the last ``last`` steps of one episode of
    ``setup`` per seed: memorized states and transitions (means over those steps) and the share of
    each source of the next state (``fggrl.episode.SOURCES``). Why the literal learner's learning
    curve is flat (docs/optimum.md)."""
    from fggrl.episode import SOURCES

    states, transitions, counts, n = [], [], dict.fromkeys(SOURCES, 0), 0
    for seed in seeds:
        tail = fggrl_episode(setup, seed, action_set=action_set)[-last:]
        states += [r.memorized_states for r in tail]
        transitions += [r.memorized_transitions for r in tail]
        for r in tail:
            counts[r.source] += 1
        n += len(tail)
    return {"steps": n, "memorized_states": float(np.mean(states)),
            "memorized_transitions": float(np.mean(transitions)),
            "sources": {k: v / n for k, v in counts.items()}}
