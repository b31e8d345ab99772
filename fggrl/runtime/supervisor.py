"""The robot-level supervisor: the model behind machines/supervisor.toml (docs/machines.md).

It owns the learning table and the selection of the next state (sections 4.1-4.2), the speed command
and the slowdown of section 4.3, and the five-legged cycle of section 5; it commands the leg machines
phase by phase and a backend carries the iteration out. The rules are the model's and the learning
layer's, called in the order of fggrl.batch.engine, so that one seed gives the batch engine's
StepRecords exactly (tests/test_differential.py).

The supervisor decides from what the robot reports (a fall) and from the six-legged model (the
reward of Eq. 1). The experiment's deficient legs are used only for the margins the records show.
"""

from __future__ import annotations

from dataclasses import dataclass

from fggrl.backends.base import Iteration, RobotBackend
from fggrl.episode import Setup, StepRecord
from fggrl.errors import Verdict
from fggrl.fsg import NotGood
from fggrl.learning import INITIAL, Selector, UtilityTable, reward_eq1, reward_eq5, reward_stood_five
from fggrl.log import topics
from fggrl.model.state import RETURN, decode
from fggrl.model.stepping import touchdown_of
from fggrl.rng import uniforms_for
from fggrl.runtime.leg import Leg
from fggrl.runtime.machines import MachineSpec, build_machine, default_machines, load_machine
from fggrl.runtime.registry import Registry
from fggrl.specs.experiment import Epoch
from fggrl.specs.learning import FiveLeggedStart

SUPERVISOR = Registry("supervisor", "the robot: iteration cycle, speed command, five-legged cycle (sections 4-5)")


class MachineStuck(Verdict):
    """No transition of the supervisor fits: the machine definition misses a case."""


def _ignore(topic: str, message: dict) -> None:
    pass


def _state(code):
    return None if code is None else decode(code)


@dataclass
class StepContext:
    """What the supervisor's actions and guards pass to each other: the one place of an episode's state
    between two transitions (the model holds the specs, the table and the machines, nothing per step)."""

    p: int = INITIAL  # P(n), the state the robot stands at
    five: bool = False  # the robot has fallen once: five-legged walking (section 5)
    v_cmd: int | None = None  # the commanded speed
    epoch: Epoch | None = None
    margins: list | None = None  # margins of every state with the epoch's deficient legs removed
    step: int = 1
    attempts: int = 0  # attempts made from P(n) (section 5, Steps 1-5)
    falls: int = 0
    q: int | None = None  # the candidate P* of this attempt, None when none can be generated
    source: str | None = None  # where P* came from (fggrl.episode.SOURCES)
    v: int | None = None  # the speed this iteration uses
    mode: str | None = None  # "six" or "five": which algorithm chose P*
    iteration: Iteration | None = None  # the iteration commanded to the legs and the backend
    outcome: object = None  # what the backend reported (fell or not, phase margins)


