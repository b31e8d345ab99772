"""What one episode is made of and how it is judged (section 6), shared by every engine.

``Setup`` bundles the specs of a run; ``StepRecord`` is one step as the public ``/fggrl/step``
topic records it; ``judge`` applies the success criteria of section 6.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from functools import cached_property
from pathlib import Path

from fggrl.errors import FggrlError
from fggrl.model.geometry import EPS, Robot
from fggrl.model.state import decode
from fggrl.model.tables import SuccessorSets, Tables, build_tables
from fggrl.specs.experiment import Epoch, Experiment, check_against_robot, load_experiment, resolve
from fggrl.specs.learning import FiveLeggedSuccess, JudgedSteps, Learning, SuccessBound, SuccessMargin, load_learning
from fggrl.specs.robot import load_robot
from fggrl.specs.paths import user_path

SOURCES = ("memorized-transition", "memorized-state", "fsg", "reset")


@dataclass(slots=True)
class StepRecord:
    episode: int
    step: int  # 1-based
    epoch: str
    legs: str  # "six" or "five"
    state: int  # P(n), a state code
    next: int  # P(n+1)
    v_commanded: int
    v_used: int
    source: str
    margin: float | None  # quasi-static margin of next, deficient legs removed; None if a side has no support
    reward: float
    attempts: int
    falls: int
    memorized_states: int
    memorized_transitions: int

    def message(self) -> dict:
        """The ``/fggrl/step`` message: states as six ints."""
        d = asdict(self)
        d["state"], d["next"] = list(decode(self.state)), list(decode(self.next))
        return d


@dataclass
class Setup:
    """The specs of one run and what is derived from them once."""

    robot: Robot
    learning: Learning
    experiment: Experiment
    paths: dict[str, str] = field(default_factory=dict)

    @cached_property
    def tables(self) -> Tables:
        return build_tables(self.robot)

    @cached_property
    def successor_sets(self) -> SuccessorSets:
        return SuccessorSets(self.tables)

    @classmethod
    def load(cls, experiment: str | Path | None = None, robot: str | Path | None = None,
             learning: str | Path | None = None) -> "Setup":
        exp = load_experiment(experiment)
        robot_path = user_path(robot) if robot else resolve(exp, exp.robot_path)
        learning_path = user_path(learning) if learning else resolve(exp, exp.learning_path)
        robot_spec = load_robot(robot_path)
        check_against_robot(exp, robot_spec)
        return cls(robot_spec, load_learning(learning_path), exp,
                   {"experiment": exp.source, "robot": str(robot_path), "learning": str(learning_path)})

    def texts(self) -> dict[str, str]:
        """The TOML text of each spec file, keyed robot/learning/experiment (to store in a log)."""
        return {name: Path(path).read_text() for name, path in self.paths.items()}


def setup_from_texts(robot: str, learning: str, experiment: str, origin: str = "log") -> Setup:
    """The specs of a run from their TOML texts (as a log stores them under ``spec.*``)."""
    from fggrl.specs import experiment as e
    from fggrl.specs import learning as lg
    from fggrl.specs import robot as r
    from fggrl.specs.schema import load_text

    def spec(text, name, schema, check):
        where = f"{origin} spec.{name}"
        return load_text(text, where, schema, check), where

    return Setup(r.robot_from_dict(*spec(robot, "robot", r.ROBOT_SCHEMA, r.check_consistency)),
                 lg.learning_from_dict(*spec(learning, "learning", lg.LEARNING_SCHEMA, lg.check_consistency)),
                 e.experiment_from_dict(*spec(experiment, "experiment", e.EXPERIMENT_SCHEMA, e.check_consistency)))


def setup_of(contents) -> Setup:
    """The setup a log stores (its ``spec.*`` metadata): what check, replay and upgrade rebuild a run from."""
    md = contents.metadata
    missing = [k for k in ("spec.robot", "spec.learning", "spec.experiment") if k not in md]
    if missing:
        raise FggrlError(f"{contents.path}: the log does not store {', '.join(missing)}; it cannot be checked")
    return setup_from_texts(md["spec.robot"], md["spec.learning"], md["spec.experiment"], origin=contents.path)


def epoch_records(records: list[StepRecord], epoch: Epoch) -> list[StepRecord]:
    first, last = epoch.first_step, epoch.last_step
    return [r for r in records if first <= r.step <= last]


def walked(r: StepRecord) -> bool:
    """The robot made the transition this step records: it is not a reset to the initialisation state."""
    return r.source != "reset"


def walked_without_falling(r: StepRecord) -> bool:
    """The step was walked and none of its attempts fell."""
    return walked(r) and r.falls == 0


def above(margin: float, bound_cm: float, inclusive: bool) -> bool:
    """Section 6's "larger than 6 cm" (strict), or at least 6 cm (reading success_bound = "inclusive")."""
    return margin >= bound_cm - EPS if inclusive else margin > bound_cm


