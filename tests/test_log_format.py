"""Log format 2: what Foxglove's readers need (indexes, one type per field, no null), the refusal of older
formats by check and replay, and ``fggrl log upgrade``."""

from __future__ import annotations

import json

import pytest
from mcap.reader import make_reader

from fggrl.cli import main
from fggrl.log import topics as T
from fggrl.log.reader import read_log
from fggrl.log.seal import Seal, step_text
from fggrl.log.writer import Encoded, LogWriter


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    assert "Traceback" not in out.out + out.err
    return code, out.out, out.err


def _types(schema, where="schema"):
    """Every ``type`` keyword in a JSON Schema, with where it is."""
    if not isinstance(schema, dict):
        return
    if "type" in schema:
        yield where, schema["type"]
    for name, sub in schema.get("properties", {}).items():
        yield from _types(sub, f"{where}.{name}")
    if "items" in schema:
        yield from _types(schema["items"], f"{where}[]")
    for sub in schema.get("oneOf", []):
        yield from _types(sub, where)


def test_every_schema_has_one_json_type_per_field():
    for topic, schema in T.SCHEMAS.items():
        for where, kind in _types(schema):
            assert isinstance(kind, str) and kind != "null", f"{topic} {where}: {kind!r}"


def test_a_run_log_has_message_indexes_statistics_and_no_null(short_log):
    with open(short_log, "rb") as f:
        summary = make_reader(f).get_summary()
        assert summary.statistics.message_count == sum(summary.statistics.channel_message_counts.values()) > 0
        assert summary.chunk_indexes and all(c.message_index_offsets for c in summary.chunk_indexes)
        for schema in summary.schemas.values():  # as stored in the file
            assert all(isinstance(kind, str) for _, kind in _types(json.loads(schema.data)))
    log = read_log(short_log)
    assert log.metadata["log_format"] == T.LOG_FORMAT == "2"
    assert not any(v is None for _, _, m in log.messages for v in m.values())
    assert any(t == T.STEP and "margin" not in m for t, _, m in log.messages) or \
        any(t == T.CANDIDATE and "candidate" not in m for t, _, m in log.messages)  # optional fields left out


def test_as_logged_and_as_read_are_inverse_on_optional_fields():
    m = {"episode": 0, "step": 3, "v_commanded": 2, "v_previous": None, "reason": "epoch"}
    logged = T.as_logged(T.SPEED, m)
    assert logged == {"episode": 0, "step": 3, "v_commanded": 2, "reason": "epoch"} and T.as_read(T.SPEED, logged) == m
    assert T.as_logged(T.STEP, {"margin": 1.0}) == {"margin": 1.0}


def format_1_copy(src, dst):
    """``src`` as a format-1 log: the format number 1, null for each value left out, the end sealed over
    those texts (as fggrl wrote before format 2)."""
    log = read_log(src)
    seal = Seal()
    with LogWriter(dst, metadata={**log.metadata, "log_format": "1"}) as w:
        for a in log.attachments.values():
            w.attach(a.name, a.data, a.media_type)
        for topic, ns, m in log.messages:
            if topic == T.RUN:
                closing = m["event"] != "start"
                w.write(topic, {**m, "steps": seal.steps if closing else None,
                                "digest": seal.digest if closing else None}, ns)
                continue
            old = T.as_read(topic, m) if topic in T.OPTIONAL else m
            if topic == T.STEP:
                seal.add(step_text(old))
            w.write(topic, Encoded(json.dumps(old, separators=(",", ":"))), ns)
    return dst


@pytest.fixture(scope="module")
def old_log(short_log, tmp_path_factory):
    return format_1_copy(short_log, tmp_path_factory.mktemp("old") / "old.mcap")


def test_check_and_replay_refuse_an_older_format_in_one_line(old_log, capsys):
    for argv in (["check", str(old_log)], ["replay", str(old_log)]):
        code, out, err = run(capsys, *argv)
        assert code == 2 and len(err.strip().splitlines()) == 1, err
        assert "format-1 log" in err and "fggrl log upgrade" in err and str(old_log) in err


