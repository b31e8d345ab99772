"""The live view: a real WebSocket client sees the run's channels over the Foxglove protocol as the log is written."""

import asyncio
import json
import socket
import struct
import threading

import jsonschema
import pytest

from fggrl.cli import main
from fggrl.episode import Setup
from fggrl.log import topics as T
from fggrl.log.reader import read_log
from fggrl.runtime.recorder import Recorder, open_log, run_event
from fggrl.runtime.runner import run_episode
from fggrl.runtime.models import load_machines
from fggrl.view import scene_builder

pytest.importorskip("foxglove")
websockets = pytest.importorskip("websockets")
from fggrl.view.live import LiveView, parse_address  # noqa: E402

SUBPROTOCOL = "foxglove.sdk.v1"  # the protocol's new name (foxglove-sdk, the current app)
OLD_NAME = "foxglove.websocket.v1"  # the same protocol's old name (Studio 1.48, Lichtblick before late 2025)
STEPS = 120


@pytest.fixture(scope="module")
def setup():
    return Setup.load()


def _run(setup, path, live, gate: threading.Event, done: dict):
    """A run whose log is mirrored on ``live``; it waits at step 1 until ``gate`` is set."""
    machines = load_machines()
    recorder = Recorder(view=scene_builder(setup))
    try:
        with open_log(path, setup, machines, seed=1, command="live test") as writer:
            recorder.writer = live.mirror(writer)
            run_event(recorder, "start", "live test")
            run_episode(setup, 1, recorder=recorder, machines=machines, steps=STEPS,
                        progress=lambda step, n: step == 1 and gate.wait(20))
            run_event(recorder, "end", "live test")
        done["ok"] = True
    except BaseException as e:  # reported by the test
        done["error"] = e


def _frame(data: bytes):
    """A server's binary Message Data frame: opcode 1, subscription id, log time, payload."""
    assert data[0] == 0x01
    sub, ns = struct.unpack_from("<IQ", data, 1)
    return sub, ns, json.loads(data[13:])


async def _until(ws, op: str, pred=lambda m: True, timeout: float = 10):
    while True:
        m = await asyncio.wait_for(ws.recv(), timeout)
        if isinstance(m, str) and json.loads(m)["op"] == op and pred(json.loads(m)):
            return json.loads(m)


async def _watched(live, topic: str):
    """Until the server has the client's subscription to ``topic``."""
    for _ in range(200):
        if live.watched(topic):
            return
        await asyncio.sleep(0.05)
    raise AssertionError(f"the server never saw the subscription to {topic}")


@pytest.mark.parametrize("subprotocol", [SUBPROTOCOL, OLD_NAME])
def test_a_client_receives_server_info_channels_and_a_valid_scene(setup, tmp_path, subprotocol):
    live = LiveView("127.0.0.1", 0)
    gate, done = threading.Event(), {}
    worker = threading.Thread(target=_run, args=(setup, tmp_path / "run.mcap", live, gate, done))

    async def client():
        async with websockets.connect(f"ws://127.0.0.1:{live.port}", subprotocols=[subprotocol]) as ws:
            assert ws.subprotocol == subprotocol
            info = await _until(ws, "serverInfo")
            assert info["name"] == "fggrl"
            channels = {c["topic"]: c for c in (await _until(ws, "advertise"))["channels"]}
            assert set(channels) == set(T.SCHEMAS)  # every topic, before the run writes any
            worker.start()
            scene = channels[T.SCENE]
            assert scene["encoding"] == "json" and scene["schemaEncoding"] == "jsonschema"
            assert scene["schemaName"] == "foxglove.SceneUpdate" and json.loads(scene["schema"]) == T.SCHEMAS[T.SCENE]
            await ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": scene["id"]}]}))
            await _watched(live, T.SCENE)
            gate.set()
            while True:
                m = await asyncio.wait_for(ws.recv(), 10)
                if isinstance(m, bytes):
                    return _frame(m)

    try:
        sub, ns, message = asyncio.run(client())
    finally:
        gate.set()
        worker.join(30)
        live.close()
    assert done.get("ok"), done.get("error")
    assert sub == 7  # ns may be 0: the robot at the initial state goes out with the run's start
    jsonschema.validate(message, T.SCHEMAS[T.SCENE])
    assert any(e["id"] == "legs" for e in message["entities"])
    log = read_log(tmp_path / "run.mcap")
    assert log.complete and (T.SCENE, ns, message) in log.messages  # the same message as in the log


