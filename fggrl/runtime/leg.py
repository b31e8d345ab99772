"""One leg as a machine over leg-states 0..5 (paper section 2, Fig. 1; docs/design.md section 1).

The triggers are the leg moves of one iteration (support, lift, stay, land) plus ``place`` (the
robot is set down at a state: start, stand-up after a fall, reinitialisation). The guards hold the
speed rules of fggrl.model.stepping; the machine's state is the leg-state at the end of the move.
"""

from __future__ import annotations

from typing import Callable

from fggrl.errors import Verdict
from fggrl.model.stepping import leg_move_name
from fggrl.runtime.registry import Registry

LEG = Registry("leg", "one leg: leg-states 0 (return) and 1..5 (support), moves of one iteration (section 2)")


class MoveRefused(Verdict):
    """A commanded leg move that the leg machine's guards refuse: a bug in whoever commanded it."""


@LEG.model_of
class Leg:
    """The model of one leg machine; ``state`` ("0".."5") is set by the machine."""

    def __init__(self, number: int, landing_rule: str, report: Callable[..., None]):
        self.number, self.landing_rule, self._report = number, landing_rule, report

    @property
    def position(self) -> int:
        return int(self.state)

    def move(self, name: str, target: int, v: int | None = None) -> None:
        """Fire ``name`` towards leg-state ``target`` at speed ``v``; MoveRefused if no transition allows it."""
        from transitions import MachineError

        try:
            ok = self.trigger(name, target=str(target), v=v)
        except MachineError:
            ok = False
        if not ok:
            raise MoveRefused(f"leg {self.number}: {name} {self.state} -> {target} at v={v} is not a legal move")

    # --- registry: guards
    @LEG.destination_guard
    def reaches_target(self, ev) -> bool:
        """The transition ends in the leg-state the supervisor commands."""
        return ev.transition.dest == ev.kwargs["target"]

    @LEG.guard
    def speed_allows(self, ev) -> bool:
        """The move is legal at the iteration's speed under the robot's landing rule (leg_move_name, section 1)."""
        t = ev.transition
        return leg_move_name(int(t.source), int(t.dest), ev.kwargs["v"], self.landing_rule) == ev.event.name

    # --- registry: actions
    @LEG.action
    def report_move(self, ev) -> None:
        """Log the move on /fggrl/leg."""
        t = ev.transition
        self._report(self.number, ev.event.name, int(t.source), int(t.dest), ev.kwargs["v"])
