"""The 3D scene of a run (/tf_static, /tf, /fggrl/scene) and its readable events (/fggrl/events), built from the run's events.

A ``SceneBuilder`` sees every event the recorder logs, ``(topic, message, log_time_ns)``, and answers
the Foxglove messages to log beside it, at the same log time. The robot is drawn at the end of each
phase of each iteration (section 5.1: touchdown, lift, retract) from the leg-states of /fggrl/phase;
the body advances v units (forward, +x: REP 103) per retraction; after a fall it lies tilted until the
next iteration. The scene is derived data: nothing of the run depends on it.

Seek-safe: a viewer that seeks (or connects late) shows, of each topic, the last message before the
new time. So /tf_static (the fixed frames) goes out once, first, and with the run's start the robot
standing at the initial state (section 5); every /tf message holds every moving frame; every
/fggrl/scene message draws the whole robot (body plate, legs, feet, leg numbers, support
polygon, centre of gravity and margin).
"""

from __future__ import annotations

from functools import lru_cache
from typing import Callable

from fggrl.log import topics as T
from fggrl.log.writer import Encoded
from fggrl.model.geometry import is_stable, state_margin
from fggrl.model.state import INITIAL_STATE, RETURN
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
LABEL = M.color(1.0, 1.0, 1.0)
FALLEN_TILT = 0.4  # rad about the forward axis (x): how a fallen body is drawn
FALLEN_HEIGHT = 0.35  # of the standing height


class SceneBuilder:
    """Turns a run's events into /tf_static, /tf, /fggrl/scene and /fggrl/events messages.

    ``deficient_at(step)`` gives the legs that cannot support at a step (a simulated failure; empty
    for a real robot, which reports its own falls). With ``every_phase`` (a robot in real time, whose
    phases last a fraction of a second) /tf and the scene go out at every phase, and at once after a
    fall. Else (a logical clock puts a step's events, all its attempts' phases included, nanoseconds
    apart) they go out once per step, with the step's record (/fggrl/step): /tf holds every phase of
    every attempt of the step, each transform stamped with its phase's time, and the scene draws the
    robot as the step leaves it, with a marker for each fall of the step (a give-up's last fall, which
    follows the step's record, goes out at once).

    Each /tf message begins with every moving frame as the previous message left it, stamped 1 ns
    before the message's first phase, then the frames that each phase changed: so a message holds the
    whole robot, and a viewer that interpolates between stamps holds the robot still between steps
    instead of gliding from one step's pose to the next.
    """

    def __init__(self, frames: RobotFrames, experiment, deficient_at: Callable[[int], tuple[int, ...]], *,
                 every_phase: bool = False):
        self.frames, self.robot = frames, frames.robot
        self.deficient_at, self.every_phase = deficient_at, every_phase
        self.events = EventLines(experiment, deficient_at)
        self.legs: tuple[int, ...] | None = None
        self.v = 1
        self.x = 0.0  # metres walked forward
        self.fallen = False
        self.falls = 0
        self._static_sent = False
        self._sent: dict[str, str] = {}  # child frame -> the transform tail last sent
        self._sent_legs: tuple[int, ...] | None = None  # the leg-states whose transforms were last sent
        self._pending: list[str] = []  # transforms of the phases not sent yet
        self._due: tuple[int, object] | None = None  # (step, margin) of the robot to draw at the step's end
        self._markers: list[dict] = []  # falls of this step, not sent yet
        self._step_logged: int | None = None  # the last step whose /fggrl/step record went by
        self._robot = lru_cache(maxsize=4096)(self._robot_tail)
        self._margin = lru_cache(maxsize=4096)(self._margin_tail)
        self._body = lru_cache(maxsize=4)(self._body_tail)
        self._plate = M.tail(body_entity(0, frames))

    def __call__(self, topic: str, message: dict, ns: int) -> list[tuple[str, object]]:
        out: list[tuple[str, object]] = []
        if not self._static_sent:
            self._static_sent = True
            out.append((T.TF_STATIC, {"transforms": [M.transform(ns, *link) for link in self.frames.static_links]}))
        out += [(T.EVENTS, line) for line in self.events(topic, message, ns)]
        if topic == T.LEG:
            self.v = message["v"]
        elif topic == T.PHASE:
            self.fallen = False
            retract = message["phase"] == "retract"
            if retract:
                self.x += self.v * self.robot.unit_cm * CM
            self.legs = tuple(message["legs"])
            self._stamp(ns)
            if self.every_phase:
                out += self._send(ns, message["step"], message.get("margin"))
            elif retract:
                self._due = (message["step"], message.get("margin"))
        elif topic == T.FALL and self.legs is not None:
            self.fallen = True
            self.falls += 1
            self._markers.append(M.entity(ns, "world", f"fall-{self.falls}", frame_locked=False,
                                          cubes=[M.cube((self.x, 0, 0.002), (0.04, 0.04, 0.004), FALL)]))
            self._stamp(ns)
            self._due = (message["step"], message.get("margin"))
            if self.every_phase or message["step"] == self._step_logged:  # a give-up's fall follows its step
                out += self._send(ns, *self._due)
        elif topic == T.RUN and message.get("event") == "start" and self.legs is None:
            # the robot standing at the initial state, so that there is a whole robot from the log's start
            self.legs = INITIAL_STATE
            self._stamp(ns)
            out += self._send(ns, 1, state_margin(self.robot, INITIAL_STATE, self.deficient_at(1)))
        elif topic in (T.STEP, T.RUN):  # the step is over (or the run, half-way)
            if topic == T.STEP:
                self._step_logged = message["step"]
            if self._due is not None:
                out += self._send(ns, *self._due)
        return out

    # --- drawing ---------------------------------------------------------------------------------

    def _body_tail(self, x: float, fallen: bool) -> str:
        return M.tail(body_transform(0, self.frames, x, fallen))

    def _stamp(self, ns: int) -> None:
        """Queue the transforms that changed at time ``ns``; a new message first holds the robot as it was."""
        sent, pending = self._sent, self._pending
        if not pending and sent:
            held = M.stamped(ns - 1, "")
            pending += [held + rest for rest in sent.values()]
        now = M.stamped(ns, "")
        body = self._body(round(self.x, M.DIGITS), self.fallen)
        if sent.get("body") != body:
            sent["body"] = body
            pending.append(now + body)
        legs, before = self.legs, self._sent_legs
        for n, s in enumerate(legs, start=1):
            if before is not None and before[n - 1] == s:
                continue  # the same leg-state: the same transforms
            for child, rest in self.frames.leg_pose(n, s).tails:
                if sent.get(child) != rest:
                    sent[child] = rest
                    pending.append(now + rest)
        self._sent_legs = legs

    def _send(self, ns: int, step: int, margin) -> list[tuple[str, Encoded]]:
        deficient = self.deficient_at(step)
        entities = [M.stamped(ns, self._plate), M.stamped(ns, self._robot(self.legs, deficient)),
                    M.stamped(ns, self._margin(None if margin is None else round(margin, 2), self.fallen))]
        entities += [M.encode(e) for e in self._markers]
        self._markers.clear()
        self._due = None
        out = [(T.TF, Encoded('{"transforms":[' + ",".join(self._pending) + "]}"))] if self._pending else []
        self._pending.clear()
        out.append((T.SCENE, Encoded('{"deletions":[],"entities":[' + ",".join(entities) + "]}")))
        return out

    def _robot_tail(self, legs, deficient) -> str:
        kinds = ["deficient" if n in deficient else ("lifted" if s == RETURN else "supporting")
                 for n, s in enumerate(legs, start=1)]
        poses = [self.frames.leg_pose(n, s) for n, s in enumerate(legs, start=1)]
        return M.tail(legs_entity(0, self.frames, list(zip(poses, kinds))))

    def _margin_tail(self, margin, fallen: bool) -> str:
        return M.tail(margin_entity(0, self.frames, margin, fallen))


