"""Theorems 1-5 as properties of real runs (issue: replay and verification of logs).

A hypothesis state machine drives the supervisor with random speed commands, leg failures and
forced falls and checks the paper's invariants after every step; a second property runs random
experiment schedules end to end and passes each log through ``fggrl check``.
"""

import hypothesis.strategies as st
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis.stateful import RuleBasedStateMachine, initialize, invariant, precondition, rule

from fggrl.backends.base import Outcome
from fggrl.backends.sim import SimBackend
from fggrl.cli import main
from fggrl.episode import Setup
from fggrl.model.state import INITIAL_STATE, decode, encode
from fggrl.model.stepping import is_successor
from fggrl.runtime.models import load_machines
from fggrl.specs.learning import READING_TYPES
from fggrl.specs.paths import SPECS_DIR
from fggrl.runtime.recorder import MemoryWriter, Recorder
from fggrl.runtime.supervisor import Supervisor
from fggrl.specs.experiment import Epoch

SETUP = Setup.load()
TABLES, L = SETUP.tables, SETUP.learning
MACHINES = load_machines()
BOUND = SETUP.robot.theorem1_bound_cm


class ShakyRobot(SimBackend):
    """The simulated robot, plus falls forced from outside (a push, a slip)."""

    push = False

    def execute(self, iteration):
        out = super().execute(iteration)
        if self.push and not out.fell:
            self.push, self.fallen = False, True
            return Outcome(True, out.phase_margins, {"pushed": True})
        return out


class SupervisorRun(RuleBasedStateMachine):
    @initialize(seed=st.integers(0, 2**31), speed=st.sampled_from([1, 2, 3, 4]))
    def start(self, seed, speed):
        self.robot = ShakyRobot(TABLES)
        self.writer = MemoryWriter()
        self.rec = Recorder(self.writer)
        self.sup = Supervisor(SETUP, self.robot, seed, emit=self.rec, machines=MACHINES)
        self.sup.begin()
        self.step, self.epochs, self.deficient, self.v_cmd = 0, 0, (), speed
        self._epoch(speed)

    def _epoch(self, speed, deficient=None):
        self.epochs += 1
        if deficient is not None:
            self.deficient = deficient
            self.robot.set_deficient(deficient)
        self.sup.new_epoch(Epoch(f"X{self.epochs}", self.step + 1, 10_000, speed, self.deficient, False, None))

    @rule(speed=st.sampled_from([1, 2, 3, 4]))
    def command_speed(self, speed):
        self.v_cmd = speed
        self._epoch(speed)

    @rule(leg=st.sampled_from([1, 6]))
    def fail_rear_leg(self, leg):
        self._epoch(self.v_cmd, (leg,))

    @rule()
    def push(self):
        self.robot.push = True

    @rule(n=st.integers(1, 25))
    def walk(self, n):
        for _ in range(n):
            self.step += 1
            self.rec.at(self.step)
            r = self.sup.take_step(self.step)
            self.check(r)

    def check(self, r):
        p, q = r.state, r.next
        assert r.step == self.step
        if r.legs == "six":
            # Theorem 5 / section 3.2: a six-legged step never leaves the good states at its speed
            assert TABLES.is_good(p, r.v_used) and TABLES.ssrn[q] and TABLES.is_good(q, r.v_used)
            assert is_successor(p, q, r.v_used, TABLES.rule)
            # section 4.3: v = 1 only while P is not good at the commanded speed
            assert r.v_used == (r.v_commanded if TABLES.is_good(p, r.v_commanded) else 1)
            # Theorem 1 on six legs
            assert TABLES.margin[q] >= BOUND
            if not self.deficient:
                assert r.margin >= BOUND
        else:
            assert 1 <= r.attempts <= L.attempts and r.v_used == L.five_speed
            if r.source == "reset":
                assert decode(q) == INITIAL_STATE and r.falls == r.attempts == L.attempts
            else:
                assert r.falls == r.attempts - 1 and is_successor(p, q, r.v_used, TABLES.rule)
        assert r.memorized_transitions == self.sup.learner.n_transitions == len(self.sup.learner.transitions())

    @invariant()
    def utilities_stay_in_range(self):
        if hasattr(self, "sup"):
            assert all(L.min_transition <= u <= L.max_utility for _, _, u in self.sup.learner.transitions())

    @invariant()
    def robot_stands_where_the_supervisor_thinks(self):
        if hasattr(self, "sup") and self.sup.records:
            assert self.robot.state == decode(self.sup.records[-1].next) and not self.robot.fallen


