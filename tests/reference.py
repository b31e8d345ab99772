"""The tests' readable reference (stumpy's habit: one fast production form, a naive one in the tests).

``run_episode`` is one FGGRL episode of the shipped machines as a plain loop over the model and
learning layers: the section 4.3 slowdown, the first fall, section 5's Steps 1-6. Production runs the
machines instead, on the event-driven runtime (fggrl.runtime) or compiled (fggrl.kernel.interpreter);
for the same seed all three give the same trajectory, drawing in the order of docs/kernel.md
(tests/test_differential.py, tests/test_kernel_differential.py). ``EveryLegalSuccessor`` is the
readable form of the section 3.2 ablation the kernel runs as ``every_legal``.
"""

from __future__ import annotations

from fggrl.episode import Setup, StepRecord
from fggrl.fsg import NotGood
from fggrl.learning import INITIAL, Selector, UtilityTable, reward_eq1, reward_eq5, reward_stood_five
from fggrl.model.geometry import EPS
from fggrl.rng import uniforms_for
from fggrl.specs.learning import FiveLeggedStart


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


def run_episode(setup: Setup, seed, episode: int = 0, steps: int | None = None, sink=None,
                trace: list | None = None, selector: type[Selector] = Selector) -> list[StepRecord]:
    """One episode of ``setup``'s experiment; ``sink`` gets every utility update, ``trace`` every candidate;
    ``selector``: a subclass of Selector for an ablation (EveryLegalSuccessor)."""
    tables, L, exp, robot = setup.tables, setup.learning, setup.experiment, setup.robot
    uniform = uniforms_for(seed)
    table = UtilityTable(L, sink)
    select = selector(tables, L, table, uniform, setup.successor_sets)
    select.trace = trace
    six_margin = tables.margins_with_deficient(())[1]
    good = tables.good_lookup
    min_margin = robot.min_margin_cm - EPS
    nominal, slowdown_r = robot.nominal_margin_cm, L.slowdown_reward
    from_initial = L.readings.five_legged_start is FiveLeggedStart.FROM_INITIAL
    fall_reward = L.readings.fall_distributes_reward
    n_attempts, five_speed, give_up_r = L.attempts, L.five_speed, reward_eq5(False, L)
    update, out = table.end_of_iteration, table.out
    n_memorized = table.n_memorized_states

    records: list[StepRecord] = []
    append = records.append
    p, five, v_cmd = INITIAL, False, None
    n_steps = steps or exp.total_steps
    for epoch in exp.epochs:
        if epoch.first_step > n_steps:
            break
        name = epoch.name
        margins = tables.margins_with_deficient(epoch.deficient_legs)[1]
        v_cmd = epoch.speed_command(v_cmd, five)
        last = n_steps if epoch is exp.epochs[-1] else min(epoch.last_step, n_steps)
        for step in range(epoch.first_step, last + 1):
            attempts = falls = 0
            if not five:
                if good[v_cmd][p]:
                    v = v_cmd
                    q, source = select.six_legged(p, v)
                else:  # section 4.3: slow down to v = 1 until the state is good at the commanded speed
                    v = 1
                    q, source = select.slowdown(p)
                m = margins[q]
                if m is not None and m >= min_margin:
                    r = reward_eq1(six_margin[q], v, v_cmd, nominal, slowdown_r)
                    update((p, q), r)
                    append(StepRecord(episode, step, name, "six", p, q, v_cmd, v, source, m, r, 1, 0,
                                      n_memorized(False), sum(map(len, out.values()))))
                    p = q
                    continue
                # the first fall: the robot learns there is a stability problem (section 6, epoch E)
                attempts = falls = 1
                table.remove_transition(p, q)
                if fall_reward:
                    table.fall_reward()
                five, v_cmd = True, epoch.speed
                if from_initial:
                    attempts = n_attempts
            v = five_speed
            while attempts < n_attempts:  # section 5, Steps 1-5
                attempts += 1
                try:
                    q, source = select.five_legged(p)
                except NotGood:  # no successor can be generated: give up at once
                    attempts = n_attempts
                    continue
                m = margins[q]
                if m is not None and m >= min_margin:
                    r = reward_stood_five(m, L, robot.min_margin_cm, nominal)  # Eq. (5), or section 8's blend
                    update((p, q), r)
                    append(StepRecord(episode, step, name, "five", p, q, v_cmd, v, source, m, r,
                                      attempts, falls, n_memorized(True), sum(map(len, out.values()))))
                    p = q
                    break
                falls += 1
                table.remove_transition(p, q)
                if fall_reward:
                    table.fall_reward()
            else:  # Step 6: give up, reinitialise
                update(None, give_up_r, reset=True)
                append(StepRecord(episode, step, name, "five", p, INITIAL, v_cmd, v, "reset",
                                  margins[INITIAL], give_up_r, attempts, falls, n_memorized(True),
                                  sum(map(len, out.values()))))
                p = INITIAL
    return records