def legs_entity(ns: int, frames: RobotFrames, legs) -> dict:
    """Entity ``legs`` in frame ``body``: each leg ``(LegPose, kind)`` as a line from the hip to the foot,
    coloured by its kind (supporting, lifted, deficient), a ball at the foot, its number above the hip,
    and the support polygon on the ground through the supporting feet."""
    h, size = frames.height, frames.span
    lines = [M.line("LINE_STRIP", pose.points, COLOURS[kind], thickness=size / 60) for pose, kind in legs]
    feet = [(pose.foot[0], pose.foot[1]) for pose, kind in legs if kind == "supporting"]
    if len(feet) >= 2:
        lines.append(M.line("LINE_LOOP", [(x, y, -h) for x, y in hull(feet)], POLYGON, thickness=size / 120))
    spheres = [M.sphere(pose.foot, size / 25, COLOURS[kind]) for pose, kind in legs]
    texts = [M.text((pose.points[0][0], pose.points[0][1], pose.points[0][2] + size / 10), str(n), LABEL, 12.0)
             for n, (pose, _) in enumerate(legs, start=1)]
    return M.entity(ns, "body", "legs", lines=lines, spheres=spheres, texts=texts)


def margin_entity(ns: int, frames: RobotFrames, margin, fallen: bool) -> dict:
    """Entity ``margin`` in frame ``body``: the centre of gravity (a ball) and the stability margin as text,
    green when stable and red below the minimum margin or after a fall."""
    size = frames.span
    mark = STABLE if is_stable(margin, frames.robot) and not fallen else UNSTABLE
    words = "fallen" if fallen else ("no support" if margin is None else f"margin {margin:.2f} cm")
    return M.entity(ns, "body", "margin", spheres=[M.sphere((0, 0, 0), size / 20, mark)],
                    texts=[M.text((0, 0, size / 4), words, mark)])


def robot_entity(ns: int, frames: RobotFrames, legs, margin, fallen: bool) -> list[dict]:
    """The whole robot: the body plate, the legs and the margin (the entities every scene message holds)."""
    return [body_entity(ns, frames), legs_entity(ns, frames, legs), margin_entity(ns, frames, margin, fallen)]


def body_entity(ns: int, frames: RobotFrames) -> dict:
    """Entity ``body``: a plate joining the hips."""
    return M.entity(ns, "body", "body", cubes=[M.cube((0, 0, 0), frames.body_size, BODY)])


def body_transform(ns: int, frames: RobotFrames, x: float, fallen: bool) -> dict:
    """``world`` -> ``body``: standing over the ground ``x`` metres forward, or lowered and tilted after a fall."""
    h = frames.height
    return M.transform(ns, "world", "body", M.vector(x, 0, h * FALLEN_HEIGHT if fallen else h),
                       M.about("x", FALLEN_TILT) if fallen else M.IDENTITY)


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
