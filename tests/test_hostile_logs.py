"""The hostile suite, logs and their commands (issue 20): each test is named by what it feeds in.

Each asserts the exit code, one line on stderr, no traceback, nothing lost (an input log is byte for
byte what it was, an output is whole or untouched), and no process left behind.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import psutil
import pytest

from fggrl.cli import main
from fggrl.log.reader import read_log
from fggrl.log.topics import SCHEMAS, STEP
from fggrl.log.writer import METADATA_NAME, PROFILE


@pytest.fixture(autouse=True)
def no_process_left_behind():
    before = {p.pid for p in psutil.Process().children(recursive=True)}
    yield
    deadline = time.monotonic() + 5
    while True:
        left = [p for p in psutil.Process().children(recursive=True) if p.pid not in before and p.is_running()
                and p.status() != psutil.STATUS_ZOMBIE]
        if not left or time.monotonic() > deadline:
            break
        time.sleep(0.05)
    assert not left, f"processes left behind: {[p.cmdline() for p in left]}"


def run(capsys, *argv) -> tuple[int, str, str]:
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    assert "Traceback" not in out.out + out.err
    return code, out.out, out.err


def refused(capsys, code: int, *argv) -> str:
    """Run ``argv``; it must exit ``code`` with one line on stderr, which is returned."""
    got, _, err = run(capsys, *argv)
    assert got == code, err
    assert len(err.strip().splitlines()) == 1, err
    return err


def rewrite(src, out, change=lambda topic, message: json.dumps(message).encode(), metadata=None) -> None:
    """The log at ``src`` written again to ``out`` through mcap's own writer (not fggrl's, which refuses
    bad messages): ``change(topic, message)`` gives each message's bytes, ``metadata`` replaces the run's."""
    from mcap.writer import CompressionType, Writer

    c = read_log(src)
    with open(out, "wb") as f:
        w = Writer(f, compression=CompressionType.ZSTD)
        w.start(PROFILE, "hostile")
        w.add_metadata(METADATA_NAME, dict(c.metadata) if metadata is None else metadata)
        for a in c.attachments.values():
            w.add_attachment(a.log_time_ns, a.log_time_ns, a.name, a.media_type, a.data)
        channels = {}
        for t, ns, m in c.messages:
            if t not in channels:
                schema = c.schemas[t]
                sid = w.register_schema(SCHEMAS.get(t, schema).get("title", t), "jsonschema", json.dumps(schema).encode())
                channels[t] = w.register_channel(t, "json", sid)
            w.add_message(channels[t], ns, change(t, m), ns)
        w.finish()


@pytest.fixture
def log_copy(short_log, tmp_path) -> Path:
    copy = tmp_path / "run.mcap"
    copy.write_bytes(short_log.read_bytes())
    return copy


# --- data lost --------------------------------------------------------------------------------------

@pytest.mark.parametrize("how", ["same path", "another spelling", "symbolic link", "hard link"])
@pytest.mark.parametrize("fmt", ["jsonl", "csv"])
def test_export_output_that_is_its_input_log(log_copy, capsys, monkeypatch, how, fmt):
    monkeypatch.chdir(log_copy.parent)
    before = log_copy.read_bytes()
    output = {"same path": log_copy, "another spelling": Path("..") / log_copy.parent.name / log_copy.name,
              "symbolic link": log_copy.parent / "link.mcap", "hard link": log_copy.parent / "hard.mcap"}[how]
    if how == "symbolic link":
        output.symlink_to(log_copy)
    elif how == "hard link":
        os.link(log_copy, output)
    err = refused(capsys, 2, "log", "export", "--topic", STEP, "--format", fmt, "-o", output, log_copy)
    assert "is the input" in err
    assert log_copy.read_bytes() == before


def test_export_all_into_the_folder_of_a_log_named_like_an_output(short_log, tmp_path, capsys):
    log = tmp_path / "fggrl_step.csv"  # what --all writes for /fggrl/step
    log.write_bytes(short_log.read_bytes())
    err = refused(capsys, 2, "log", "export", "--all", "--format", "csv", "--out", tmp_path, log)
    assert "is the input" in err and log.read_bytes() == short_log.read_bytes()


def test_export_to_dash_is_standard_output(log_copy, capsys, monkeypatch):
    monkeypatch.chdir(log_copy.parent)
    code, out, err = run(capsys, "log", "export", "--topic", STEP, "--csv", "-o", "-", log_copy)
    assert code == 0 and out.startswith("log_time_ns,episode,step,") and len(out.splitlines()) == 41
    assert not Path("-").exists()


def test_export_that_fails_leaves_the_file_it_would_replace(log_copy, capsys):
    old = log_copy.parent / "steps.csv"
    old.write_text("a good export\n")
    err = refused(capsys, 2, "log", "export", "--topic", "/no/such/topic", "--csv", "-o", old, log_copy)
    assert "no topic /no/such/topic" in err
    assert old.read_text() == "a good export\n"
    assert sorted(p.name for p in log_copy.parent.iterdir()) == ["run.mcap", "steps.csv"]  # no temporary left


def test_export_over_an_existing_file_replaces_it_whole(log_copy, capsys):
    old = log_copy.parent / "steps.jsonl"
    old.write_text("an older export\n")
    code, _, _ = run(capsys, "log", "export", "--topic", STEP, "--format", "jsonl", "-o", old, log_copy)
    rows = old.read_text().splitlines()
    assert code == 0 and len(rows) == 40 and json.loads(rows[-1])["step"] == 40
    assert sorted(p.name for p in log_copy.parent.iterdir()) == ["run.mcap", "steps.jsonl"]


def test_export_interrupted_part_way_leaves_the_file_it_would_replace(log_copy, capsys, monkeypatch):
    import fggrl.log.export as export

    old = log_copy.parent / "steps.csv"
    old.write_text("a good export\n")
    rows = export._CsvRows.add

    def add(self, ns, m):  # Ctrl-C after the 20th row
        if self.n == 20:
            raise KeyboardInterrupt
        rows(self, ns, m)

    monkeypatch.setattr(export._CsvRows, "add", add)
    assert refused(capsys, 130, "log", "export", "--topic", STEP, "--csv", "-o", old, log_copy)
    assert old.read_text() == "a good export\n"
    assert sorted(p.name for p in log_copy.parent.iterdir()) == ["run.mcap", "steps.csv"]


def test_run_out_an_existing_log(log_copy, capsys, tmp_path):
    before = log_copy.read_bytes()
    err = refused(capsys, 2, "run", "--steps", "3", "--out", log_copy, "--no-plot")
    assert str(log_copy) in err and log_copy.read_bytes() == before


def test_log_cut_while_it_is_read(chunked_log, tmp_path):
    """Another program cuts the log while it is read (the export over its input did): what was read is
    kept, the rest said lost, in one line."""
    from fggrl.log.reader import stream_log

    copy = tmp_path / "cut.mcap"
    copy.write_bytes(chunked_log.read_bytes())
    log = stream_log(copy)
    first = [next(log.messages) for _ in range(10)]
    os.truncate(copy, copy.stat().st_size // 3)
    rest = list(log.messages)
    assert len(first) == 10 and 10 + len(rest) < len(read_log(chunked_log).messages) // 2
    assert not log.complete and "while it is read" in log.recovered and "\n" not in log.recovered


# --- false verdicts ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def steps_160(tmp_path_factory) -> Path:
    log = tmp_path_factory.mktemp("steps160") / "run.mcap"
    assert main(["run", "--seed", "3", "--steps", "160", "--out", str(log), "--no-plot"]) == 0
    return log


@pytest.mark.parametrize("topic", ["/fggrl/leg", "/fggrl/step", "/fggrl/utility"])
def test_check_of_a_log_with_an_undecodable_record_and_a_violation_50_steps_later(steps_160, tmp_path, capsys,
                                                                                topic):
    seen = {"step": 0, "spoiled": False}

    def change(t, m):
        if t == topic and m.get("step") == 100 and not seen["spoiled"]:
            seen["spoiled"] = True
            return b"\xff not a JSON object {"
        if t == STEP and m["step"] == 150:
            m = {**m, "reward": m["reward"] + 0.5}
        return json.dumps(m).encode()

    tampered = tmp_path / "tampered.mcap"
    rewrite(steps_160, tampered, change)
    code, out, _ = run(capsys, "check", "--max", "1000", tampered)
    assert code == 1
    assert f"episode 0 step 100: readable: a {topic} record cannot be read: a {topic} message in the CHUNK " \
           "record at byte" in out
    assert "episode 0 step 150: reward: recorded" in out  # checking went on after the damage


@pytest.fixture(scope="module")
def three_steps(tmp_path_factory):
    from tests.conftest import SHORT_EXPERIMENT

    d = tmp_path_factory.mktemp("three")
    (d / "short.toml").write_text(SHORT_EXPERIMENT)
    return d / "short.toml"


def test_check_of_a_run_interrupted_at_every_event_of_a_step(three_steps, tmp_path, capsys, monkeypatch):
    """Ctrl-C (a KeyboardInterrupt, as fggrl.signals raises for SIGINT, SIGTERM and SIGHUP) before each
    event of step 1 and the first of step 2: every log passes check, as interrupted."""
    from fggrl.runtime.recorder import Recorder

    call = Recorder.__call__
    for k in range(2, 30):  # step 1 is every event 2 to 28 (the scene draws after the recorder's 25th)
        count = {"n": 0}

        def interrupting(self, topic, message, k=k, count=count):
            count["n"] += 1
            if count["n"] == k:
                raise KeyboardInterrupt
            call(self, topic, message)

        monkeypatch.setattr(Recorder, "__call__", interrupting)
        log = tmp_path / f"k{k}.mcap"
        refused(capsys, 130, "run", "--experiment", three_steps, "--seed", "4", "--steps", "3", "--out", log,
                "--no-plot")
        monkeypatch.setattr(Recorder, "__call__", call)
        if not log.exists():  # stopped before its first step: a simulated run keeps no log (nothing to check)
            assert k < 29, "a run stopped in its second step must keep its log"
            continue
        code, out, _ = run(capsys, "check", log)
        assert code == 0 and "all rules hold" in out, (k, out)
        assert "note: the run was interrupted (Ctrl-C at step " in out, (k, out)


def test_replay_of_a_log_that_grows_between_its_two_readings(chunked_log, tmp_path, capsys, monkeypatch):
    """A log still being written: replay surveys it, then reads it again; by then it has grown (as a log
    written by a running `fggrl run` does whenever the replay outlasts the writer's 0.5 s flush)."""
    import fggrl.audit.replay as replay

    data = chunked_log.read_bytes()
    log = tmp_path / "growing.mcap"
    log.write_bytes(data[: len(data) // 2])
    survey = replay.survey_of

    def survey_then_grow(messages, real_robot):
        found = survey(messages, real_robot)
        log.write_bytes(data[: len(data) * 3 // 4])  # the writer went on meanwhile
        return found

    monkeypatch.setattr(replay, "survey_of", survey_then_grow)
    code, out, _ = run(capsys, "replay", log)
    assert code == 0 and "replay identical" in out and "differs" not in out
    first, second = out.splitlines()
    assert "has no footer" in first and "replayed the recovered part, up to its last complete record" in first


@pytest.mark.parametrize("seed", ["", "abc", "1.5", "-3", " 4", "\u00b2", "9" * 5000, "0x10", str(10**30)])
def test_replay_of_a_log_whose_seed_is_not_a_whole_number(short_log, tmp_path, capsys, seed):
    bad = tmp_path / "seed.mcap"
    rewrite(short_log, bad, metadata={**read_log(short_log).metadata, "seed": seed})
    err = refused(capsys, 2, "replay", bad)
    assert str(bad) in err and "seed" in err and len(err) < 400


# --- tracebacks and hangs ---------------------------------------------------------------------------

COMMANDS = [["log", "info"], ["log", "export", "--topic", STEP, "--csv"], ["check"], ["replay"]]


@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: " ".join(c[:2]))
def test_a_fifo_given_as_a_log(tmp_path, capsys, command):
    fifo = tmp_path / "fifo.mcap"
    os.mkfifo(fifo)
    done, opened = threading.Event(), []

    def unblock():  # should the command open the FIFO, waiting for a writer, be one: it is seen, and it ends
        while not done.wait(0.02):
            try:
                fd = os.open(fifo, os.O_WRONLY | os.O_NONBLOCK)  # (ENXIO while no reader has the FIFO open)
            except OSError:
                continue
            opened.append(True)
            os.close(fd)

    threading.Thread(target=unblock, daemon=True).start()
    try:
        err = refused(capsys, 2, *command, fifo)
    finally:
        done.set()
    assert "is a FIFO, not a log file" in err and not opened, err


def test_a_fifo_given_as_a_log_to_the_program(tmp_path):
    """The same through the installed program: it exits at once, leaving no process behind."""
    fifo = tmp_path / "fifo.mcap"
    os.mkfifo(fifo)
    p = subprocess.run([sys.executable, "-m", "fggrl", "check", str(fifo)], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and p.stderr == f"fggrl check: {fifo} is a FIFO, not a log file\n" and not p.stdout


@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: " ".join(c[:2]))
@pytest.mark.parametrize("path, kind", [("/dev/null", "a device"), ("/dev/zero", "a device"), (".", "a directory")])
def test_a_device_or_folder_given_as_a_log(capsys, command, path, kind):
    assert kind in refused(capsys, 2, *command, path)


# --- accepted, though absurd --------------------------------------------------------------------------

def test_check_max_minus_one(short_log, capsys):
    assert "--max -1" in refused(capsys, 2, "check", "--max", "-1", short_log)


@pytest.mark.parametrize("argv, complaint", [
    (["--deficient", "0"], "legs are numbered 1..6"),
    (["--deficient", "7"], "legs are numbered 1..6"),
    (["--deficient", "3", "--locked", "0"], "support positions are 1..5"),
    (["--deficient", "3", "--locked", "6"], "support positions are 1..5"),
    (["--locked", "2"], "--locked needs --deficient"),
    (["--deficient", "3", "--deficient", "3"], "leg 3 is named twice"),
    (["--deficient", "3", "--deficient", "4"], "one failed leg"),
])
def test_optimum_given_absurd_legs(capsys, argv, complaint):
    assert complaint in refused(capsys, 2, "optimum", "--speed", "1", *argv)


def _edited_robot(tmp_path, old: str, new: str) -> Path:
    from fggrl.specs.robot import load_robot

    text = Path(load_robot().source).read_text()
    assert old in text
    path = tmp_path / "edited.toml"
    path.write_text(text.replace(old, new, 1))
    return path


def test_optimum_of_a_robot_with_min_margin_9999(tmp_path, capsys):
    robot = _edited_robot(tmp_path, "min_margin_cm = 2.0", "min_margin_cm = 9999")
    code, out, _ = run(capsys, "verify", "--robot", robot)
    assert code == 0 and "stable (margin >= min) 0 " in out
    code, out, _ = run(capsys, "optimum", "--robot", robot)
    assert code == 0 and out.count("no stable cycle exists") == 4  # every speed, as verify says


def test_optimum_of_a_robot_with_a_leg_moved(tmp_path, capsys):
    from fggrl.model.geometry import state_margin
    from fggrl.specs.robot import load_robot

    robot = _edited_robot(tmp_path, "x_cm = -10.0\ny_cm = -17.0", "x_cm = -10.0\ny_cm = 17.0")
    edited = load_robot(robot)
    code, out, _ = run(capsys, "optimum", "--robot", robot, "--json")
    results = json.loads(out)
    assert code == 0 and [r["exists"] for r in results] == [True, True, False, False]
    for r in results:  # every state of each optimum stands on the robot given
        assert all(state_margin(edited, tuple(s)) >= edited.min_margin_cm for s in r["cycle"])
        assert r["value"] is None or r["value"] >= edited.min_margin_cm


# --- kill -9: a log cut at any record ---------------------------------------------------------------------

def plain_copy(src, out, chunk_size: int) -> Path:
    """The log at ``src`` written again, uncompressed, in chunks of ``chunk_size`` bytes (1: a message each)."""
    from mcap.writer import CompressionType, Writer

    c = read_log(src)
    with open(out, "wb") as f:
        w = Writer(f, compression=CompressionType.NONE, chunk_size=chunk_size)
        w.start(PROFILE, "hostile")
        w.add_metadata(METADATA_NAME, dict(c.metadata))
        channels = {}
        for t, ns, m in c.messages:
            if t not in channels:
                sid = w.register_schema(c.schemas[t].get("title", t), "jsonschema", json.dumps(c.schemas[t]).encode())
                channels[t] = w.register_channel(t, "json", sid)
            w.add_message(channels[t], ns, json.dumps(m).encode(), ns)
        w.finish()
    return out


def records(path) -> list[tuple[int, int, int]]:
    """(opcode, start, end) of each record of the MCAP file at ``path`` (its framing only)."""
    import struct

    from mcap.opcode import Opcode

    data, at, out = Path(path).read_bytes(), 8, []
    while at + 9 <= len(data):
        opcode, length = struct.unpack_from("<BQ", data, at)
        out.append((opcode, at, at + 9 + length))
        at += 9 + length
        if opcode == Opcode.FOOTER:
            break
    return out


def record_ends(path) -> list[tuple[int, int]]:
    """(end offset, chunks so far) after each record of the MCAP file at ``path``."""
    from mcap.opcode import Opcode

    chunks, out = 0, []
    for opcode, _, end in records(path):
        chunks += opcode == Opcode.CHUNK
        out.append((end, chunks))
    return out


def test_check_of_a_log_cut_at_every_record_of_its_last_step(three_steps, tmp_path, capsys):
    """kill -9 leaves a log cut wherever the writer's last chunk ended; in a give-up the step record comes
    before its last attempt's fall. Every prefix of the last step (one message per chunk, so a cut can fall
    between any two records) passes check: what is in the file is consistent, what follows it was never
    written."""
    log = tmp_path / "run.mcap"
    assert main(["run", "--experiment", str(three_steps), "--seed", "4", "--steps", "22", "--out", str(log),
                 "--no-plot"]) == 0
    c = read_log(log)
    steps = [m for t, _, m in c.messages if t == STEP]
    assert steps[-1]["source"] == "reset" and steps[-1]["falls"] == 3  # a give-up: its last fall follows its record
    one = plain_copy(log, tmp_path / "one-message-per-chunk.mcap", chunk_size=1)
    first = next(i for i, (t, _, m) in enumerate(c.messages) if t != STEP and m.get("step") == 22)
    last = next(i for i, (t, _, m) in enumerate(c.messages) if t == "/fggrl/run" and m["event"] == "end")
    data = one.read_bytes()
    cuts = [end for end, n in record_ends(one) if first <= n <= last]
    after_record = 0
    for end in cuts:
        cut = tmp_path / "cut.mcap"
        cut.write_bytes(data[:end])
        code, out, _ = run(capsys, "check", cut)
        assert code == 0 and "all rules hold" in out, (end, out)
        after_record += "of its 3 falls are in the log" in out
    assert after_record >= 2  # the cuts between the step record and its last fall were among them


# --- a chunk that fails its CRC ---------------------------------------------------------------------------

@pytest.mark.parametrize("which", ["last", "middle"])
def test_replay_of_a_log_with_a_chunk_that_fails_its_crc(short_log, tmp_path, capsys, which):
    """The chunk's messages are lost: replay names the loss and never says identical; check fails the log."""
    from mcap.opcode import Opcode

    plain = plain_copy(short_log, tmp_path / "plain.mcap", chunk_size=16 * 1024)
    chunks = [(start, end) for opcode, start, end in records(plain) if opcode == Opcode.CHUNK]
    start, end = chunks[-1] if which == "last" else chunks[len(chunks) // 2]
    data = bytearray(plain.read_bytes())
    data[(start + end) // 2] ^= 0x20  # a byte of a message: the chunk's CRC no longer matches
    bad = tmp_path / "crc.mcap"
    bad.write_bytes(bytes(data))
    code, out, _ = run(capsys, "replay", bad)
    assert code == 1 and "fails its CRC check" in out and "replay identical" not in out, out
    assert ("replay not identical: 1 damaged record lost its messages" if which == "last" else "replay differs") in out
    code, out, _ = run(capsys, "check", bad)
    assert code == 1 and "readable: a record cannot be read" in out


# --- logs of no step: one verdict -------------------------------------------------------------------------

def test_check_of_a_log_with_no_step_fails_whatever_ended_it(short_log, tmp_path, capsys):
    """A run that stopped on a fault before its first step (its log untouched) and a log cut before its
    first message get the same verdict: nothing can be said to hold (the rule 'records')."""
    from mcap.opcode import Opcode

    fault = tmp_path / "fault.mcap"
    code, _, _ = run(capsys, "run", "--backend", "serial", "--port", tmp_path / "no-such-port", "--out", fault,
                     "--no-plot")
    assert code == 1 and fault.exists()
    plain = plain_copy(short_log, tmp_path / "plain.mcap", chunk_size=1)
    metadata = next(end for opcode, _, end in records(plain) if opcode == Opcode.METADATA)
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(plain.read_bytes()[:metadata])
    for log, why in ((fault, "the run's fault: "), (cut, "the file ends before it")):
        code, out, _ = run(capsys, "check", log)
        assert code == 1 and f"log: records: the log holds no step ({why}" in out and "all rules hold" not in out


# --- metadata and records fggrl never writes --------------------------------------------------------------

def test_replay_of_a_log_whose_step_7_margin_was_tampered_names_step_7(short_log, tmp_path, capsys):
    def change(t, m):
        if t == STEP and m["step"] == 7:
            m = {**m, "margin": m["margin"] + 1.0}
        return json.dumps(m).encode()

    bad = tmp_path / "tampered.mcap"
    rewrite(short_log, bad, change)
    code, out, _ = run(capsys, "replay", bad)
    assert code == 1 and "(step 7, /fggrl/step, field 'margin')" in out, out


def test_a_log_naming_the_backend_quantum(short_log, tmp_path, capsys):
    bad = tmp_path / "quantum.mcap"
    rewrite(short_log, bad, metadata={**read_log(short_log).metadata, "backend": "quantum"})
    code, out, _ = run(capsys, "check", bad)
    assert code == 1 and "log: specs: the log names the backend 'quantum', not one of fggrl's" in out
    code, out, _ = run(capsys, "log", "info", bad)
    assert code == 0 and "'quantum': NOT a backend of fggrl" in out
    assert "backend 'quantum'" in refused(capsys, 2, "replay", bad)


@pytest.mark.parametrize("fmt", ["csv", "jsonl"])
def test_export_of_records_of_the_wrong_type_warns(short_log, tmp_path, capsys, fmt):
    def change(t, m):
        if t == STEP and m["step"] in (3, 9):
            m = {**m, "margin": "abc"}
        return json.dumps(m).encode()

    bad = tmp_path / "typed.mcap"
    rewrite(short_log, bad, change)
    code, _, err = run(capsys, "log", "export", "--topic", STEP, "--format", fmt, "-o", tmp_path / f"s.{fmt}", bad)
    assert code == 0 and "warning: 2 messages of /fggrl/step do not fit its schema (the first: margin: expected " \
                         "number, got 'abc')" in err
    code, _, err = run(capsys, "log", "export", "--topic", STEP, "--format", fmt, "-o", tmp_path / f"t.{fmt}",
                       short_log)
    assert code == 0 and "warning" not in err
