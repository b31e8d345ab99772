"""The real Foxglove app opens fggrl's logs and live view: the open Studio 1.48 web build in Debian's chromium.

tests/foxglove_app/ pins the app (@foxglove/studio-base 1.48.0 on npm, its prebuilt web bundle) with
React 17 and puppeteer-core; .ci/run installs them (npm ci) and chromium. The app is booted on a page
with the shipped layout (docs/foxglove-layout.json) and opens, by its own deep links, a fresh
`fggrl run` log served by HTTP Range requests from another origin, then `fggrl run --live`. What it
shows is read from the page (the data source's problems and topics) and from screenshot pixels: the
robot's colours (fggrl.view.scene) counted in the 3D panel, against the same panel with the scene
hidden. With FGGRL_SCREENSHOTS=DIR the screenshots are kept in DIR (docs/ holds the ones that
docs/viewing.md shows).
"""

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from fggrl.log import topics as T
from fggrl.log.reader import read_log
from fggrl.view.scene import BODY, LIFTED, SUPPORTING

HARNESS = Path(__file__).parent / "foxglove_app"
LAYOUT = Path(__file__).parents[1] / "docs" / "foxglove-layout.json"
CHROMIUM = os.environ.get("FGGRL_CHROMIUM", "/usr/bin/chromium")
BUNDLE = HARNESS / "node_modules" / "@foxglove" / "studio-base" / "assets" / "index.js"
VERSION = "1.48.0"
STEPS = 40  # the log's steps: an early one and a late one to seek to
WAIT = 90  # seconds for the app to show what it should, on a loaded 2-core machine (typically 15-30)

_missing = [what for what, there in (("node", shutil.which("node")), (f"chromium ({CHROMIUM})", Path(CHROMIUM).exists()),
                                     ("tests/foxglove_app/node_modules (npm ci)", BUNDLE.exists()))
            if not there]
if _missing:
    pytest.skip(f"the Foxglove app test needs {', '.join(_missing)}: .ci/run installs them", allow_module_level=True)

sys.path.insert(0, str(HARNESS))
from serve import RangeServer  # noqa: E402

# How the robot is told apart in a screenshot: its legs are lines drawn unlit in exactly their colours,
# its body a lit plate near its colour. A pixel counts when each channel is within TOLERANCE of it.
LEG_COLOURS = (SUPPORTING, LIFTED)
TOLERANCE = {"legs": 8, "body": 24}
DRAWN = {"legs": 150, "body": 1500}  # pixels above the scene-hidden panel's count that say "drawn"


def _rgb(colour) -> np.ndarray:
    return np.array([round(colour["r"] * 255), round(colour["g"] * 255), round(colour["b"] * 255)])


def robot_pixels(png: Path, panel: dict) -> dict[str, int]:
    """Pixels of the legs' and the body's colours inside the 3D panel's rectangle of a screenshot."""
    from PIL import Image

    x, y, w, h = (round(panel[k]) for k in ("x", "y", "width", "height"))
    a = np.asarray(Image.open(png).convert("RGB"), dtype=int)[y:y + h, x:x + w]

    def near(colour, tolerance):
        return int((np.abs(a - _rgb(colour)).max(axis=2) <= tolerance).sum())

    return {"legs": sum(near(c, TOLERANCE["legs"]) for c in LEG_COLOURS), "body": near(BODY, TOLERANCE["body"])}