def test_upgrade_rewrites_a_format_1_log_that_then_passes_check_and_replay(old_log, short_log, tmp_path, capsys):
    before = old_log.read_bytes()
    new = tmp_path / "new.mcap"
    code, _, err = run(capsys, "log", "upgrade", str(old_log), str(new))
    assert code == 0 and "format-1" in err and old_log.read_bytes() == before  # the original is untouched
    assert not list(tmp_path.glob(".*upgrade"))  # no temporary file left
    code, out, _ = run(capsys, "check", str(new))
    assert code == 0 and "all rules hold" in out
    code, out, _ = run(capsys, "replay", str(new))
    assert code == 0 and "replay identical" in out
    fresh, upgraded = read_log(short_log), read_log(new)
    assert upgraded.metadata["log_format"] == "2" and upgraded.metadata["upgraded_from"].startswith("format 1")
    assert set(upgraded.attachments) == set(fresh.attachments)
    # the events are those a format-2 run writes, the scene drawn again as it draws it
    assert [(t, ns, m) for t, ns, m in upgraded.messages if t != T.RUN] == \
        [(t, ns, m) for t, ns, m in fresh.messages if t != T.RUN]


def test_upgrade_keeps_a_broken_seal_broken(old_log, tmp_path, capsys):
    """A format-1 log whose steps were edited after the run must not come out of an upgrade resealed."""
    log = read_log(old_log)
    tampered = tmp_path / "tampered.mcap"
    with LogWriter(tampered, metadata=dict(log.metadata)) as w:
        for topic, ns, m in log.messages:
            if topic == T.STEP and m["step"] == 7:
                m = {**m, "reward": m["reward"] + 0.5}
            w.write(topic, m if topic == T.RUN else Encoded(json.dumps(m, separators=(",", ":"))), ns)
    new = tmp_path / "new.mcap"
    code, _, err = run(capsys, "log", "upgrade", str(tampered), str(new))
    assert code == 0 and "not sealed again" in err
    code, out, _ = run(capsys, "check", str(new))
    assert code == 1 and "end:" in out


def test_upgrade_refuses_to_write_over_its_input_also_through_a_link(old_log, tmp_path, capsys):
    before = old_log.read_bytes()
    link = tmp_path / "link.mcap"
    link.symlink_to(old_log)
    for out_path in (old_log, link):
        code, _, err = run(capsys, "log", "upgrade", str(old_log), str(out_path))
        assert code == 2 and len(err.strip().splitlines()) == 1 and "being upgraded" in err
    assert old_log.read_bytes() == before


def test_upgrade_refuses_a_current_log_and_keeps_what_a_cut_one_holds(old_log, short_log, tmp_path, capsys):
    code, _, err = run(capsys, "log", "upgrade", str(short_log), str(tmp_path / "x.mcap"))
    assert code == 2 and "already a format-2 log" in err and not (tmp_path / "x.mcap").exists()
    data = old_log.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])  # in the middle of a chunk, most likely: the log has few
    new = tmp_path / "new.mcap"
    code, _, err = run(capsys, "log", "upgrade", str(cut), str(new))
    assert code == 2 and "holds what it held" in err
    kept = read_log(new)
    assert kept.complete and [m["step"] for t, _, m in kept.messages if t == T.STEP] == \
        [m["step"] for t, _, m in read_log(cut).messages if t == T.STEP]
    code, out, _ = run(capsys, "check", str(new))
    assert code == 0 and "all rules hold" in out
    end = [m for t, _, m in kept.messages if t == T.RUN][-1]
    assert end["event"] == "fault" and "ends early" in end["detail"]  # the upgrade says the original was cut


