"""The interface every robot backend offers the supervisor (docs/design.md section 5).

The supervisor commands one iteration's leg moves; the backend carries them out in the paper's
phases (section 5.1: landing legs touch down, lifting legs rise, supporting legs retract) and
reports whether the robot fell. After a fall the supervisor asks it to stand up at P(n).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Callable

from fggrl.model.state import RETURN
from fggrl.model.stepping import phases, touchdown_of

EventSink = Callable[[str, dict], None]  # (topic, message) -> None; the run's log
PHASES = ("touchdown", "lift", "retract")  # the phases of one iteration (section 5.1)


@dataclass(frozen=True)
class Iteration:
    """One commanded iteration: from ``before`` (P(n)) to ``after`` at speed ``v``."""

    step: int
    attempt: int
    before: tuple[int, ...]
    after: tuple[int, ...]
    v: int
    landing_rule: str

    @property
    def landing_legs(self) -> tuple[int, ...]:
        return tuple(i + 1 for i, (a, b) in enumerate(zip(self.before, self.after)) if a == RETURN and b != RETURN)

    @property
    def lifting_legs(self) -> tuple[int, ...]:
        return tuple(i + 1 for i, (a, b) in enumerate(zip(self.before, self.after)) if a != RETURN and b == RETURN)

    @property
    def supporting_legs(self) -> tuple[int, ...]:
        """Legs that support at the end of the iteration (they retract together)."""
        return tuple(i + 1 for i, b in enumerate(self.after) if b != RETURN)

    def touchdown(self, leg: int) -> int:
        return touchdown_of(self.after[leg - 1], self.v, self.landing_rule)

    def phase_states(self) -> tuple[tuple[int, ...], tuple[int, ...], tuple[int, ...]]:
        """Leg-states after touch-down, after lift, after retraction."""
        return phases(self.before, self.after, self.v, self.landing_rule)


@dataclass
class Outcome:
    fell: bool
    phase_margins: dict[str, float | None] = field(default_factory=dict)  # "touchdown", "lift", "retract"
    detail: dict = field(default_factory=dict)


class BackendFault(Exception):
    """The robot stopped answering, answered garbage, or went away: the run must stop safely."""


class RobotBackend(ABC):
    name = "abstract"
    realtime = False  # True for a robot driven in real time: its log is on the wall clock

    def __init__(self, events: EventSink | None = None):
        self.events: EventSink = events or (lambda topic, msg: None)

    @abstractmethod
    def start(self, state: tuple[int, ...]) -> None:
        """Bring the robot to ``state`` (the initialisation state) before the first iteration."""

    @abstractmethod
    def execute(self, iteration: Iteration) -> Outcome:
        """Carry out one iteration in its phases; report whether the robot fell."""

    @abstractmethod
    def stand_up(self, state: tuple[int, ...]) -> None:
        """After a fall: stand the robot up again at ``state`` (P(n), section 5 Step 3)."""

    def simulated_ns(self) -> int | None:
        """The robot's simulated clock in ns (a physics robot: time simulated since the run began), or None if
        it has none; a run logs on it (the ``simulated`` clock) when it has one."""
        return None

    def set_deficient(self, legs) -> None:
        """An experiment's leg failure. Only a simulated robot can fail a leg; a real one ignores it."""

    def stop(self, reason: str) -> None:
        """Leave the robot in a safe stop (servos held or released, per the spec)."""

    def close(self) -> None:
        """Release the connection."""