@SUPERVISOR.model_of
class Supervisor:
    """Walks a backend through an episode; ``records`` holds the StepRecords so far, ``ctx`` the step."""

    def __init__(self, setup: Setup, backend: RobotBackend, seed, *, episode: int = 0, emit=None,
                 machines: tuple[MachineSpec, MachineSpec] | None = None):
        tables, L = setup.tables, setup.learning
        self.setup, self.tables, self.L, self.backend, self.episode = setup, tables, L, backend, episode
        self.rule = setup.robot.landing_rule
        self.emit, self.logging = emit or _ignore, emit is not None
        self.table = UtilityTable(L, sink=self._utility_event if self.logging else None)
        self.select = Selector(tables, L, self.table, uniforms_for(seed), setup.successor_sets)
        if self.logging:
            self.select.trace = []
        self._six_margin = tables.margins_with_deficient(())[1]
        self._good = tables.good_lookup
        self._from_initial = L.readings.five_legged_start is FiveLeggedStart.FROM_INITIAL
        self._fall_reward = L.readings.fall_distributes_reward
        leg_spec, self.spec = machines or load_machines()
        self.legs = [Leg(n, self.rule, self._leg_event) for n in range(1, 7)]
        self.leg_machine = build_machine(leg_spec, self.legs)
        self.machine = build_machine(self.spec, [self])
        self.records: list[StepRecord] = []
        self.ctx = StepContext()

    # --- driving (the runner's side) -------------------------------------------------------------

    def begin(self) -> None:
        self._fire("start")

    def new_epoch(self, epoch: Epoch) -> None:
        self._fire("epoch", epoch=epoch)

    def take_step(self, step: int) -> StepRecord:
        """One step of the episode: runs the machine from ``ready`` until it waits in ``ready`` again."""
        self.ctx.step = step
        self._fire("step")
        while not self.spec.waiting(self.state):
            self._fire(self.spec.automatic[self.state])
        return self.records[-1]

    def end(self) -> None:
        self._fire("finish")

    def abort(self, reason: str) -> None:
        self._fire("halt", reason=reason)

    def _fire(self, trigger: str, **kwargs) -> None:
        if not self.trigger(trigger, **kwargs):
            raise MachineStuck(f"{self.spec.path}: no {trigger!r} transition from {self.state!r} fits "
                               f"(step {self.ctx.step})")

    # --- events ----------------------------------------------------------------------------------

    @property
    def attempt_no(self) -> int:
        return max(self.ctx.attempts, 1)

    def _where(self) -> dict:
        return {"episode": self.episode, "step": self.ctx.step, "attempt": self.attempt_no}

    def _leg_event(self, leg: int, move: str, a: int, b: int, v: int) -> None:
        self.emit(topics.LEG, {**self._where(), "leg": leg, "move": move, "from": a, "to": b, "v": v,
                               "touchdown": touchdown_of(b, v, self.rule) if move == "land" else None})

    def _utility_event(self, kind: str, src=None, dst=None, before=None, after=None, factor=None, reward=None,
                       weight=None, reason=None, **_) -> None:
        self.emit(topics.UTILITY, {"episode": self.episode, "step": self.ctx.step, "kind": kind, "from": _state(src),
                                   "to": _state(dst), "before": before, "after": after, "factor": factor,
                                   "reward": reward, "weight": weight, "reason": reason})

    def _candidates(self) -> None:
        trace = self.select.trace
        if trace:
            where = self._where()
            for state, origin, taken, reason, cycles, weight in trace:
                self.emit(topics.CANDIDATE, {**where, "candidate": _state(state), "origin": origin, "taken": taken,
                                             "reason": reason, "fsg_cycles": cycles, "weight": weight})
            trace.clear()

    def _reward(self, r: float, equation: str, margin) -> None:
        self.emit(topics.REWARD, {"episode": self.episode, "step": self.ctx.step, "reward": r, "equation": equation,
                                  "margin": margin, "v_commanded": self.ctx.v_cmd, "v_used": self.ctx.v})

    def _command_speed(self, v: int, reason: str) -> None:
        if v != self.ctx.v_cmd:
            self.emit(topics.SPEED, {"episode": self.episode, "step": self.ctx.step, "v_commanded": v,
                                     "v_previous": self.ctx.v_cmd, "reason": reason})
            self.ctx.v_cmd = v

    def _step_to(self, legs: str, nxt: int, r: float, source: str) -> None:
        """Record the step P(n) -> nxt (on /fggrl/step too); nxt becomes P(n)."""
        five, ctx = legs == "five", self.ctx
        rec = StepRecord(self.episode, ctx.step, ctx.epoch.name, legs, ctx.p, nxt, ctx.v_cmd, ctx.v, source,
                         ctx.margins[nxt], r, ctx.attempts if five else 1, ctx.falls if five else 0,
                         self.table.n_memorized_states(five), self.table.n_transitions)
        self.records.append(rec)
        if self.logging:
            self.emit(topics.STEP, rec.message())
        ctx.p = nxt

    def _place(self, code: int) -> None:
        for leg, s in zip(self.legs, decode(code)):
            leg.move("place", s)

    # --- registry: guards ------------------------------------------------------------------------

    @SUPERVISOR.guard
    def on_five_legs(self, ev) -> bool:
        """The robot has fallen once: it walks by the five-legged algorithm (section 5)."""
        return self.ctx.five

    @SUPERVISOR.guard
    def good_at_commanded_speed(self, ev) -> bool:
        """P(n) satisfies the rule of neighbourhood and is neither -1 nor -2 at the commanded speed (4.3)."""
        return bool(self._good[self.ctx.v_cmd][self.ctx.p])

    @SUPERVISOR.guard
    def has_candidate(self, ev) -> bool:
        """A next state P* was chosen."""
        return self.ctx.q is not None

    @SUPERVISOR.guard
    def stable(self, ev) -> bool:
        """The robot did not fall: P* is quasi-static-stable (5.1)."""
        return not self.ctx.outcome.fell

    @SUPERVISOR.guard
    def walking_on_six_legs(self, ev) -> bool:
        """The iteration was chosen by the six-legged algorithm."""
        return self.ctx.mode == "six"

    @SUPERVISOR.guard
    def attempts_left(self, ev) -> bool:
        """Fewer than learning.five_legged.attempts attempts were made from P(n) (Steps 4-5)."""
        return self.ctx.attempts < self.L.attempts

    # --- registry: actions -----------------------------------------------------------------------

    @SUPERVISOR.action
    def report_transition(self, ev) -> None:
        """Log the transition on /fggrl/supervisor."""
        self.emit(topics.SUPERVISOR, {**self._where(), "trigger": ev.event.name, "source": self.state,
                                      "dest": ev.transition.dest})

    @SUPERVISOR.action
    def start_robot(self, ev) -> None:
        """Bring the robot and the legs to the initialisation state [1 1 1 1 1 1]."""
        self.backend.start(decode(INITIAL))
        self._place(INITIAL)

    @SUPERVISOR.action
    def command_epoch(self, ev) -> None:
        """Take a new epoch's speed command; keep the speed until the first fall if the epoch says so."""
        epoch: Epoch = ev.kwargs["epoch"]
        self.ctx.epoch = epoch
        self.ctx.margins = self.tables.margins_with_deficient(epoch.deficient_legs)[1]
        self._command_speed(epoch.speed_command(self.ctx.v_cmd, self.ctx.five), f"epoch {epoch.name}")

    @SUPERVISOR.action
    def begin_step(self, ev) -> None:
        """A new step from P(n): no attempt made yet."""
        self.ctx.attempts = self.ctx.falls = 0
        self.ctx.q = None

    @SUPERVISOR.action
    def choose_at_speed(self, ev) -> None:
        """Section 4.2: a memorized transition, a memorized state or free state generation at the commanded v."""
        self.ctx.mode, self.ctx.v = "six", self.ctx.v_cmd
        self.ctx.q, self.ctx.source = self.select.six_legged(self.ctx.p, self.ctx.v)
        self._candidates()

    @SUPERVISOR.action
    def choose_slowdown(self, ev) -> None:
        """Section 4.3: free state generation at v = 1, never the table."""
        self.ctx.mode, self.ctx.v = "six", 1
        self.ctx.q, self.ctx.source = self.select.slowdown(self.ctx.p)
        self._candidates()

    @SUPERVISOR.action
    def choose_five(self, ev) -> None:
        """Section 5, Step 1 (i-iii) at the five-legged speed; no candidate when none can be generated."""
        self.ctx.mode, self.ctx.v = "five", self.L.five_speed
        self.ctx.attempts += 1
        try:
            self.ctx.q, self.ctx.source = self.select.five_legged(self.ctx.p)
        except NotGood:  # free state generation has nothing to start from: give up at once
            self.ctx.q, self.ctx.attempts = None, self.L.attempts
        self._candidates()

    @SUPERVISOR.action
    def command_touchdown(self, ev) -> None:
        """Landing legs touch down (their sub-transition, bound to the retraction)."""
        ctx = self.ctx
        ctx.iteration = it = Iteration(ctx.step, self.attempt_no, decode(ctx.p), decode(ctx.q), ctx.v, self.rule)
        for n in it.landing_legs:
            self.legs[n - 1].move("land", it.after[n - 1], it.v)

    @SUPERVISOR.action
    def command_lift(self, ev) -> None:
        """Lifting legs rise to the return position."""
        it = self.ctx.iteration
        for n in it.lifting_legs:
            self.legs[n - 1].move("lift", RETURN, it.v)

    @SUPERVISOR.action
    def command_retract(self, ev) -> None:
        """Supporting legs retract v units together; lifted legs stay lifted."""
        it = self.ctx.iteration
        for leg, a, b in zip(self.legs, it.before, it.after):
            if a != RETURN and b != RETURN:
                leg.move("support", b, it.v)
            elif a == RETURN and b == RETURN:
                leg.move("stay", RETURN, it.v)

    @SUPERVISOR.action
    def execute(self, ev) -> None:
        """The backend carries the iteration out; log each phase's margin."""
        it = self.ctx.iteration
        self.ctx.outcome = out = self.backend.execute(it)
        where = self._where()
        for name, legs in zip(("touchdown", "lift", "retract"), it.phase_states()):
            self.emit(topics.PHASE, {**where, "phase": name, "legs": legs, "margin": out.phase_margins.get(name)})

    @SUPERVISOR.action
    def reward_six(self, ev) -> None:
        """Eq. (1) from the six-legged margin of P(n+1) (the robot does not know a leg failed), table update."""
        m = self._six_margin[self.ctx.q]
        r = reward_eq1(m, self.ctx.v, self.ctx.v_cmd, self.setup.robot.nominal_margin_cm, self.L.slowdown_reward)
        self._reward(r, "eq1", m)
        self.table.end_of_iteration((self.ctx.p, self.ctx.q), r)
        self._step_to("six", self.ctx.q, r, self.ctx.source)

    @SUPERVISOR.action
    def reward_five(self, ev) -> None:
        """Step 2: the transition was stable, reward 1 (Eq. 5; or section 8's blend, a reading), table update."""
        ctx, robot = self.ctx, self.setup.robot
        r = reward_stood_five(ctx.margins[ctx.q], self.L, robot.min_margin_cm, robot.nominal_margin_cm)
        self._reward(r, "eq5", ctx.margins[ctx.q])
        self.table.end_of_iteration((ctx.p, ctx.q), r)
        self._step_to("five", ctx.q, r, ctx.source)

    @SUPERVISOR.action
    def note_fall(self, ev) -> None:
        """Step 3: remove the failed transition at once; the first fall starts five-legged walking (section 6)."""
        if self.ctx.mode == "six":
            self.ctx.attempts = self.ctx.falls = 1
        else:
            self.ctx.falls += 1
        self.table.remove_transition(self.ctx.p, self.ctx.q)
        if self._fall_reward:
            self.table.fall_reward()
        if not self.ctx.five:
            self.ctx.five = True
            self._command_speed(self.ctx.epoch.speed, "fall: five-legged walking (section 5)")
            if self._from_initial:
                self.ctx.attempts = self.L.attempts

    def _fall_event(self, stood_up_at) -> None:
        self.emit(topics.FALL, {**self._where(), "state": decode(self.ctx.p), "attempted": decode(self.ctx.q),
                                "margin": self.ctx.margins[self.ctx.q], "stood_up_at": stood_up_at})

    @SUPERVISOR.action
    def stand_up_at_p(self, ev) -> None:
        """Step 3: stand the robot up at P(n) to try again."""
        legs = decode(self.ctx.p)
        self._fall_event(legs)
        self.backend.stand_up(legs)
        self._place(self.ctx.p)

    @SUPERVISOR.action
    def stay_down(self, ev) -> None:
        """The last attempt fell: log the fall; the robot is reinitialised instead of standing up at P(n)."""
        self._fall_event(None)

    @SUPERVISOR.action
    def give_up(self, ev) -> None:
        """Step 6: reward -1.5 over the history, clear it, stand at the initialisation state."""
        self.ctx.v = self.L.five_speed
        r = reward_eq5(False, self.L)
        self._reward(r, "eq5", None)
        self.table.end_of_iteration(None, r, reset=True)
        self._step_to("five", INITIAL, r, "reset")
        self.backend.stand_up(decode(INITIAL))
        self._place(INITIAL)

    @SUPERVISOR.action
    def stop_robot(self, ev) -> None:
        """Leave the robot in its safe stop."""
        self.backend.stop(ev.kwargs.get("reason", "end of the episode"))


def load_machine_folder(folder) -> tuple[MachineSpec, MachineSpec]:
    """The machines of a ``--machines`` folder (it holds leg.toml and supervisor.toml)."""
    from pathlib import Path

    from fggrl.errors import SpecError, UsageError
    from fggrl.specs.paths import user_path

    path = user_path(folder)
    if not path.exists():
        raise UsageError(f"--machines {folder}: no such folder")
    if not path.is_dir():
        raise SpecError(path, "", "is a file: --machines names a folder holding leg.toml and supervisor.toml")
    return load_machines(path / "leg.toml", path / "supervisor.toml")


def load_machines(leg=None, supervisor=None) -> tuple[MachineSpec, MachineSpec]:
    """The leg and supervisor machine definitions (default: machines/leg.toml, machines/supervisor.toml)."""
    from fggrl.runtime.leg import LEG

    leg_path, sup_path = default_machines()
    return load_machine(leg or leg_path, LEG), load_machine(supervisor or sup_path, SUPERVISOR)
