"""The 3D scene of a run (/tf, /fggrl/scene) and its readable events (/fggrl/events), built from the run's events.

A ``SceneBuilder`` sees every event the recorder logs, ``(topic, message, log_time_ns)``, and answers
the Foxglove messages to log beside it, at the same log time. The robot is drawn at the end of each
phase of each iteration (section 5.1: touchdown, lift, retract) from the leg-states of /fggrl/phase;
the body advances v units per retraction; after a fall it lies tilted until the next iteration.
The scene is derived data: nothing of the run depends on it.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Callable

from fggrl.log import topics as T
from fggrl.log.writer import Encoded
from fggrl.model.geometry import is_stable
from fggrl.model.state import RETURN
from fggrl.view import messages as M
from fggrl.view.events import EventLines
from fggrl.view.frames import CM, RobotFrames

SUPPORTING = M.color(0.2, 0.75, 0.3)
LIFTED = M.color(0.25, 0.5, 1.0)
DEFICIENT = M.color(0.55, 0.55, 0.55, 0.8)
COLOURS = {"supporting": SUPPORTING, "lifted": LIFTED, "deficient": DEFICIENT}
BODY = M.color(0.85, 0.85, 0.8, 0.9)
POLYGON = M.color(1.0, 0.8, 0.1)
STABLE = M.color(0.2, 0.8, 0.3)
UNSTABLE = M.color(0.95, 0.2, 0.15)
FALL = M.color(0.95, 0.2, 0.15, 0.8)
FALLEN_TILT = 0.4  # rad about the forward axis: how a fallen body is drawn
FALLEN_HEIGHT = 0.35  # of the standing height


class SceneBuilder:
    """Turns a run's events into /tf, /fggrl/scene and /fggrl/events messages.

    ``deficient_at(step)`` gives the legs that cannot support at a step (a simulated failure; empty
    for a real robot, which reports its own falls). Each phase's transforms that changed are stamped
    with the phase's time. With ``every_phase`` (a robot in real time, whose phases last a fraction of
    a second) /tf and the scene go out at every phase, and at once after a fall. Else (a logical clock
    puts a step's events, all its attempts' phases included, nanoseconds apart) they go out once per
    step, with the step's record (/fggrl/step): /tf holds every phase of every attempt of the step, each
    transform stamped with its phase's time, and the scene draws the robot as the step leaves it, with
    a marker for each fall of the step (a give-up's last fall, which follows the step's record, goes
    out at once). Every ``REFRESH_STEPS`` steps the message holds every transform
    and the body, so that a viewer that seeks or connects late has the whole robot within that many
    steps.
    """

    REFRESH_STEPS = 50

    def __init__(self, frames: RobotFrames, experiment, deficient_at: Callable[[int], tuple[int, ...]], *,
                 every_phase: bool = False):
        self.frames, self.robot = frames, frames.robot
        self.deficient_at, self.every_phase = deficient_at, every_phase
        self.events = EventLines(experiment, deficient_at)
        self.legs: tuple[int, ...] | None = None
        self.v = 1
        self.y = 0.0  # metres walked
        self.fallen = False
        self.falls = 0
        self._sent: dict[str, str] = {}  # child frame -> the transform tail last sent
        self._stamped: dict[str, int] = {}  # child frame -> the time it was last sent at
        self._pending: list[str] = []  # transforms of the phases not sent yet
        self._refreshed_at: int | None = None  # step of the last whole message
        self._due: tuple[int, object] | None = None  # (step, margin) of the robot to draw at the step's end
        self._markers: list[dict] = []  # falls of this step, not sent yet
        self._step_logged: int | None = None  # the last step whose /fggrl/step record went by
        self._robot = lru_cache(maxsize=4096)(self._robot_tail)
        self._body = lru_cache(maxsize=4)(self._body_tail)

    def __call__(self, topic: str, message: dict, ns: int) -> list[tuple[str, object]]:
        out: list[tuple[str, object]] = [(T.EVENTS, line) for line in self.events(topic, message, ns)]
        if topic == T.LEG:
            self.v = message["v"]
        elif topic == T.PHASE:
            self.fallen = False
            retract = message["phase"] == "retract"
            if retract:
                self.y += self.v * self.robot.unit_cm * CM
            self.legs = tuple(message["legs"])
            self._stamp(ns)
            if self.every_phase:
                out += self._send(ns, message["step"], message["margin"])
            elif retract:
                self._due = (message["step"], message["margin"])
        elif topic == T.FALL and self.legs is not None:
            self.fallen = True
            self.falls += 1
            self._markers.append(M.entity(ns, "world", f"fall-{self.falls}", frame_locked=False,
                                          cubes=[M.cube((0, self.y, 0.002), (0.04, 0.04, 0.004), FALL)]))
            self._stamp(ns)
            self._due = (message["step"], message["margin"])
            if self.every_phase or message["step"] == self._step_logged:  # a give-up's fall follows its step
                out += self._send(ns, *self._due)
        elif topic in (T.STEP, T.RUN):  # the step is over (or the run, half-way)
            if topic == T.STEP:
                self._step_logged = message["step"]
            if self._due is not None:
                out += self._send(ns, *self._due)
        return out

    # --- drawing ---------------------------------------------------------------------------------

    def _links(self):
        """(child frame, transform tail) of every frame of the robot as it stands now."""
        yield "body", self._body(round(self.y, M.DIGITS), self.fallen)
        for n, s in enumerate(self.legs, start=1):
            yield from self.frames.leg_pose(n, s).tails

    def _body_tail(self, y: float, fallen: bool) -> str:
        return M.tail(body_transform(0, self.frames, y, fallen))

    def _stamp(self, ns: int, whole: bool = False) -> None:
        """Queue the transforms that changed at time ``ns``; if ``whole``, also those that did not."""
        for child, rest in self._links():
            if self._sent.get(child) != rest or (whole and self._stamped.get(child) != ns):
                self._sent[child], self._stamped[child] = rest, ns
                self._pending.append(M.stamped(ns, rest))

    def _send(self, ns: int, step: int, margin) -> list[tuple[str, Encoded]]:
        whole = self._refreshed_at is None or step - self._refreshed_at >= self.REFRESH_STEPS
        entities = [M.stamped(ns, self._robot(self.legs, self.deficient_at(step), self.fallen, margin))]
        entities += [M.encode(e) for e in self._markers]
        self._markers.clear()
        self._due = None
        if whole:
            self._refreshed_at = step
            self._stamp(ns, whole=True)
            entities.append(M.encode(body_entity(ns, self.frames)))
        out = [(T.TF, Encoded('{"transforms":[' + ",".join(self._pending) + "]}"))] if self._pending else []
        self._pending.clear()
        out.append((T.SCENE, Encoded('{"deletions":[],"entities":[' + ",".join(entities) + "]}")))
        return out

    def _robot_tail(self, legs, deficient, fallen: bool, margin) -> str:
        kinds = ["deficient" if n in deficient else ("lifted" if s == RETURN else "supporting")
                 for n, s in enumerate(legs, start=1)]
        poses = [self.frames.leg_pose(n, s) for n, s in enumerate(legs, start=1)]
        return M.tail(robot_entity(0, self.frames, list(zip(poses, kinds)), margin, fallen))


def robot_entity(ns: int, frames: RobotFrames, legs, margin, fallen: bool) -> dict:
    """Entity ``robot`` in frame ``body``: each leg ``(LegPose, kind)`` as a line coloured by its kind
    (supporting, lifted, deficient), the support polygon through the supporting feet, the centre of
    gravity and the margin, green when stable and red below the minimum margin or after a fall."""
    h = frames.height
    lines = [M.line("LINE_STRIP", pose.points, COLOURS[kind]) for pose, kind in legs]
    feet = [(pose.foot[0], pose.foot[1]) for pose, kind in legs if kind == "supporting"]
    if len(feet) >= 2:
        lines.append(M.line("LINE_LOOP", [(x, y, -h) for x, y in hull(feet)], POLYGON, thickness=0.002))
    mark = STABLE if is_stable(margin, frames.robot) and not fallen else UNSTABLE
    words = "fallen" if fallen else ("no support" if margin is None else f"margin {margin:.2f} cm")
    return M.entity(ns, "body", "robot", lines=lines, spheres=[M.sphere((0, 0, 0), 0.015, mark)],
                    texts=[M.text((0, 0, 0.05), words, mark)])


def body_entity(ns: int, frames: RobotFrames) -> dict:
    """Entity ``body``: a plate joining the hips."""
    return M.entity(ns, "body", "body", cubes=[M.cube((0, 0, 0), frames.body_size, BODY)])


def body_transform(ns: int, frames: RobotFrames, y: float, fallen: bool) -> dict:
    """``world`` -> ``body``: standing over the ground, or lowered and tilted after a fall."""
    h = frames.height
    return M.transform(ns, "world", "body", M.vector(0, y, h * FALLEN_HEIGHT if fallen else h),
                       M.about("y", FALLEN_TILT) if fallen else M.IDENTITY)


def hull(points):
    """The convex hull of 2-D points, counter-clockwise (Andrew's monotone chain)."""
    pts = sorted(set(points))
    if len(pts) <= 2:
        return pts

    def half(seq):
        out = []
        for p in seq:
            while len(out) >= 2 and _cross(out[-2], out[-1], p) <= 0:
                out.pop()
            out.append(p)
        return out[:-1]

    return half(pts) + half(reversed(pts))


def _cross(o, a, b) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
