"""A clip of the physics robot: MuJoCo's offscreen renderer, software GL on a machine without a GPU.

The robot is simulated as a run simulates it (fggrl.physics.robot); every ``1 / fps`` s of simulated time
the pose (``qpos``) is kept, and the last ``seconds`` of them are rendered at the end, each frame captioned
with its simulated time and what the robot did (a fall, a stand-up, the state it walks into). A frame is
a camera that follows the body from the side and above.

MuJoCo picks its GL back end from ``MUJOCO_GL`` when it is first imported: ``egl`` (Debian's Mesa,
``libegl-mesa0`` and ``libgl1-mesa-dri``: llvmpipe, on the CPU) unless the environment says otherwise,
or ``osmesa`` (``libosmesa6``). A renderer that cannot start is one line saying what to install
(``RendererUnavailable``, a usage error: exit 2). A GIF is written with Pillow; an MP4 needs ``ffmpeg``
on the PATH.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from fggrl.errors import UsageError

GL_DEFAULT = "egl"
INSTALL = {"egl": "apt-get install libegl-mesa0 libgl1-mesa-dri", "osmesa": "apt-get install libosmesa6"}
MAX_FRAMES = 3_000  # 2 minutes at 25 fps: a clip, not a film


class RendererUnavailable(UsageError):
    """MuJoCo's offscreen renderer could not start (no GL)."""


def choose_gl() -> str:
    """Set ``MUJOCO_GL`` to the software default unless the environment chose; call before importing mujoco."""
    return os.environ.setdefault("MUJOCO_GL", GL_DEFAULT)


@dataclass
class Clip:
    """Poses kept every ``1 / fps`` s of simulated time, each with its caption."""

    fps: int
    poses: list[tuple[float, np.ndarray, str]] = field(default_factory=list)  # (time, qpos, caption)
    caption: str = ""
    clock_s: float = 0.0
    _next_s: float = 0.0

    def attach(self, pr) -> None:
        """Keep ``pr``'s poses from now on (PhysicsRobot.on_steps)."""
        dt = pr.model.opt.timestep

        def keep(n: int) -> None:
            self.clock_s += n * dt
            if self.clock_s + 1e-9 >= self._next_s:
                self.poses.append((self.clock_s, pr.data.qpos.copy(), self.caption))
                self._next_s += 1 / self.fps
                if len(self.poses) > 4 * MAX_FRAMES:
                    del self.poses[:len(self.poses) - MAX_FRAMES]
        pr.on_steps = keep

    def still(self, pr, seconds: float) -> None:
        """Hold the current pose for ``seconds`` in the clip (an instant the simulation skips: a stand-up)."""
        for _ in range(max(1, round(seconds * self.fps))):
            self.clock_s += 1 / self.fps
            self.poses.append((self.clock_s, pr.data.qpos.copy(), self.caption))
            self._next_s = self.clock_s + 1 / self.fps


def render_frames(model, poses, width: int, height: int) -> list:
    """Pillow images of ``poses`` (``Clip.poses``), the camera following the body."""
    import mujoco
    from PIL import Image, ImageDraw

    gl = os.environ.get("MUJOCO_GL", "")
    try:
        renderer = mujoco.Renderer(model, height, width)
    except Exception as exc:  # GL missing or unusable: say what to install, in one line
        what = INSTALL.get(gl, f"{INSTALL['egl']} and MUJOCO_GL=egl")
        raise RendererUnavailable(f"cannot start MuJoCo's offscreen renderer (MUJOCO_GL={gl or 'unset'}: "
                                  f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}): install "
                                  f"Debian's Mesa ({what})") from None
    data = mujoco.MjData(model)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.distance, cam.azimuth, cam.elevation = 0.6, 130.0, -20.0
    frames = []
    try:
        for t, qpos, caption in poses:
            data.qpos[:] = qpos
            mujoco.mj_forward(model, data)
            cam.lookat[:] = (data.qpos[0], data.qpos[1], 0.04)
            renderer.update_scene(data, cam)
            img = Image.fromarray(renderer.render())
            ImageDraw.Draw(img).text((6, 4), f"t = {t:5.2f} s   {caption}", fill=(255, 255, 255))
            frames.append(img)
    finally:
        renderer.close()
    return frames


def write_clip(frames: list, path: Path, fps: int) -> Path:
    """``frames`` to ``path``: a looping GIF (Pillow), or an MP4 (ffmpeg on the PATH)."""
    if not frames:
        raise UsageError("the clip has no frames")
    if path.suffix.lower() == ".gif":
        frames[0].save(path, save_all=True, append_images=frames[1:], duration=round(1000 / fps), loop=0,
                       optimize=False)
        return path
    ffmpeg = shutil.which("ffmpeg")
    if ffmpeg is None:
        raise UsageError(f"--out {path}: an MP4 needs ffmpeg on the PATH (apt-get install ffmpeg), or write a .gif")
    with tempfile.TemporaryDirectory() as tmp:
        for i, f in enumerate(frames):
            f.save(Path(tmp) / f"{i:05d}.png")
        done = subprocess.run([ffmpeg, "-y", "-loglevel", "error", "-framerate", str(fps), "-i",
                               str(Path(tmp) / "%05d.png"), "-pix_fmt", "yuv420p", "-vf",
                               "pad=ceil(iw/2)*2:ceil(ih/2)*2", str(path)], capture_output=True, text=True)
    if done.returncode:
        raise UsageError(f"--out {path}: ffmpeg failed: {(done.stderr or '').strip().splitlines()[-1:]}")
    return path


__all__ = ["Clip", "RendererUnavailable", "choose_gl", "render_frames", "write_clip", "MAX_FRAMES"]
