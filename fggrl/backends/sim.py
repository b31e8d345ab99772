"""The simulated robot: the stability geometry of the robot spec, with deficient legs (sections 2, 5.1).

An iteration is carried out in its phases (Iteration.phase_states); the margin after each phase is
the support polygon's with the deficient legs removed (a deficient leg never supports, whatever it
is commanded). The robot falls when the margin at the end of the retraction is below the robot's
minimum: quasi-static stability, section 5.1. Which legs are deficient is the experiment's choice,
told at each epoch change (``set_deficient``); the supervisor is not told.
"""

from __future__ import annotations

from fggrl.backends.base import PHASES, BackendFault, EventSink, Iteration, Outcome, RobotBackend
from fggrl.model.geometry import is_stable
from fggrl.model.state import encode
from fggrl.model.tables import Tables



class SimBackend(RobotBackend):
    """The simulated robot of ``tables.robot``; ``deficient`` legs never support."""

    name = "sim"

    def __init__(self, tables: Tables, events: EventSink | None = None, deficient=()):
        super().__init__(events)
        self.tables, self.robot = tables, tables.robot
        self.state: tuple[int, ...] | None = None
        self.fallen = False
        self.set_deficient(deficient)

    def set_deficient(self, legs) -> None:
        """From now on ``legs`` (numbers 1..6) never support."""
        self.deficient = tuple(sorted(legs))
        self._margins = self.tables.margins_with_deficient(self.deficient)[1]

    def start(self, state: tuple[int, ...]) -> None:
        self.state, self.fallen = tuple(state), False

    def execute(self, iteration: Iteration) -> Outcome:
        if self.fallen or self.state != tuple(iteration.before):
            where = "lying on the ground" if self.fallen else f"at {self.state}"
            raise BackendFault(f"simulated robot: commanded from {iteration.before} while {where}")
        margins = {name: self._margins[encode(legs)] for name, legs in zip(PHASES, iteration.phase_states())}
        self.fallen = not is_stable(margins["retract"], self.robot)
        self.state = tuple(iteration.after)
        return Outcome(self.fallen, margins)

    def stand_up(self, state: tuple[int, ...]) -> None:
        self.state, self.fallen = tuple(state), False