def test_garbage_and_a_client_that_never_reads_do_not_stop_the_run(setup, tmp_path):
    live = LiveView("127.0.0.1", 0)
    gate, done = threading.Event(), {}
    worker = threading.Thread(target=_run, args=(setup, tmp_path / "run.mcap", live, gate, done))

    async def clients():
        url = f"ws://127.0.0.1:{live.port}"
        async with websockets.connect(url, subprotocols=[SUBPROTOCOL], close_timeout=0.5) as junk, \
                websockets.connect(url, subprotocols=[SUBPROTOCOL], max_queue=1, close_timeout=0.5) as sleeper:
            worker.start()
            channels = (await _until(sleeper, "advertise"))["channels"]
            await sleeper.send(json.dumps({"op": "subscribe", "subscriptions": [
                {"id": k, "channelId": c["id"]} for k, c in enumerate(channels)]}))
            for garbage in ("not json", '{"op": "subscribe"}', '{"op": "nonsense", "x": [1]}', b"\x00\xff\x02",
                            json.dumps({"op": "unsubscribe", "subscriptionIds": [99]})):
                try:
                    await junk.send(garbage)
                except websockets.ConnectionClosed:
                    break  # the server may drop a client that speaks garbage; that is its right
            await _watched(live, T.STEP)
            gate.set()
            await asyncio.to_thread(worker.join, 60)  # the sleeper reads nothing meanwhile

    try:
        asyncio.run(clients())
    finally:
        gate.set()
        worker.join(60)
        live.close()
    assert done.get("ok"), done.get("error")
    log = read_log(tmp_path / "run.mcap")
    assert log.complete and len(list(log.of(T.STEP))) == STEPS


def test_a_client_offering_both_names_gets_the_new_one_and_an_unknown_name_is_refused():
    async def connect(offered):
        async with websockets.connect(f"ws://127.0.0.1:{live.port}", subprotocols=offered, close_timeout=0.5) as ws:
            assert (await _until(ws, "serverInfo"))["name"] == "fggrl"
            return ws.subprotocol

    with LiveView("127.0.0.1", 0) as live:
        assert asyncio.run(connect([OLD_NAME, SUBPROTOCOL])) == SUBPROTOCOL
        with pytest.raises(websockets.InvalidHandshake):
            asyncio.run(connect(["foxglove.websocket.v2"]))


def test_a_client_that_subscribes_after_the_fixed_frames_went_out_still_gets_them():
    """/tf_static is sent once per run: a viewer that joins later is sent its last message again."""
    static = {"transforms": [{"child_frame_id": "leg1_hip"}]}

    async def client():
        async with websockets.connect(f"ws://127.0.0.1:{live.port}", subprotocols=[OLD_NAME],
                                      close_timeout=0.5) as ws:
            channels = {c["topic"]: c for c in (await _until(ws, "advertise"))["channels"]}
            await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                {"id": 3, "channelId": channels[T.TF_STATIC]["id"]}]}))
            while True:
                m = await asyncio.wait_for(ws.recv(), 10)
                if isinstance(m, bytes):
                    return _frame(m)

    with LiveView("127.0.0.1", 0) as live:
        live.publish(T.TF_STATIC, static, 5)  # nobody is watching yet
        live.publish(T.TF, {"transforms": []}, 6)
        assert asyncio.run(client()) == (3, 5, static)


def _taken_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    s.listen()
    return s