class App:
    """The app in chromium, through tests/foxglove_app/driver.mjs (one JSON command a line)."""

    def __init__(self, folder: Path):
        self.folder = folder
        self.server = RangeServer(HARNESS, {"/layout.json": LAYOUT, "/layout-no-scene.json": _without_scene(folder)})
        self.proc = subprocess.Popen(["node", str(HARNESS / "driver.mjs")], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True, env={**os.environ, "FGGRL_CHROMIUM": CHROMIUM})
        self.shots = 0

    def command(self, op: str, **args) -> dict:
        self.proc.stdin.write(json.dumps({"op": op, **args}) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        assert line, f"the browser driver stopped (exit {self.proc.poll()})"
        answer = json.loads(line)
        assert "error" not in answer, answer["error"]
        return answer

    def open(self, **deep_link) -> None:
        """The app at its deep link: ds, ds.url, time... and the layout "fggrl" (``layout`` names its file)."""
        query = "&".join(f"{k}={v}" for k, v in {"layoutId": "fggrl", **deep_link}.items())
        self.command("goto", url=f"{self.server.url}/?{query}")

    def text(self) -> str:
        return self.command("text")["text"]

    def shown_seconds(self) -> float | None:
        """The playback time the app shows (an input: "12:00:36.500 AM GMT" on a logical clock is 36.5 s)."""
        for value in self.command("text")["inputs"]:
            m = re.fullmatch(r"(\d{1,2}):(\d\d):(\d\d)\.(\d{3}) [AP]M.*", value.strip())
            if m:
                return int(m[1]) % 12 * 3600 + int(m[2]) * 60 + int(m[3]) + int(m[4]) / 1000
        return None

    def panel(self) -> dict | None:
        """The 3D panel's canvas: the largest on the page (None while the panels are not laid out)."""
        return max(self.command("canvases")["canvases"], key=lambda r: r["width"] * r["height"], default=None)

    def shot(self) -> tuple[Path, dict[str, int]]:
        self.shots += 1
        path = self.folder / f"shot-{self.shots}.png"
        self.command("shot", path=str(path))
        panel = self.panel()
        return path, robot_pixels(path, panel) if panel else dict.fromkeys(DRAWN, 0)

    def until(self, what: str, ok, timeout: float = WAIT):
        """Polls ``ok()`` (a screenshot's counts, a text...) until it is truthy; its last value otherwise fails."""
        deadline = time.monotonic() + timeout
        while True:
            value = ok()
            if value:
                return value
            if time.monotonic() > deadline:
                pytest.fail(f"the app never showed {what} in {timeout} s")
            time.sleep(1)

    def drawn_robot(self, baseline: dict[str, int]):
        """A screenshot with the robot drawn: legs and body well above the scene-hidden panel's counts."""
        def check():
            path, counts = self.shot()
            return (path, counts) if all(counts[k] >= baseline[k] + DRAWN[k] for k in DRAWN) else None

        return self.until("the robot (legs and body) in the 3D panel", check)

    def problems(self) -> str:
        self.command("press", text="Problems")
        text = self.text()
        self.command("press", text="Topics")
        return text

    def close(self) -> None:
        try:
            self.command("quit")
            self.proc.wait(30)
        finally:
            if self.proc.poll() is None:
                self.proc.kill()
            self.server.close()


def _without_scene(folder: Path) -> Path:
    """The shipped layout with /fggrl/scene hidden in the 3D panel: the frames and grid only."""
    layout = json.loads(LAYOUT.read_text())
    panel = next(v for k, v in layout["configById"].items() if k.startswith("3D!"))
    panel["topics"][T.SCENE] = {"visible": False}
    path = folder / "layout-no-scene.json"
    path.write_text(json.dumps(layout))
    return path


@pytest.fixture(scope="module")
def app(tmp_path_factory):
    a = App(tmp_path_factory.mktemp("foxglove-app"))
    yield a
    a.close()


@pytest.fixture(scope="module")
def scene_hidden(app, logged):
    """The 3D panel's robot-colour counts at the early step with the scene hidden (what is there without the robot)."""
    log, data, early, _ = logged
    app.open(layout="layout-no-scene.json", ds="remote-file", **{"ds.url": f"{data.url}/{log.name}"}, time=_iso(early))
    app.until("the log's topics", lambda: "foxglove.SceneUpdate" in app.text())  # the Topics tab, not a title
    time.sleep(2)  # the frames are drawn a moment after the topics are listed (a baseline taken before is lower)
    path, counts = app.shot()
    _keep(path, "foxglove-studio-1.48-no-scene.png")
    return counts


@pytest.fixture(scope="module")
def logged(tmp_path_factory):
    """A fresh `fggrl run` log served from its own origin; the times (ns) of an early and a late step's scene."""
    folder = tmp_path_factory.mktemp("log")
    log = folder / "run.mcap"
    subprocess.run([sys.executable, "-m", "fggrl", "run", "--steps", str(STEPS), "--no-plot", "--out", str(log)],
                   check=True, capture_output=True)
    times = [ns for topic, ns, _ in read_log(log).messages if topic == T.SCENE]
    data = RangeServer(folder)
    yield log, data, times[2], times[-3]
    data.close()


def _schemas(log: Path) -> dict[str, str]:
    """Each topic of the log and its schema's name, from the log's summary (the mcap library's reader)."""
    from mcap.reader import make_reader

    with open(log, "rb") as f:
        summary = make_reader(f).get_summary()
    return {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}


def _iso(ns: int) -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%S", time.gmtime(ns // 10**9)) + f".{ns % 10**9:09d}Z"


def _keep(path: Path, name: str) -> None:
    """A screenshot kept where FGGRL_SCREENSHOTS says (docs/ for docs/viewing.md)."""
    if os.environ.get("FGGRL_SCREENSHOTS"):
        shutil.copyfile(path, Path(os.environ["FGGRL_SCREENSHOTS"]) / name)


def test_a_fresh_log_opens_with_no_problems_and_the_robot_drawn_early_and_after_a_seek(app, logged, scene_hidden):
    log, data, early, late = logged
    app.open(ds="remote-file", **{"ds.url": f"{data.url}/{log.name}"}, time=_iso(early))
    path, counts = app.drawn_robot(scene_hidden)
    _keep(path, "foxglove-studio-1.48-log.png")
    assert data.ranges > 0  # the app read the log by Range requests
    problems = app.problems()
    assert "No problems found" in problems, problems
    text = app.text()
    written = _schemas(log)
    assert set(written) >= {T.STEP, T.SCENE, T.TF, T.TF_STATIC}
    assert [t for t, schema in sorted(written.items()) if f"{t}\n{schema}\n" not in text] == []  # each listed

    assert app.shown_seconds() == pytest.approx(early / 1e9, abs=0.01)
    times = [ns for _, ns, _ in read_log(log).messages]
    start, end = min(times), max(times)
    app.command("seek", fraction=(late - start) / (end - start))  # on the playback bar, as a user seeks
    app.until(f"the time of the late step ({late / 1e9:.1f} s) after the seek",
              lambda: abs((app.shown_seconds() or 0) - late / 1e9) < 0.05 * (end - start) / 1e9)
    path, counts = app.drawn_robot(scene_hidden)
    _keep(path, "foxglove-studio-1.48-seek.png")
    assert "No problems found" in app.problems()


def _started(args: list[str], pattern: str) -> tuple[subprocess.Popen, str]:
    """A fggrl command started, and what ``pattern`` found in the first line it wrote (stdout, or stderr)."""
    stream = "stderr" if "--live" in args else "stdout"
    proc = subprocess.Popen([sys.executable, "-m", "fggrl", *args], text=True, stdin=subprocess.DEVNULL,
                            stdout=subprocess.PIPE if stream == "stdout" else subprocess.DEVNULL,
                            stderr=subprocess.PIPE if stream == "stderr" else None)
    line = getattr(proc, stream).readline()
    found = re.search(pattern, line)
    assert found, f"fggrl {args[0]} said: {line!r}"
    return proc, found[0]


def test_the_live_view_of_a_run_on_a_robot_is_drawn(app, scene_hidden, tmp_path):
    """`fggrl run --live` driving the virtual SSC-32 in real time, joined mid-run as Studio 1.48 joins it."""
    robot, port = _started(["virtual-robot", "--tcp", "0"], r"socket://\S+")
    try:
        run, url = _started(["run", "--backend", "serial", "--port", port, "--steps", "200", "--no-plot",
                             "--out", str(tmp_path / "live.mcap"), "--live", "127.0.0.1:0"], r"ws://\S+")
        try:
            app.open(ds="foxglove-websocket", **{"ds.url": url})
            path, counts = app.drawn_robot(scene_hidden)
            _keep(path, "foxglove-studio-1.48-live.png")
            assert run.poll() is None  # drawn while the run goes on
            assert "No problems found" in app.problems()
        finally:
            run.send_signal(signal.SIGTERM)
            run.communicate(timeout=60)
    finally:
        robot.terminate()
        robot.communicate(timeout=30)
    assert run.returncode == 128 + signal.SIGTERM  # stopped as a run is, its log closed
    assert read_log(tmp_path / "live.mcap").complete
