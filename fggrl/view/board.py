"""The virtual robot seen live: its body drawn from the servos' pulses, ``RATE_HZ`` times a second.

``fggrl virtual-robot --live`` has no run and no log: what it shows is the virtual SSC-32's own
state. Each leg's joint angles come from its servos' current pulses (the calibration of the
hardware spec), the frames and points from forward kinematics (fggrl.view.frames). A foot within
the ground tolerance of the ground supports, unless its leg is disabled (drawn deficient); a leg
with a servo off is not drawn. The body lies tilted while the board says it has fallen.
"""

from __future__ import annotations

import threading
import time

from fggrl.log import topics as T
from fggrl.view import messages as M
from fggrl.view.frames import RobotFrames
from fggrl.view.scene import body_transform, robot_entity

RATE_HZ = 10


class BoardView:
    """Publishes /tf and /fggrl/scene of ``board`` (a VirtualSSC32) on ``live`` until ``stop()``."""

    def __init__(self, board, live, frames: RobotFrames):
        self.board, self.live, self.frames = board, live, frames
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="fggrl virtual robot view", daemon=True)

    def start(self) -> BoardView:
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        self._thread.join()

    def _loop(self) -> None:
        while not self._stop.wait(1 / RATE_HZ):
            for topic, message in self.frame(time.time_ns()):
                self.live.publish(topic, message, time.time_ns())

    def frame(self, ns: int) -> list[tuple[str, dict]]:
        """The /tf and /fggrl/scene messages of the board as it is now."""
        board = self.board
        pulses = board.pulses()
        fallen = board.state()["fallen"]
        ground = -self.frames.hw.standing_height_cm + self.frames.hw.virtual.ground_tolerance_cm
        legs = []
        transforms = [body_transform(ns, self.frames, 0.0, fallen)] + [M.transform(ns, *link)
                                                                        for link in self.frames.static_links]
        for lh in self.frames.hw.legs:
            p = [pulses.get(servo.channel) for servo in lh.servos]
            if not all(p):
                continue  # a servo off: the leg hangs loose
            pose = self.frames.from_angles(lh.number, [servo.angle(x) for servo, x in zip(lh.servos, p)])
            grounded = pose.foot[2] * 100 <= ground
            kind = "deficient" if lh.number in board.body.disabled else ("supporting" if grounded else "lifted")
            legs.append((pose, kind))
            transforms += [M.transform(ns, *link) for link in pose.links]
        margin = board.body.margin(pulses)
        entities = robot_entity(ns, self.frames, legs, margin, fallen)  # the body plate, legs and margin
        return [(T.TF, {"transforms": transforms}), (T.SCENE, {"deletions": [], "entities": entities})]
