"""The physics robot: a MuJoCo hexapod built from the hardware spec, behind the backend contract.

An iteration is played in the paper's phases (section 5.1) with the serial robot's foot targets and
inverse kinematics (fggrl.physics.robot); the robot falls when a body switch closes (the spec's
``fall_rule = "switch"``, the paper's robot's sense), or under ``"sensors"`` also when after the settle it
rests on a lifted foot or is tilted past the spec's limit (the criterion is logged). A
deficient leg (the experiment's failure) is held lifted. Each phase's body pose, switches and feet on
the floor go to /fggrl/physics, stamped with the simulated time at the end of that phase: the backend
keeps the run's simulated clock (``simulated_ns``), which a run's recorder uses as the log time (the
``simulated`` clock), so each phase sits in the log at the moment physics reached it. The phase
margins are the model's, for the log. ``seed`` seeds the spec's indefiniteness; ``variation`` is a
randomised robot (fggrl.physics.variation; default the nominal one). After a fall the robot is stood
up at the state directly (the simulated stand-up takes no simulated time). If the simulation diverges
the backend raises BackendFault with one line: the run stops safely and its log is kept.
"""

from __future__ import annotations

from fggrl.backends.base import PHASES, BackendFault, EventSink, Iteration, Outcome, RobotBackend
from fggrl.hardware.kinematics import ReachError
from fggrl.hardware.spec import Hardware
from fggrl.log.topics import PHYSICS as TOPIC
from fggrl.model.geometry import Robot, state_margin
from fggrl.physics.robot import PhysicsDiverged, PhysicsRobot
from fggrl.physics.spec import Physics
from fggrl.physics.variation import NOMINAL, Variation


class MujocoBackend(RobotBackend):
    """The MuJoCo hexapod of ``hardware`` and ``physics``, walking ``robot``'s leg-states."""

    name = "mujoco"

    def __init__(self, robot: Robot, hardware: Hardware, physics: Physics, events: EventSink | None = None,
                 deficient=(), seed=None, variation: Variation = NOMINAL):
        super().__init__(events)
        self.robot = robot
        self.sim = PhysicsRobot(robot, hardware, physics, seed, variation)
        self.deficient = tuple(deficient)
        self.state: tuple[int, ...] | None = None
        self.fallen = False
        self.stood_at_s = 0.0  # the run's simulated time when the robot last stood up
        self.now_s = 0.0  # the run's simulated time

    def simulated_ns(self) -> int:
        """The run's simulated clock, ns: time simulated since the run began (the log time of a phase's events)."""
        return round(self.now_s * 1e9)

    def set_deficient(self, legs) -> None:
        """From now on ``legs`` are held lifted (a simulated failure: the robot is not told)."""
        self.deficient = tuple(sorted(legs))
        if self.state is not None and not self.fallen:
            self.stand_up(self.state)

    def start(self, state: tuple[int, ...]) -> None:
        self.stand_up(state)

    def stand_up(self, state: tuple[int, ...]) -> None:
        self._guard(lambda: self.sim.stand(state, self.deficient))
        self.state, self.fallen = tuple(state), False
        self.stood_at_s = self.now_s

    def execute(self, iteration: Iteration) -> Outcome:
        if self.fallen or self.state != tuple(iteration.before):
            where = "lying on the ground" if self.fallen else f"at {self.state}"
            raise BackendFault(f"physics robot: commanded from {iteration.before} while {where}")
        poses = self._guard(lambda: self.sim.play(iteration))
        margins = {name: state_margin(self.robot, legs, self.deficient)
                   for name, legs in zip(PHASES, iteration.phase_states())}
        for phase, pose in poses.items():
            self.now_s = self.stood_at_s + pose.time_s
            self.events(TOPIC, {"step": iteration.step, "attempt": iteration.attempt,
                                "phase": phase, "time_s": round(self.now_s, 6), **pose.message()})
        last = list(poses)[-1]
        self.fallen = poses[last].fell
        self.state = tuple(iteration.after)
        return Outcome(self.fallen, margins, {"phase": last if self.fallen else None,
                                              "tilt_deg": poses[last].tilt_deg,
                                              "fell_by": None if poses[last].fell_by is None
                                              else str(poses[last].fell_by)})

    def _guard(self, action):
        try:
            return action()
        except (PhysicsDiverged, ReachError) as exc:
            self.fallen = True
            raise BackendFault(f"physics robot: {exc}; the simulation is stopped") from None


__all__ = ["MujocoBackend"]