TestSupervisorRun = SupervisorRun.TestCase
TestSupervisorRun.settings = settings(max_examples=25, stateful_step_count=20, deadline=None,
                                      suppress_health_check=[HealthCheck.too_slow])


schedules = st.lists(st.tuples(st.sampled_from([1, 2, 3, 4]), st.integers(3, 40)), min_size=1, max_size=4)


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(seed=st.integers(0, 2**31), schedule=schedules, fail=st.sampled_from([None, 1, 6]))
def test_random_schedules_pass_fggrl_check(tmp_path_factory, seed, schedule, fail):
    d = tmp_path_factory.mktemp("sched")
    epochs = []
    for i, (v, n) in enumerate(schedule):
        epochs.append(f'[[epochs]]\nname = "S{i}"\nsteps = {n}\nspeed = {v}\n')
    if fail:
        epochs.append(f'[[epochs]]\nname = "F"\nsteps = 30\nspeed = 1\ndeficient_legs = [{fail}]\n'
                      f'keep_speed_until_first_fall = true\n')
    spec = d / "exp.toml"
    spec.write_text('name = "random"\nrobot = "ea308.toml"\nlearning = "learning.toml"\n\n' + "\n".join(epochs))
    out = d / "run.mcap"
    assert main(["run", "--experiment", str(spec), "--seed", str(seed), "--out", str(out), "--no-plot"]) == 0
    assert main(["check", str(out)]) == 0



READING_CHOICES = {name: ([False, True] if kind is bool else [m.value for m in kind])
                   for name, kind in READING_TYPES.items()}


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture],
          phases=[Phase.explicit, Phase.reuse, Phase.generate])  # no shrinking: each example is a whole run
@given(seed=st.integers(0, 2**31),
       readings=st.fixed_dictionaries({k: st.sampled_from(v) for k, v in READING_CHOICES.items()}))
def test_logs_under_any_readings_pass_fggrl_check(tmp_path_factory, seed, readings):
    """The checker rebuilds every rule under every reading (a fall's shares of the give-up reward, a
    give-up at the first fall, a slowed step paid by its margin), so a correct run's log passes."""
    import json

    d = tmp_path_factory.mktemp("readings")
    head = (SPECS_DIR / "learning.toml").read_text().partition("[readings]")[0]
    lines = [f"{k} = {json.dumps(v)}" for k, v in readings.items()]  # (a JSON string or bool is TOML's too)
    (d / "learning.toml").write_text(head + "[readings]\n" + "\n".join(lines) + "\n")
    (d / "ea308.toml").write_text((SPECS_DIR / "ea308.toml").read_text())
    epochs = [("A", 30, 1, ""), ("B", 10, 4, ""), ("C", 20, 2, ""), ("D", 10, 3, ""),
              ("E", 40, 1, "deficient_legs = [6]\nkeep_speed_until_first_fall = true\n")]
    spec = d / "exp.toml"
    spec.write_text('name = "readings"\nrobot = "ea308.toml"\nlearning = "learning.toml"\n\n' + "\n".join(
        f'[[epochs]]\nname = "{n}"\nsteps = {k}\nspeed = {v}\n{extra}' for n, k, v, extra in epochs))
    out = d / "run.mcap"
    assert main(["run", "--experiment", str(spec), "--seed", str(seed), "--out", str(out), "--no-plot"]) == 0
    assert main(["check", str(out)]) == 0