def without_indexes(src, dst):
    """``src`` rewritten as another tool might: the same records, no message indexes, no summary."""
    from mcap.reader import make_reader
    from mcap.writer import CompressionType, IndexType, Writer

    with open(src, "rb") as f, open(dst, "wb") as out:
        reader = make_reader(f)
        header = reader.get_header()
        w = Writer(out, index_types=IndexType.NONE, compression=CompressionType.LZ4, repeat_channels=False,
                   repeat_schemas=False, use_statistics=False, use_summary_offsets=False)
        w.start(header.profile, "another tool")
        for record in reader.iter_metadata():
            w.add_metadata(record.name, record.metadata)
        for a in reader.iter_attachments():
            w.add_attachment(a.log_time, a.create_time, a.name, a.media_type, a.data)
        schemas, channels = {}, {}
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            if schema.id not in schemas:
                schemas[schema.id] = w.register_schema(schema.name, schema.encoding, schema.data)
            if channel.id not in channels:
                channels[channel.id] = w.register_channel(channel.topic, channel.message_encoding,
                                                          schemas[schema.id])
            w.add_message(channels[channel.id], message.log_time, message.data, message.publish_time,
                          message.sequence)
        w.finish()
    return dst


def test_check_and_replay_read_a_log_another_tool_wrote_without_indexes(short_log, tmp_path, capsys):
    bare = without_indexes(short_log, tmp_path / "bare.mcap")
    with open(bare, "rb") as f:
        summary = make_reader(f).get_summary()
        assert summary is None or not any(c.message_index_offsets for c in summary.chunk_indexes)
    code, out, _ = run(capsys, "check", str(bare))
    assert code == 0 and "all rules hold" in out
    code, out, _ = run(capsys, "replay", str(bare))
    assert code == 0 and "replay identical" in out


def test_upgrade_refuses_a_log_another_program_wrote_in_one_line(tmp_path, capsys):
    from mcap.writer import Writer

    other = tmp_path / "other.mcap"
    with open(other, "wb") as f:
        w = Writer(f)
        w.start("ros2", "rosbag2")
        w.add_message(w.register_channel("/chatter", "cdr", w.register_schema("std_msgs/String", "ros2msg", b"")),
                      1, b"\x00", 1)
        w.finish()
    for src in (other, tmp_path / "missing.mcap"):
        code, _, err = run(capsys, "log", "upgrade", str(src), str(tmp_path / "new.mcap"))
        assert code == 2 and len(err.strip().splitlines()) == 1 and str(src) in err
    assert not (tmp_path / "new.mcap").exists()


def test_check_fails_a_log_whose_stored_schema_foxglove_would_refuse(short_log, tmp_path, capsys):
    """A current-format log whose stored schema has a nullable field (as format 1 had): Foxglove drops the
    topic ("Unsupported type"), so check fails it too; a stored schema that is not fggrl's fails as well."""
    from mcap.reader import make_reader
    from mcap.writer import IndexType, Writer

    def rewrite(dst, change):
        with open(short_log, "rb") as f, open(dst, "wb") as out:
            reader = make_reader(f)
            w = Writer(out, index_types=IndexType.ALL)
            w.start(reader.get_header().profile, "test")
            for record in reader.iter_metadata():
                w.add_metadata(record.name, record.metadata)
            ids = {}
            for schema, channel, message in reader.iter_messages(log_time_order=False):
                if channel.id not in ids:
                    data = json.loads(schema.data)
                    if channel.topic == T.STEP:
                        change(data)
                    sid = w.register_schema(schema.name, schema.encoding, json.dumps(data).encode())
                    ids[channel.id] = w.register_channel(channel.topic, channel.message_encoding, sid)
                w.add_message(ids[channel.id], message.log_time, message.data, message.publish_time)
            w.finish()
        return dst

    def nullable(s):
        s["properties"]["margin"]["type"] = ["number", "null"]

    def other(s):
        s["properties"]["margin"]["description"] = "edited"

    for name, change, says in (("nullable", nullable, "which Foxglove refuses"), ("other", other, "not fggrl's")):
        code, out, _ = run(capsys, "check", str(rewrite(tmp_path / f"{name}.mcap", change)))
        assert code == 1 and f"log: schema: the log's schema of {T.STEP}" in out and says in out, out