def test_a_port_in_use_stops_the_run_before_it_starts(tmp_path, capsys):
    with _taken_port() as s:
        out = tmp_path / "run.mcap"
        busy = f"127.0.0.1:{s.getsockname()[1]}"
        code = main(["run", "--steps", "3", "--no-plot", "--out", str(out), "--live", busy])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "in use" in err[0] and "Traceback" not in err[0]
    assert not out.exists()


def test_an_address_not_of_this_machine_stops_the_run_before_it_starts(tmp_path, capsys):
    out = tmp_path / "run.mcap"
    assert main(["run", "--steps", "3", "--no-plot", "--out", str(out), "--live", "192.0.2.1:0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot serve the live view on 192.0.2.1:0" in err[0]
    assert not out.exists()


@pytest.mark.parametrize("text, address", [("127.0.0.1:8765", ("127.0.0.1", 8765)), (":9000", ("127.0.0.1", 9000)),
                                           ("0", ("127.0.0.1", 0)), ("[::1]:8765", ("::1", 8765))])
def test_addresses(text, address):
    assert parse_address(text) == address


@pytest.mark.parametrize("text", ["host:port", "127.0.0.1:70000", "127.0.0.1:-1", ""])
def test_bad_addresses_are_one_line_usage_errors(text, tmp_path, capsys):
    assert main(["run", "--steps", "1", "--no-plot", "--out", str(tmp_path / "x.mcap"), "--live", text]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


# --- the virtual robot, live ---------------------------------------------------------------------------

def test_the_virtual_robot_is_drawn_from_its_servos(robot, hw):
    from fggrl.hardware.poses import pose_pulses, state_feet
    from fggrl.hardware.ssc32 import group_move
    from fggrl.hardware.virtual import VirtualSSC32
    from fggrl.view.board import BoardView
    from fggrl.view.frames import RobotFrames

    now = [0.0]
    board = VirtualSSC32(robot, hw, disabled_legs=[6], clock=lambda: now[0])
    view = BoardView(board, None, RobotFrames(robot, hw))
    tf, scene = (m for _, m in view.frame(1))
    assert [t["child_frame_id"] for t in tf["transforms"]] == ["body"] + [f"leg{n}_hip" for n in range(1, 7)]
    by_id = {e["id"]: e for e in scene["entities"]}  # servos off: no leg drawn, fallen
    assert by_id["legs"]["lines"] == [] and by_id["margin"]["texts"][0]["text"] == "fallen"
    legs = (3, 0, 3, 0, 3, 2)
    board.feed(group_move(pose_pulses(hw, state_feet(robot, hw, legs)), time_ms=100))
    now[0] = 5.0
    tf, scene = (m for _, m in view.frame(2))
    jsonschema.validate(tf, T.SCHEMAS[T.TF])
    jsonschema.validate(scene, T.SCHEMAS[T.SCENE])
    assert len(tf["transforms"]) == 1 + 6 + 6 * 4  # the body, the hips (fixed) and each leg's moving frames
    colours = [ln["color"] for ln in next(e for e in scene["entities"] if e["id"] == "legs")["lines"][:6]]
    from fggrl.view.scene import COLOURS

    assert colours == [COLOURS[k] for k in ("supporting", "lifted", "supporting", "lifted", "supporting",
                                            "deficient")]


def test_virtual_robot_live_serves_its_scene(tmp_path):
    import subprocess
    import sys

    proc = subprocess.Popen([sys.executable, "-m", "fggrl.cli", "virtual-robot", "--tcp", "0", "--live", "127.0.0.1:0"],
                            stdout=subprocess.PIPE, text=True)
    try:
        url = proc.stdout.readline().split()[-1]
        assert url.startswith("ws://127.0.0.1:")

        async def client():
            async with websockets.connect(url, subprotocols=[SUBPROTOCOL], close_timeout=0.5) as ws:
                channels = {c["topic"]: c for c in (await _until(ws, "advertise"))["channels"]}
                await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                    {"id": 1, "channelId": channels[T.SCENE]["id"]}]}))
                while True:
                    m = await asyncio.wait_for(ws.recv(), 10)
                    if isinstance(m, bytes):
                        return _frame(m)

        _, _, scene = asyncio.run(client())
        jsonschema.validate(scene, T.SCHEMAS[T.SCENE])
        assert {e["id"] for e in scene["entities"]} == {"body", "legs", "margin"}
    finally:
        proc.terminate()
        proc.wait(10)


