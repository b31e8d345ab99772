"""The MCAP log layer: round trips, recovery from killed runs and damaged files, info, CSV export."""

from __future__ import annotations

import argparse
import csv
import io
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.writer import Writer

from fggrl.errors import FggrlError
from fggrl.log import LogError, LogWriter, read_log
from fggrl.log.cli import add_parsers
from fggrl.log.docs import render
from fggrl.log.info import export_csv, format_info, info
from fggrl.log.topics import RUN, SCHEMAS, SERIAL, STEP, TOPICS, serial_bytes, serial_text
from fggrl.log.validate import problems

ROOT = Path(__file__).resolve().parents[1]


def step_message(step: int, **changes) -> dict:
    m = {"episode": 1, "step": step, "epoch": "A", "legs": "six", "state": [4, 3, 0, 4, 0, 5],
         "next": [5, 4, 0, 5, 2, 0], "v_commanded": 2, "v_used": 2, "source": "fsg", "margin": 5.5,
         "reward": 0.25, "attempts": 1, "falls": 0, "memorized_states": 3, "memorized_transitions": 4}
    return {**m, **changes}


def from_schema(s: dict) -> st.SearchStrategy:
    """Values valid under one of our (simple) JSON Schemas."""
    options = []
    for t in s["type"] if isinstance(s["type"], list) else [s["type"]]:
        if t == "null":
            options.append(st.none())
        elif "enum" in s:
            options.append(st.sampled_from(s["enum"]))
        elif t == "integer":
            options.append(st.integers(s.get("minimum", -2**40), s.get("maximum", 2**40)))
        elif t == "number":
            options.append(st.floats(allow_nan=False, allow_infinity=False) | st.integers(-10**6, 10**6))
        elif t == "string":
            options.append(st.text(max_size=12))
        elif t == "boolean":
            options.append(st.booleans())
        elif t == "array":
            options.append(st.lists(from_schema(s["items"]), min_size=s.get("minItems", 0),
                                    max_size=s.get("maxItems", 4)))
        elif t == "object":
            props, required = s.get("properties", {}), set(s.get("required", ()))
            options.append(st.fixed_dictionaries({k: from_schema(v) for k, v in props.items() if k in required},
                                                 optional={k: from_schema(v) for k, v in props.items()
                                                           if k not in required}))
    return st.one_of(options)


ANY_MESSAGE = st.sampled_from([t.name for t in TOPICS]).flatmap(
    lambda topic: st.tuples(st.just(topic), from_schema(SCHEMAS[topic])))


def write_log(path, messages, **kw) -> Path:
    with LogWriter(path, metadata={"seed": "7", "spec.robot": "pitch = 17\n"}, **kw) as w:
        w.attach("robot.toml", b"pitch = 17\n", "application/toml")
        for i, (topic, m) in enumerate(messages):
            w.write(topic, m, log_time_ns=1_000 + i)
    return Path(path)


def mixed_messages(n: int) -> list[tuple[str, dict]]:
    return [(STEP, step_message(i + 1, reward=i / 7)) if i % 3 else (RUN, {"event": "start", "detail": f"m{i}"})
            for i in range(n)]


# --- topics, schemas, docs ------------------------------------------------------------------------

def test_step_topic_has_exactly_the_public_fields():
    fields = ["episode", "step", "epoch", "legs", "state", "next", "v_commanded", "v_used", "source", "margin",
              "reward", "attempts", "falls", "memorized_states", "memorized_transitions"]
    schema = SCHEMAS[STEP]
    assert list(schema["properties"]) == fields and schema["required"] == [f for f in fields if f != "margin"]
    assert schema["additionalProperties"] is False
    assert schema["properties"]["source"]["enum"] == ["memorized-transition", "memorized-state", "fsg", "reset"]
    assert problems(schema, step_message(1)) == []


