"""The 3D scene of a log (/tf_static, /tf, /fggrl/scene, /fggrl/events): Foxglove's schemas, the robot's geometry
on REP 103 axes, seek safety, the events."""

import dataclasses
import inspect
import json
from collections import Counter

import jsonschema
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fggrl.cli import main
from fggrl.episode import Setup
from fggrl.hardware import load_hardware
from fggrl.hardware.poses import foot_target
from fggrl.log import foxglove_schemas as fox
from fggrl.log import topics as T
from fggrl.log.reader import read_log
from fggrl.model.geometry import state_margin
from fggrl.model.state import RETURN
from fggrl.runtime.recorder import Recorder, open_log, run_event
from fggrl.runtime.runner import run_episode
from fggrl.runtime.models import load_machines
from fggrl.view import scene_builder
from fggrl.view.frames import from_paper_table
from fggrl.view.scene import SUPPORTING

foxglove_messages = pytest.importorskip("foxglove.messages")


@pytest.fixture(scope="module")
def setup():
    return Setup.load()


@pytest.fixture(scope="module")
def run_log(setup, tmp_path_factory):
    """Table 1, seed 3, with the scene: six-legged epochs, slowdowns, falls, retries and a learned cycle."""
    path = tmp_path_factory.mktemp("view") / "run.mcap"
    machines = load_machines()
    recorder = Recorder(view=scene_builder(setup))
    with open_log(path, setup, machines, seed=3, command="test") as writer:
        recorder.writer = writer
        run_event(recorder, "start", "test")
        run_episode(setup, 3, recorder=recorder, machines=machines)
        run_event(recorder, "end", "test")
    return read_log(path)


# --- the schemas are Foxglove's ---------------------------------------------------------------------

def _objects(schema, found):
    """Every object schema titled foxglove.X inside ``schema``, by title."""
    if isinstance(schema, dict):
        if schema.get("type") == "object" and str(schema.get("title", "")).startswith("foxglove."):
            found.setdefault(schema["title"], schema)
        for v in schema.values():
            _objects(v, found)
    elif isinstance(schema, list):
        for v in schema:
            _objects(v, found)
    return found


@pytest.mark.parametrize("schema", [fox.FRAME_TRANSFORMS, fox.SCENE_UPDATE, fox.LOG], ids=lambda s: s["title"])
def test_every_foxglove_type_has_the_sdk_fields_in_order(schema):
    jsonschema.Draft202012Validator.check_schema(schema)
    for title, obj in _objects(schema, {}).items():
        sdk = getattr(foxglove_messages, title.removeprefix("foxglove."))
        assert list(obj["properties"]) == list(inspect.signature(sdk).parameters), title
        assert obj["required"] == list(obj["properties"]), title


def test_enums_have_foxglove_values():
    assert fox.LOG_LEVELS == {m.name.upper(): int(m.value) for m in
                              (getattr(foxglove_messages.LogLevel, n) for n in
                               ("Unknown", "Debug", "Info", "Warning", "Error", "Fatal"))}
    kinds = foxglove_messages.LinePrimitiveLineType
    assert fox.LINE_TYPES == {"LINE_STRIP": int(kinds.LineStrip.value), "LINE_LOOP": int(kinds.LineLoop.value),
                              "LINE_LIST": int(kinds.LineList.value)}
    assert set(T.VIEW) == {T.TF_STATIC, T.TF, T.SCENE, T.EVENTS} and all(T.SCHEMAS[t]["title"].startswith("foxglove.")
                                                           for t in T.VIEW)


# --- every message of a run validates --------------------------------------------------------------

SAMPLED_STEPS = {*range(0, 31), *range(99, 111), *range(400, 431)}  # six legs, a speed change, five legs