# --- the robot study, live ---------------------------------------------------------------------------

def test_robot_study_live_shows_each_episode_and_its_scene():
    """One MuJoCo episode (the smallest study) shown on a live view a real client subscribed to first."""
    pytest.importorskip("mujoco")
    from fggrl.physics.study import run_study

    live = LiveView("127.0.0.1", 0, name="fggrl robot-study")
    done = {}

    def study():
        try:
            done["study"] = run_study(backend="mujoco", episodes=1, jobs=2, live=live)
        except BaseException as e:  # reported by the test
            done["error"] = e

    worker = threading.Thread(target=study)

    async def client():
        async with websockets.connect(f"ws://127.0.0.1:{live.port}", subprotocols=[SUBPROTOCOL],
                                      close_timeout=0.5) as ws:
            assert (await _until(ws, "serverInfo"))["name"] == "fggrl robot-study"
            channels = {c["topic"]: c for c in (await _until(ws, "advertise"))["channels"]}
            assert set(channels) == set(T.SCHEMAS)
            ids = {T.SCENE: 1, T.STEP: 2}
            await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                {"id": k, "channelId": channels[topic]["id"]} for topic, k in ids.items()]}))
            await _watched(live, T.SCENE)
            await _watched(live, T.STEP)
            worker.start()
            got = {}
            while len(got) < len(ids):
                m = await asyncio.wait_for(ws.recv(), 30)
                if isinstance(m, bytes):
                    sub, ns, message = _frame(m)
                    got.setdefault(sub, message)
            return got

    try:
        got = asyncio.run(client())
    finally:
        if worker.is_alive() or not done:
            worker.join(60)
        live.close()
    assert "error" not in done, done.get("error")
    assert len(done["study"].episodes) == 1
    jsonschema.validate(got[1], T.SCHEMAS[T.SCENE])
    assert any(e["id"] == "legs" for e in got[1]["entities"])
    jsonschema.validate(got[2], T.SCHEMAS[T.STEP])
    assert got[2]["episode"] == 0


def test_robot_study_live_on_a_port_in_use_does_not_start(capsys):
    with _taken_port() as s:
        code = main(["robot-study", "--episodes", "1", "--live", f"127.0.0.1:{s.getsockname()[1]}"])
    out, err = capsys.readouterr()
    err = err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "in use" in err[0] and "Traceback" not in err[0]
    assert out == ""  # no episode ran: no report


def test_robot_study_live_says_where_to_connect(capsys):
    assert main(["robot-study", "--backend", "sim", "--episodes", "1", "--json", "--live", "127.0.0.1:0"]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["episodes"] == 1
    assert len(err.strip().splitlines()) == 1 and err.startswith("live view: ws://127.0.0.1:")


def test_the_live_stream_leaves_an_absent_value_out_as_the_log_does():
    """A message with an optional value missing (the first speed command has no previous speed) goes out
    live as the log holds it: the field left out, never null, which Foxglove's schema parser refuses."""
    first = {"episode": 0, "step": 1, "v_commanded": 1, "v_previous": None, "reason": "epoch A"}
    sent = json.loads(LiveView._bytes(T.SPEED, first))
    assert "v_previous" not in sent and sent == {k: v for k, v in first.items() if v is not None}
    jsonschema.validate(sent, T.SCHEMAS[T.SPEED])
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(first, T.SCHEMAS[T.SPEED])  # the null the old stream sent