def test_every_topic_is_documented_and_the_doc_is_current():
    assert (ROOT / "docs/log-topics.md").read_text(encoding="utf-8") == render(), \
        "docs/log-topics.md is stale: run python -m fggrl.log.docs docs/log-topics.md"
    for t in TOPICS:
        assert t.name.startswith("/fggrl/") and t.doc and all(doc for _, _, doc in t.fields)


@pytest.mark.parametrize("change, complaint", [
    ({"state": [4, 3, 0, 4, 0]}, "has 5 items"),
    ({"next": [4, 3, 0, 4, 0, 6]}, "next[5]: 6 is above 5"),
    ({"v_used": True}, "expected integer"),
    ({"source": "guess"}, "is not one of"),
    ({"extra": 1}, "unexpected field 'extra'"),
    ({"margin": float("nan")}, "expected number"),
    ({"margin": None}, "expected number, got None"),  # an optional value is left out, never null
])
def test_validator_rejects_bad_step_messages(change, complaint):
    found = problems(SCHEMAS[STEP], step_message(1, **change))
    assert len(found) == 1 and complaint in found[0]
    missing = step_message(1)
    del missing["falls"]
    assert problems(SCHEMAS[STEP], missing) == ["message: missing field 'falls'"]


# --- writing and reading back ---------------------------------------------------------------------

@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(ANY_MESSAGE, min_size=1, max_size=30))
def test_every_topic_round_trips(messages):
    assert all(problems(SCHEMAS[t], m) == [] for t, m in messages)
    with tempfile.TemporaryDirectory() as tmp:
        log = read_log(write_log(Path(tmp) / "run.mcap", messages, validate=True))
    assert log.complete and log.recovered is None
    sealed = ("steps", "digest")  # the writer seals a closing /fggrl/run event that does not say what it closes
    assert [(t, {k: v for k, v in m.items() if k in w or not (t == RUN and k in sealed)})
            for (t, _, m), (_, w) in zip(log.messages, messages)] == messages
    assert [ns for _, ns, _ in log.messages] == [1_000 + i for i in range(len(messages))]
    assert {t for t, _ in messages} <= set(log.schemas)
    assert all(log.schemas[t] == SCHEMAS[t] for t, _ in messages)


def test_metadata_attachments_and_profile(tmp_path):
    log = read_log(write_log(tmp_path / "run.mcap", mixed_messages(5)))
    assert log.profile == "fggrl" and log.library.startswith("fggrl/")
    assert log.metadata == {"fggrl_version": "0.1.0", "log_format": "2", "seed": "7", "spec.robot": "pitch = 17\n"}
    assert log.attachments["robot.toml"].data == b"pitch = 17\n"
    assert log.attachments["robot.toml"].media_type == "application/toml"


def test_messages_are_compact_json_in_dict_order_and_numpy_values_are_plain(tmp_path):
    path = tmp_path / "run.mcap"
    with LogWriter(path, metadata={}) as w:
        w.write(STEP, step_message(1, state=np.array([4, 3, 0, 4, 0, 5], dtype=np.int8), falls=np.int64(0)))
    raw = path.read_bytes()
    assert json.dumps(step_message(1), separators=(",", ":")).encode() not in raw  # chunks are compressed...
    assert read_log(path).messages[0][2] == step_message(1)  # ...but decode to the same dict, same key order
    assert list(read_log(path).messages[0][2]) == list(step_message(1))


def test_serial_data_is_lossless():
    data = bytes(range(256))
    assert serial_bytes(json.loads(json.dumps(serial_text(data)))) == data