def test_every_message_of_a_run_validates_against_its_schema(run_log):
    """Every message of the sampled steps (jsonschema is slow), of the falls, of the refreshes, every event."""
    validators = {t: jsonschema.Draft202012Validator(s) for t, s in run_log.schemas.items()}
    assert {T.TF, T.SCENE, T.EVENTS} <= set(validators)
    checked = Counter()
    for topic, ns, m in run_log.messages:
        special = topic == T.EVENTS or (topic == T.SCENE and len(m["entities"]) > 1)
        if not (special or ns // 10**9 in SAMPLED_STEPS):
            continue
        validators[topic].validate(m)
        checked[topic] += 1
        if topic in T.VIEW:  # the Foxglove times say when: the log time, or the phase's within its step
            stamps = [m["timestamp"]] if topic == T.EVENTS else \
                [e["timestamp"] for e in m.get("entities", m.get("transforms", []))]
            times = [s["sec"] * 10**9 + s["nsec"] for s in stamps]
            assert times and all(ns // 10**9 * 10**9 <= t <= ns for t in times)
            if topic != T.TF:
                assert times[0] == ns  # the event, or the robot as the step leaves it
    assert set(checked) == set(run_log.schemas) and checked[T.SCENE] >= 70 and checked[T.EVENTS] >= 40


def test_colours_are_in_0_1(run_log):
    def colours(v):
        if isinstance(v, dict):
            if set(v) == {"r", "g", "b", "a"}:
                yield v
            for x in v.values():
                yield from colours(x)
        elif isinstance(v, list):
            for x in v:
                yield from colours(x)

    found = [c for m in run_log.of(T.SCENE) for c in colours(m)]
    assert found and all(0 <= x <= 1 for c in found for x in c.values())


# --- the robot's geometry -------------------------------------------------------------------------

def _rotate(q, v):
    x, y, z, w = q["x"], q["y"], q["z"], q["w"]
    vx, vy, vz = v
    # v' = v + 2w (q x v) + 2 q x (q x v)
    cx, cy, cz = y * vz - z * vy, z * vx - x * vz, x * vy - y * vx
    dx, dy, dz = y * cz - z * cy, z * cx - x * cz, x * cy - y * cx
    return (vx + 2 * (w * cx + dx), vy + 2 * (w * cy + dy), vz + 2 * (w * cz + dz))


class Frames:
    """The transform tree as the log's /tf builds it up, message by message."""

    def __init__(self):
        self.parent = {}

    def take(self, message):
        for t in message["transforms"]:
            self.parent[t["child_frame_id"]] = (t["parent_frame_id"], t["translation"], t["rotation"])

    def in_world(self, frame, point=(0.0, 0.0, 0.0)):
        while frame != "world":
            parent, tr, rot = self.parent[frame]
            p = _rotate(rot, point)
            point, frame = (p[0] + tr["x"], p[1] + tr["y"], p[2] + tr["z"]), parent
        return point


def _in_time_order(run_log):
    """The phases, falls and the transforms of /tf, each transform at its own time (a simulated run's /tf
    comes at the end of its step, holding every phase of the step)."""
    events = [(ns, 0, topic, m) for topic, ns, m in run_log.messages if topic in (T.PHASE, T.FALL)]
    events += [(0, 1, T.TF, m) for m in run_log.of(T.TF_STATIC)]
    events += [(t["timestamp"]["sec"] * 10**9 + t["timestamp"]["nsec"], 1, T.TF, {"transforms": [t]})
               for m in run_log.of(T.TF) for t in m["transforms"]]
    events.sort(key=lambda e: e[:2])  # at one time: the phase, then its transforms
    return [(topic, ns, m) for ns, _, topic, m in events]


def test_feet_stand_where_the_hardware_spec_puts_them_and_stay_put_while_the_body_walks(run_log, setup):
    hw, robot, unit = load_hardware(), setup.robot, setup.robot.unit_cm / 100
    frames = Frames()
    checked = held = 0
    phase, phase_ns, before = None, None, None
    messages = _in_time_order(run_log)
    for k, (topic, ns, m) in enumerate(messages):
        if topic == T.PHASE:
            phase, phase_ns = m, ns
        elif topic == T.FALL:
            before = None  # the robot stands up again where it was: no foot is held across a fall
        if topic != T.TF:
            continue
        frames.take(m)
        if ns != phase_ns or phase["phase"] != "retract" or (k + 1 < len(messages) and messages[k + 1][1] == ns):
            continue  # the /tf of a fall, or not yet every transform of the retraction
        body = frames.in_world("body")
        feet = {n: frames.in_world(f"leg{n}_foot") for n in range(1, 7)}
        for n, s in enumerate(phase["legs"], start=1):
            got = [(f - b) * 100 for f, b in zip(feet[n], body)]
            assert got == pytest.approx(from_paper_table(foot_target(robot, hw, n, s)), abs=0.05), (n, s)  # cm
            if s != RETURN:
                assert feet[n][2] == pytest.approx(0, abs=5e-4)  # on the ground
        if before is not None:  # a foot that supports before and after a retraction of v units has not moved
            legs, prev_feet, prev_x = before
            v = round((body[0] - prev_x) / unit)  # forward is +x (REP 103)
            assert body[1] == pytest.approx(0)
            for n in range(1, 7):
                if legs[n - 1] != RETURN and phase["legs"][n - 1] - legs[n - 1] == v:
                    assert feet[n][:2] == pytest.approx(prev_feet[n][:2], abs=5e-4)
                    held += 1
        before = (phase["legs"], feet, body[0])
        checked += 1
    assert checked >= 500 and held >= 300


def test_the_scene_shows_the_supporting_feet_and_the_margin_of_each_iteration(run_log, setup):
    last_phase = {}
    n = 0
    for topic, _, m in run_log.messages:
        if topic == T.PHASE:
            last_phase = m
        elif topic == T.SCENE and last_phase:  # (the first scene, at the run's start, draws the initial state)
            by_id = {e["id"]: e for e in m["entities"]}
            robot_entity, said = by_id["legs"], by_id["margin"]
            assert all(e["frame_id"] == "body" and e["frame_locked"] for e in (robot_entity, said, by_id["body"]))
            text = said["texts"][0]["text"]
            legs, margin = last_phase["legs"], last_phase.get("margin")
            assert len(robot_entity["spheres"]) == 6 and [t["text"] for t in robot_entity["texts"]] == \
                [str(k) for k in range(1, 7)]  # a ball at each foot, each leg's number
            if text != "fallen":
                assert text == ("no support" if margin is None else f"margin {margin:.2f} cm")
            deficient = setup.experiment.epoch_at(last_phase["step"]).deficient_legs
            supporting = [k for k, s in enumerate(legs, start=1) if s != RETURN and k not in deficient]
            loops = [ln for ln in robot_entity["lines"] if ln["type"] == fox.LINE_TYPES["LINE_LOOP"]]
            if len(supporting) >= 2:  # the polygon's corners are supporting feet
                assert 2 <= len(loops[0]["points"]) <= len(supporting)
            if margin is not None and text != "fallen":
                assert margin == pytest.approx(state_margin(setup.robot, legs, deficient))
            n += 1
    assert n >= 500


def test_each_fall_leaves_a_marker_and_a_tilted_body(run_log):
    falls = list(run_log.of(T.FALL))
    markers = [e for m in run_log.of(T.SCENE) for e in m["entities"] if e["id"].startswith("fall-")]
    assert len(falls) >= 5 and [e["id"] for e in markers] == [f"fall-{k}" for k in range(1, len(falls) + 1)]
    assert all(e["frame_id"] == "world" and e["cubes"][0]["pose"]["position"]["z"] < 0.01 for e in markers)
    fell_at = {ns for topic, ns, _ in run_log.messages if topic == T.FALL}
    tilted = {t["timestamp"]["sec"] * 10**9 + t["timestamp"]["nsec"] for m in run_log.of(T.TF)
              for t in m["transforms"] if t["child_frame_id"] == "body" and t["rotation"]["w"] < 0.999}
    assert fell_at <= tilted and len(fell_at) == len(falls)  # the body lies tilted from each fall on


def test_events_say_what_the_supervisor_did(run_log, setup):
    lines = list(run_log.of(T.EVENTS))
    names = Counter(m["name"] for m in lines)
    falls = list(run_log.of(T.FALL))
    assert names["epoch"] == len(setup.experiment.epochs)
    assert names["speed"] == len(list(run_log.of(T.SPEED)))
    assert names["fall"] == len(falls)
    assert names["retry"] == sum("stood_up_at" in f for f in falls)  # optional: left out when there is none
    assert names["reset"] == sum("stood_up_at" not in f for f in falls)
    assert names["give-up"] == sum(s["source"] == "reset" for s in run_log.of(T.STEP))
    assert names["slowdown"] >= 2 and names["cycle"] >= 1
    levels = {m["name"]: m["level"] for m in lines}
    assert levels["fall"] == fox.LOG_LEVELS["WARNING"] and levels["epoch"] == fox.LOG_LEVELS["INFO"]
    epochs = [m["message"] for m in lines if m["name"] == "epoch"]
    assert epochs[1].startswith("epoch B: steps 101-200, speed 4") and "deficient legs: 6" in epochs[-1]


def test_a_robot_the_hardware_cannot_reach_is_drawn_with_straight_legs(setup):
    short = load_hardware()
    short = dataclasses.replace(short, legs=tuple(dataclasses.replace(lg, femur_cm=1.0, tibia_cm=1.0)
                                                  for lg in short.legs))
    builder = scene_builder(setup, short)
    out = builder(T.PHASE, {"episode": 0, "step": 1, "attempt": 1, "phase": "retract", "legs": [1, 2, 3, 4, 5, 0],
                            "margin": 5.0}, 10**9)
    assert [t for t, _ in out] == [T.TF_STATIC]  # the fixed frames first; a simulated run's scene goes out with
    # the step's record, or the run's end
    out = builder(T.RUN, {"event": "end", "detail": "test"}, 10**9 + 1)
    tf = next(m for t, m in out if t == T.TF)
    children = {t["child_frame_id"]: t["parent_frame_id"] for t in json.loads(tf)["transforms"]}
    assert children["leg1_foot"] == "leg1_coxa" and children["leg1_coxa"] == "leg1_hip" and "leg1_femur" not in children


def test_the_last_message_of_each_scene_topic_before_any_time_holds_the_whole_robot(run_log):
    """Seek-safe: a viewer that seeks shows each topic's last message before the new time."""
    static = list(run_log.of(T.TF_STATIC))
    first = next(t for t, _, _ in run_log.messages if t in T.VIEW)
    assert first == T.TF_STATIC and len(static) == 1
    assert {t["child_frame_id"]: t["parent_frame_id"] for t in static[0]["transforms"]} == \
        {f"leg{n}_hip": "body" for n in range(1, 7)}
    moving = {"body"} | {f"leg{n}_{j}" for n in range(1, 7) for j in ("coxa", "femur", "tibia", "foot")}
    tfs, scenes = list(run_log.of(T.TF)), list(run_log.of(T.SCENE))
    assert len(tfs) >= 500 and len(scenes) >= 500
    assert all({t["child_frame_id"] for t in m["transforms"]} == moving for m in tfs)
    assert all({"body", "legs", "margin"} <= {e["id"] for e in m["entities"]} for m in scenes)
    start = next(ns for t, ns, m in run_log.messages if t == T.RUN and m["event"] == "start")
    first = {t: ns for t, ns, _ in reversed(run_log.messages) if t in (T.TF, T.SCENE)}
    assert first == {T.TF: start, T.SCENE: start}  # a whole robot from the log's start: the initial state
    legs = next(e for e in scenes[0]["entities"] if e["id"] == "legs")
    assert [ln["color"] for ln in legs["lines"][:6]] == [SUPPORTING] * 6


def test_transforms_hold_the_robot_still_between_steps(run_log):
    """Each /tf message first holds every frame as the previous message left it, 1 ns before its first phase,
    so that a viewer interpolating between stamps does not glide from one step's pose to the next."""
    last: dict[str, dict] = {}
    for m in run_log.of(T.TF):
        stamps = [t["timestamp"]["sec"] * 10**9 + t["timestamp"]["nsec"] for t in m["transforms"]]
        if last:
            held = [t for t, ns in zip(m["transforms"], stamps) if ns == stamps[0]]
            assert stamps[0] < min(stamps[len(held):], default=stamps[0] + 1)
            assert {t["child_frame_id"]: (t["translation"], t["rotation"]) for t in held} == \
                {c: (t["translation"], t["rotation"]) for c, t in last.items()}
        for t in m["transforms"]:
            last[t["child_frame_id"]] = t


def test_world_and_body_are_rep_103_x_forward_y_left_z_up(run_log):
    hw = load_hardware()
    hips = {t["child_frame_id"]: t["translation"] for t in next(run_log.of(T.TF_STATIC))["transforms"]}
    left, right = [lg for lg in hw.legs if lg.mount[0] < 0], [lg for lg in hw.legs if lg.mount[0] > 0]
    assert left and right  # the hardware spec (the paper's table frame) puts the left legs at -x
    assert all(hips[f"leg{lg.number}_hip"]["y"] > 0 for lg in left)  # REP 103: left is +y
    assert all(hips[f"leg{lg.number}_hip"]["y"] < 0 for lg in right)
    front = max(hw.legs, key=lambda lg: lg.mount[1])  # the paper's y is forward
    assert hips[f"leg{front.number}_hip"]["x"] == pytest.approx(front.mount[1] / 100)
    bodies = [t["translation"] for m in run_log.of(T.TF) for t in m["transforms"] if t["child_frame_id"] == "body"]
    assert bodies[-1]["x"] > 1 and all(b["y"] == 0 and b["z"] > 0 for b in bodies)  # walked forward along +x


# --- clocks -----------------------------------------------------------------------------------------

def test_a_simulated_run_is_on_the_logical_clock_and_a_serial_one_on_the_wall_clock(tmp_path, capsys):
    import time

    sim, serial = tmp_path / "sim.mcap", tmp_path / "serial.mcap"
    assert main(["run", "--steps", "5", "--no-plot", "--out", str(sim)]) == 0
    t0 = time.time_ns()
    assert main(["run", "--steps", "5", "--no-plot", "--out", str(serial), "--backend", "serial", "--dry-run"]) == 0
    t1 = time.time_ns()
    a, b = read_log(sim), read_log(serial)
    assert a.metadata["clock"] == "logical" and b.metadata["clock"] == "wall"
    assert [ns for _, ns, _ in a.messages][-1] < 10 * 10**9
    times = [ns for _, ns, _ in b.messages]
    assert t0 <= times[0] and times[-1] <= t1
    fggrl_times = [ns for t, ns, _ in b.messages if t not in T.VIEW]
    assert all(x < y for x, y in zip(fggrl_times, fggrl_times[1:]))
    capsys.readouterr()
    assert main(["log", "info", str(serial)]) == 0 and "(wall clock)" in capsys.readouterr().out
    assert main(["log", "info", str(sim)]) == 0 and "(a logical clock)" in capsys.readouterr().out
    # on the wall clock every phase is drawn: three scenes per iteration
    assert len(list(b.of(T.SCENE))) >= 3 * 5 and len(list(a.of(T.SCENE))) <= 5 + 2


# --- the shipped layout -------------------------------------------------------------------------------

def _panels(node):
    if isinstance(node, str):
        return [node]
    return _panels(node["first"]) + _panels(node["second"])


def test_the_shipped_layout_shows_topics_and_fields_the_log_has():
    from pathlib import Path

    layout = json.loads((Path(__file__).resolve().parents[1] / "docs/foxglove-layout.json").read_text())
    panels = _panels(layout["layout"])
    assert sorted(panels) == sorted(layout["configById"]) and len(set(panels)) == len(panels)
    kinds = {p.split("!")[0] for p in panels}
    assert kinds == {"3D", "Plot", "StateTransitions", "RosOut"}
    three_d = next(c for p, c in layout["configById"].items() if p.startswith("3D!"))
    axis = 0.2 * three_d["scene"]["transforms"]["axisScale"]  # Foxglove's axis is 0.2 m long at scale 1
    assert axis <= load_hardware().legs[0].tibia_cm / 100  # axes no longer than a leg's tibia
    assert 2 * axis < three_d["cameraState"]["distance"] / 10  # and small in the camera's view
    assert set(three_d["topics"]) == {T.TF_STATIC, T.TF, T.SCENE} and three_d["followTf"] == "body"
    log_panel = next(c for p, c in layout["configById"].items() if p.startswith("RosOut!"))
    assert log_panel["topicToRender"] == T.EVENTS
    paths = [path["value"] for c in layout["configById"].values() for path in c.get("paths", [])]
    assert len(paths) >= 8
    for value in paths:
        topic, field = value.split(".", 1)
        assert field in T.SCHEMAS[topic]["properties"], value
    assert {"/fggrl/step.margin", "/fggrl/reward.reward", "/fggrl/utility.after", "/fggrl/supervisor.dest"} <= \
        set(paths)
    # readable plots (issue 28): no legend takes the panel's room or covers its lines; one scale per panel (a
    # margin in cm is never drawn against a reward or a utility); a panel of two series says which colour is which
    colours = {"#4e98e2": "blue", "#f5774d": "orange"}
    plots = [c for p, c in layout["configById"].items() if p.startswith("Plot!")]
    assert plots and all(not c["showLegend"] for c in plots)
    for c in plots:
        fields = {path["value"].split(".", 1)[1] for path in c["paths"]}
        assert len(fields) == 1 or fields <= {"memorized_states", "memorized_transitions"}, c["foxglovePanelTitle"]
        if len(c["paths"]) > 1:
            assert all(f"{colours[path['color']]}" in c["foxglovePanelTitle"] for path in c["paths"])


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.integers(-20, 20), st.integers(-20, 20)), min_size=1, max_size=12))
def test_the_support_polygon_is_the_convex_hull_of_the_feet(points):
    from fggrl.view.scene import hull

    h = hull(points)
    assert set(h) <= set(points) and len(set(h)) == len(h)
    if len(h) >= 3:
        edges = list(zip(h, h[1:] + h[:1]))
        for (ax, ay), (bx, by) in edges:  # counter-clockwise: every foot on the left of every edge, or on it
            assert all((bx - ax) * (py - ay) - (by - ay) * (px - ax) >= 0 for px, py in points)
        assert all((bx - ax) * (cy - ay) - (by - ay) * (cx - ax) > 0  # no three corners in a line
                   for (ax, ay), (bx, by), (cx, cy) in zip(h, h[1:] + h[:1], h[2:] + h[:2]))


def test_a_scene_that_fails_stops_itself_and_not_the_run(setup, tmp_path, capsys):
    def broken(topic, message, ns):
        if topic == T.PHASE and message["step"] == 3:
            raise ValueError("drawing failed")
        return []

    recorder = Recorder(view=broken)
    path = tmp_path / "run.mcap"
    machines = load_machines()
    with open_log(path, setup, machines, seed=1, command="test") as writer:
        recorder.writer = writer
        run_episode(setup, 1, recorder=recorder, machines=machines, steps=6)
        run_event(recorder, "end", "test")
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "step 3" in err[0] and "drawing failed" in err[0]
    log = read_log(path)
    assert log.complete and len(list(log.of(T.STEP))) == 6 and recorder.view is None
