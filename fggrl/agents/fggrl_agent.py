"""FGGRL (the paper's learner) as a benchmark agent, through one adapter.

``fggrl_episode`` is the only place the benchmark and the fault table run FGGRL: the shipped machines
on the compiled interpreter (fggrl.kernel.run.KernelSetup), one kernel layout per setup and process. ``task_setup`` poses a benchmark task as a
one-epoch experiment (section 6's epochs, with another length), so FGGRL walks exactly what the
environments pose.

Action sets (``ACTION_SETS``, the environments' masks): under ``"good"`` FGGRL is the paper's, free
state generation outputting only states good at the speed (section 3.2, Step 4: neither -1 nor -2,
rule of neighbourhood). Under ``"legal"`` it is an ablation of section 3.2 (``EveryLegalSuccessor``):
free state generation draws uniformly among every legal successor at the speed, and the memorized
states it may recall on six legs are any legal successor too; the rest of FGGRL (utilities, p_u,
falls, Steps 1-6 of section 5) is unchanged. The kernel runs it as ``every_legal``
(fggrl.kernel.rules._fsg_every_legal); tests/reference.py holds its readable form.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from fggrl.agents.metrics import Step
from fggrl.episode import Setup, StepRecord
from fggrl.model.state import RETURN
from fggrl.specs.experiment import Epoch

ACTION_SETS = ("legal", "good")  # as the environments' masks (fggrl.gym.envs.MASKS)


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
    ``learned``: a list, to which the episode's utility table (section 4.1) is appended as it ends: its
    transitions (P, Q, utility) in the order they were memorized, the final policy that
    fggrl.agents.evaluation.frozen_walk evaluates."""
    if action_set not in ACTION_SETS:
        raise ValueError(f"action set {action_set!r} (expected one of: {', '.join(ACTION_SETS)})")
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
    ks = _kernel(setup, held, action_set)
    records = ks.records(seed, episode)
    if learned is not None:
        learned.append(ks.transitions())
    return records


_KERNELS: dict = {}  # per process: the kernel layout of each (setup, locked foot, action set)


def _kernel(setup: Setup, held: int, action_set: str):
    from fggrl.batch.runner import payload, payload_key
    from fggrl.kernel.run import KernelSetup
    from fggrl.runtime.models import compiled

    key = (payload_key(payload(setup)), held, action_set)
    ks = _KERNELS.get(key)
    if ks is None:
        if len(_KERNELS) >= 16:
            _KERNELS.pop(next(iter(_KERNELS)))
        ks = _KERNELS[key] = KernelSetup(setup, None, compiled(), every_legal=action_set == "legal")
    return ks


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