def test_writer_refuses_mistakes(tmp_path):
    path = tmp_path / "run.mcap"
    with LogWriter(path, metadata={}, validate=True) as w:
        with pytest.raises(LogError, match="unknown log topic /mine"):
            w.write("/mine", {})
        with pytest.raises(LogError, match="bad /fggrl/step message: state: has 5 items"):
            w.write(STEP, step_message(1, state=[1, 1, 1, 1, 1]))
        with pytest.raises(LogError, match="cannot be replaced"):
            w.register(STEP, {"title": "fggrl.Step", "type": "object"})
        with pytest.raises(LogError, match="a message is a dict, not list"):
            w.write(RUN, ["start", ""])
        with pytest.raises(LogError, match="bad log time for /fggrl/run: -1"):
            w.write(RUN, {"event": "start", "detail": ""}, log_time_ns=-1)
        w.register("/mine", {"title": "my.Thing", "type": "object"})
        with pytest.raises(LogError, match="is not JSON serialisable"):
            w.write("/mine", {"x": object()})
        w.write("/mine", {"x": 1})
        w.attach("a.toml", b"", "application/toml")
        with pytest.raises(LogError, match="already has an attachment named 'a.toml'"):
            w.attach("a.toml", b"", "application/toml")
    with pytest.raises(LogError, match="is closed"):
        w.write(RUN, {"event": "end", "detail": ""})
    with pytest.raises(LogError, match="cannot create log .*exists"):
        LogWriter(path, metadata={})
    with pytest.raises(LogError, match="cannot create log"):
        LogWriter(tmp_path / "no" / "such" / "dir.mcap", metadata={})
    log = read_log(path)
    assert log.complete and [(t, m) for t, _, m in log.messages] == [("/mine", {"x": 1})]


@pytest.mark.parametrize("exc, event", [(KeyboardInterrupt(), "interrupted"), (RuntimeError("boom\nmore"), "fault")])
def test_leaving_the_with_block_on_an_exception_closes_and_logs_why(tmp_path, exc, event):
    path = tmp_path / "run.mcap"
    with pytest.raises(type(exc)):
        with LogWriter(path, metadata={}) as w:
            w.write(RUN, {"event": "start", "detail": ""})
            raise exc
    log = read_log(path)
    assert log.complete
    assert log.messages[-1][2]["event"] == event
    assert log.messages[-1][2]["detail"] in ("KeyboardInterrupt", "RuntimeError: boom")


def test_sys_exit_0_is_not_an_interruption(tmp_path):
    path = tmp_path / "run.mcap"
    with pytest.raises(SystemExit):
        with LogWriter(path, metadata={}) as w:
            w.write(RUN, {"event": "start", "detail": ""})
            sys.exit(0)
    assert [m["event"] for m in read_log(path).of(RUN)] == ["start"]


def test_a_logged_end_is_not_doubled(tmp_path):
    path = tmp_path / "run.mcap"
    with pytest.raises(RuntimeError):
        with LogWriter(path, metadata={}) as w:
            w.write(RUN, {"event": "fault", "detail": "supervisor: no candidate"})
            raise RuntimeError("no candidate")
    assert [m["event"] for m in read_log(path).of(RUN)] == ["fault"]


def test_interpreter_exit_finishes_an_unclosed_log(tmp_path):
    path = tmp_path / "run.mcap"
    code = ("import sys; from fggrl.log import LogWriter; w = LogWriter(sys.argv[1], metadata={}); "
            "w.write('/fggrl/run', {'event': 'start', 'detail': ''})")
    subprocess.run([sys.executable, "-c", code, str(path)], check=True, timeout=30)
    assert read_log(path).complete


# --- a run killed with SIGKILL --------------------------------------------------------------------

_KILLED = """
import sys, time
from fggrl.log import LogWriter
w = LogWriter(sys.argv[1], metadata={"seed": "1"})
print("ready", flush=True)
i = 0
while True:
    w.write("/fggrl/serial", {"time_ns": time.time_ns(), "direction": "tx", "data": str(i)})
    i += 1
    time.sleep(0.002)  # ~400 messages/s: chunks never fill up, only the flush timer saves them
"""