def epoch_succeeded(records: list[StepRecord], epoch: Epoch, learning: Learning) -> bool:
    """Section 6's success criteria, counting only the steps the robot walked.

    The text: A and C succeed "if the robot achieves a walk with continuous stability margin
    larger than 6 cm in the last ten steps"; E "if the robot can achieve a continuous stable walk
    with five legs in the last ten steps". Both speak of a walk, so a step counts only as what the
    robot walked in it:

    - A reset (Step 6 of section 5: three failed attempts, then P(n+1) := [1 1 1 1 1 1]) is not a
      walking step. The robot fell three times and was placed at the initialisation state; its
      record's margin is that state's, not a margin the walk achieved.
    - A step whose attempts fell (Steps 3-5) is not part of a walk with continuous stability: the
      robot lay on its switches within that step. Section 7 says why the falls stay off the
      figures ("the attempts are not considered as real steps"), not that they were stable.

    Reading ``judged_steps``: "last-ten" (the default) judges the epoch's last ten steps as numbered;
    "last-ten-walked" the last ten that the robot walked at the commanded speed, resets and slowed steps
    skipped. Reading ``success_bound``: "larger than 6 cm" as > 6 ("strict", the default) or >= 6.

    So A and C need each of their last ten steps walked without a fall and above the margin
    (reading ``success_margin = "every"``) or walked without a fall with their mean above it
    (``"mean"``). E reads ``five_legged_success``: ``"first-attempt"`` (the default) each step a
    five-legged step walked at its first attempt; ``"no-fall"`` each step walked without a fall;
    ``"no-reset"`` each step walked, a fall retried within the step allowed (section 7: "the learned
    pattern is preserved, with occasional falls and recoveries"). No reading counts a reset. A robot
    that never rose (every step a reset) therefore never succeeds.
    """
    s, readings = epoch.success, learning.readings
    judged = epoch_records(records, epoch)
    if readings.judged_steps is JudgedSteps.LAST_TEN_WALKED:  # the last ten steps walked at the commanded speed
        judged = [r for r in judged if walked(r) and r.v_used == r.v_commanded]
    last = judged[-s.last_steps:]
    if len(last) < s.last_steps:
        return False
    if s.kind == "margin-above":
        if not all(walked_without_falling(r) and r.margin is not None for r in last):
            return False
        margins = [r.margin for r in last]
        inclusive = readings.success_bound is SuccessBound.INCLUSIVE
        if readings.success_margin is SuccessMargin.MEAN:
            return above(sum(margins) / len(margins), s.margin_cm, inclusive)
        return all(above(m, s.margin_cm, inclusive) for m in margins)
    mode = learning.readings.five_legged_success
    if mode is FiveLeggedSuccess.NO_FALL:
        return all(walked_without_falling(r) for r in last)
    if mode is FiveLeggedSuccess.NO_RESET:
        return all(walked(r) for r in last)
    return all(r.legs == "five" and r.attempts == 1 and walked(r) for r in last)


def judge(records: list[StepRecord], setup: Setup) -> dict[str, bool]:
    """Success per epoch with a criterion, and ``all`` of them together."""
    out = {e.name: epoch_succeeded(records, e, setup.learning) for e in setup.experiment.criteria}
    out["all"] = all(out.values())
    return out
