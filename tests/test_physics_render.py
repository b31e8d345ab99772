"""``fggrl physics render``: a clip through MuJoCo's offscreen renderer on software GL, or one line saying what to
install. Each run is a subprocess: MuJoCo picks its GL back end once, when it is first imported."""

import os
import subprocess
import sys

import pytest

from fggrl.cli import main


def _render(tmp_path, *argv, env=None):
    out = tmp_path / "clip.gif"
    done = subprocess.run([sys.executable, "-m", "fggrl", "physics", "render", *argv, "--out", str(out)],
                          capture_output=True, text=True, env={**os.environ, **(env or {})}, timeout=300)
    return done, out


def test_a_clip_of_a_fall_and_a_stand_up_is_a_gif_of_the_seconds_asked(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    done, out = _render(tmp_path, "--state", "0-0-0-0-0-0", "--seconds", "2", "--fps", "10", "--width", "96",
                        "--height", "64", env=env)
    if done.returncode == 2 and "offscreen renderer" in done.stderr:
        pytest.skip(done.stderr.strip())  # no software GL on this machine: the next test checks that line
    assert done.returncode == 0, done.stderr
    from PIL import Image

    with Image.open(out) as gif:
        assert gif.format == "GIF" and gif.size == (96, 64) and gif.n_frames == 20  # the last 2 s at 10 fps
        first = gif.convert("RGB").getextrema()
        assert any(hi - lo > 20 for lo, hi in first)  # a picture, not a blank frame
    assert f"clip: {out} (20 frames" in done.stdout


@pytest.mark.parametrize("env", [{"MUJOCO_GL": "egl", "__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent.json"},
                                 {"MUJOCO_GL": "no-such-gl"}])
def test_a_renderer_that_cannot_start_says_what_to_install_in_one_line(tmp_path, env):
    done, out = _render(tmp_path, "--state", "3-3-3-3-3-3", "--seconds", "1", env=env)
    err = done.stderr.strip()
    assert done.returncode == 2 and "\n" not in err and "apt-get install" in err, err
    assert not out.exists()


@pytest.mark.parametrize("argv,named", [(["--state", "3-3-3-3-3-3", "--out", "clip.avi"], "--out"),
                                        (["--state", "3-3-3-3-3-9", "--out", "a.gif"], "--state"),
                                        (["--gait", "tripod", "--episode", "--out", "a.gif"], "--episode"),
                                        (["--state", "3-3-3-3-3-3", "--fps", "0", "--out", "a.gif"], "--fps"),
                                        (["--gait", "tripod", "--steps", "501", "--out", "a.gif"], "--steps"),
                                        (["--state", "3-3-3-3-3-3", "--seconds", "121", "--out", "a.gif"], "--seconds"),
                                        (["--out", "a.gif"], "--state")])
def test_bad_render_arguments_are_one_line_and_exit_2(capsys, argv, named):
    assert main(["physics", "render", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and named in err