def test_sigkill_leaves_everything_but_the_last_moments(tmp_path):
    path = tmp_path / "killed.mcap"
    child = subprocess.Popen([sys.executable, "-c", _KILLED, str(path)], stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "ready"
        time.sleep(1.5)
        killed_at = time.time_ns()
        os.kill(child.pid, signal.SIGKILL)
    finally:
        if child.poll() is None:
            child.kill()
        child.wait(timeout=10)
    log = read_log(path)
    sent = list(log.of(SERIAL))
    assert not log.complete and "truncated" in log.recovered and sent, log.recovered
    assert [m["data"] for m in sent] == [str(i) for i in range(len(sent))]  # a prefix, nothing skipped
    assert killed_at - sent[-1]["time_ns"] < 1_000_000_000, log.recovered
    assert log.metadata["seed"] == "1"


# --- damaged files --------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def small_log(tmp_path_factory):
    """A complete log of 18 messages in small chunks, its bytes and its messages."""
    path = write_log(tmp_path_factory.mktemp("log") / "small.mcap", mixed_messages(18), chunk_size=400)
    return path.read_bytes(), read_log(path).messages


def read_bytes(tmp_path, data: bytes):
    path = tmp_path / "damaged.mcap"
    path.write_bytes(data)
    return read_log(path)


def test_every_truncation_recovers_a_prefix(small_log, tmp_path):
    data, messages = small_log
    counts = []
    for cut in range(len(data) + 1):
        try:
            log = read_bytes(tmp_path, data[:cut])
        except LogError as e:
            assert not counts, f"cut at {cut} after a readable prefix: {e}"
            assert "truncated" in str(e) or "empty" in str(e)
            continue
        assert log.messages == messages[:len(log.messages)]
        assert log.complete == (cut == len(data)), (cut, log.recovered)
        assert (log.recovered is None) == log.complete and "\n" not in (log.recovered or "")
        counts.append(len(log.messages))
    assert counts == sorted(counts) and counts[0] == 0 and counts[-1] == len(messages)
    assert len(set(counts)) > 5  # the chunks really are small


def test_every_flipped_byte_is_noticed_and_what_precedes_it_recovered(small_log, tmp_path):
    data, messages = small_log
    for at in range(0, len(data), 3):
        damaged = bytearray(data)
        damaged[at] ^= 0x5A
        try:
            log = read_bytes(tmp_path, bytes(damaged))
        except LogError:
            continue
        assert not log.complete, f"flip at byte {at} went unnoticed"
        assert log.messages == messages[:len(log.messages)]


def test_a_damaged_chunk_is_located(small_log, tmp_path):
    data, messages = small_log
    at = len(data) // 4
    damaged = data[:at] + bytes([data[at] ^ 0xFF]) + data[at + 1:]
    log = read_bytes(tmp_path, damaged)
    assert 0 < len(log.messages) < len(messages)
    assert log.recovered.startswith(f"recovered {len(log.messages)} messages from a damaged file: ")
    assert f"of {len(data)}" in log.recovered


@pytest.mark.parametrize("content, complaint", [
    (b"", "is empty"),
    (b"hello, I am a text file\n", "is not an MCAP file"),
    (b"\x89MCA", "inside the MCAP magic"),
])
def test_files_that_are_not_logs(tmp_path, content, complaint):
    with pytest.raises(LogError, match=complaint) as e:
        read_bytes(tmp_path, content)
    assert "\n" not in str(e.value) and isinstance(e.value, FggrlError)


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(LogError, match="no such file"):
        read_log(tmp_path / "nope.mcap")
    with pytest.raises(LogError, match="is a directory"):
        read_log(tmp_path)


def foreign_mcap(path, profile: str, fggrl_metadata: bool, encoding: str = "json") -> Path:
    with open(path, "wb") as f:
        w = Writer(f)
        w.start(profile=profile, library="other-tool")
        if fggrl_metadata:
            w.add_metadata("fggrl", {"seed": "1"})
        schema = w.register_schema("pose", "jsonschema" if encoding == "json" else "ros2msg", b"{}")
        channel = w.register_channel("/pose", encoding, schema)
        w.add_message(channel, 1, b"{}", 1)
        w.finish()
    return path


@pytest.mark.parametrize("profile, metadata, encoding, complaint", [
    ("", False, "json", "from another program \\(profile '', library 'other-tool'\\)"),
    ("ros2", True, "cdr", "from another program \\(profile 'ros2'"),
    ("fggrl", False, "json", "no fggrl metadata record"),
    ("fggrl", True, "cdr", "channel /pose has message encoding 'cdr'"),
])
def test_mcap_files_from_other_programs(tmp_path, profile, metadata, encoding, complaint):
    path = foreign_mcap(tmp_path / "other.mcap", profile, metadata, encoding)
    with pytest.raises(LogError, match=complaint):
        read_log(path)


# --- info, export, command line -------------------------------------------------------------------

def test_info_summarises_a_log(tmp_path):
    path = write_log(tmp_path / "run.mcap", mixed_messages(9) + [(RUN, {"event": "end", "detail": ""})])
    d = info(path)
    assert d["complete"] and d["topics"] == {STEP: 6, RUN: 4} and d["messages"] == 10
    assert d["seed"] == "7" and d["fggrl_version"] == "0.1.0" and d["outcome"] == "end"
    assert d["episodes"] == 1 and d["steps"] == 6 and d["duration_s"] == pytest.approx(9e-9)
    assert d["metadata_keys"] == ["fggrl_version", "log_format", "seed", "spec.robot"]
    text = format_info(d)
    assert "complete" in text and "/fggrl/step" in text and "robot.toml" in text
    assert "log times 0.000 to 0.000 s (a logical clock)" in text and "1970" not in text


def test_export_csv_round_trip(tmp_path):
    steps = [step_message(1), step_message(2, state=[0, 5, 3, 0, 3, 1], margin=None, source="reset", reward=-1.5)]
    path = write_log(tmp_path / "run.mcap", [(STEP, m) for m in steps] + [(RUN, {"event": "end", "detail": ""})])
    out = io.StringIO()
    assert export_csv(path, STEP, out) == 2
    rows = list(csv.DictReader(io.StringIO(out.getvalue())))
    assert list(rows[0]) == ["log_time_ns", *SCHEMAS[STEP]["properties"]]
    assert rows[1]["state"] == "0 5 3 0 3 1" and rows[1]["margin"] == "" and rows[1]["log_time_ns"] == "1001"
    back = [{k: json.loads("[" + v.replace(" ", ",") + "]") if k in ("state", "next") else
             None if v == "" else v if k in ("epoch", "legs", "source") else json.loads(v)
             for k, v in row.items() if k != "log_time_ns"} for row in rows]
    assert back == steps
    with pytest.raises(LogError, match="has no topic /fggrl/leg"):
        export_csv(path, "/fggrl/leg", io.StringIO())


def run_cli(*argv) -> int:
    parser = argparse.ArgumentParser(prog="fggrl")
    add_parsers(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return args.func(args)


def test_cli_info_and_export(tmp_path, capsys):
    path = write_log(tmp_path / "run.mcap", mixed_messages(6))
    assert run_cli("log", "info", str(path)) == 0
    assert "/fggrl/step" in capsys.readouterr().out
    assert run_cli("log", "info", "--json", str(path)) == 0
    assert json.loads(capsys.readouterr().out)["topics"][STEP] == 4
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(path.read_bytes()[:-200])
    out = tmp_path / "steps.csv"
    assert run_cli("log", "export", str(cut), "--topic", STEP, "--csv", "-o", str(out)) == 0
    assert "warning:" in capsys.readouterr().err
    assert len(out.read_text().splitlines()) == 5
    with pytest.raises(SystemExit):
        run_cli("log", "export", str(path), "--topic", STEP)  # --csv is the one format, and required
