"""``fggrl log export``: one topic or all of them, as CSV, JSON Lines or Parquet."""

import csv
import json
import sys

import pytest

from fggrl.cli import main
from fggrl.log import topics as T
from fggrl.log.export import FORMATS, file_name
from fggrl.log.reader import read_log


@pytest.fixture(scope="module")
def log_path(tmp_path_factory):
    path = tmp_path_factory.mktemp("export") / "run.mcap"
    assert main(["run", "--steps", "40", "--seed", "2", "--no-plot", "--out", str(path)]) == 0
    return path


def _jsonl(path):
    return [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines()]


def test_jsonl_holds_every_message_with_its_log_time(log_path, tmp_path, capsys):
    log = read_log(log_path)
    for topic in (T.STEP, T.TF, T.SCENE):
        out = tmp_path / "t.jsonl"
        assert main(["log", "export", str(log_path), "--topic", topic, "--format", "jsonl", "-o", str(out)]) == 0
        rows = _jsonl(out)
        want = [(ns, m) for t, ns, m in log.messages if t == topic]
        assert [(r.pop("log_time_ns"), r) for r in rows] == want and want


def test_jsonl_to_standard_output(log_path, capsys):
    capsys.readouterr()
    assert main(["log", "export", str(log_path), "--topic", T.PHASE, "--format", "jsonl"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 3 * 40 and json.loads(lines[0])["phase"] == "touchdown"


@pytest.mark.parametrize("fmt", [f for f in FORMATS if f != "parquet"])
def test_all_topics_into_a_folder(log_path, tmp_path, capsys, fmt):
    log = read_log(log_path)
    folder = tmp_path / "out" / fmt
    assert main(["log", "export", str(log_path), "--all", "--format", fmt, "--out", str(folder)]) == 0
    err = capsys.readouterr().err.splitlines()
    assert len(err) == len(log.schemas)
    files = sorted(p.name for p in folder.iterdir())
    assert files == sorted(file_name(t, fmt) for t in log.schemas)
    assert file_name(T.STEP, fmt) == f"fggrl_step.{fmt}" and file_name(T.TF, fmt) == f"tf.{fmt}"
    for topic in log.schemas:
        path = folder / file_name(topic, fmt)
        n = len(_jsonl(path)) if fmt == "jsonl" else len(list(csv.reader(path.open()))) - 1
        assert n == sum(1 for t, _, _ in log.messages if t == topic), topic


def test_parquet_has_the_csv_columns_and_states_as_lists(log_path, tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    out = tmp_path / "steps.parquet"
    assert main(["log", "export", str(log_path), "--topic", T.STEP, "--format", "parquet", "-o", str(out)]) == 0
    table = pq.read_table(out)
    assert table.column_names == ["log_time_ns", *T.SCHEMAS[T.STEP]["properties"]]
    rows = table.to_pylist()
    steps = list(read_log(log_path).of(T.STEP))
    assert [r["state"] for r in rows] == [s["state"] for s in steps] and len(rows) == 40
    folder = tmp_path / "all"
    assert main(["log", "export", str(log_path), "--all", "--format", "parquet", "--out", str(folder)]) == 0
    scene = pq.read_table(folder / "fggrl_scene.parquet").to_pylist()
    assert {e["id"] for e in json.loads(scene[0]["entities"])} >= {"body", "legs"}  # nested values as JSON text


def test_parquet_without_pyarrow_is_one_line(log_path, tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "pyarrow", None)
    monkeypatch.setitem(sys.modules, "pyarrow.parquet", None)
    capsys.readouterr()
    assert main(["log", "export", str(log_path), "--topic", T.STEP, "--format", "parquet",
                 "-o", str(tmp_path / "x.parquet")]) == 2  # a missing extra: exit 2, as every command
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pip install 'fggrl[parquet]'" in err[0]


@pytest.mark.parametrize("args, code", [
    (["--all", "--format", "csv"], 2),  # no --out
    (["--topic", T.STEP, "--format", "csv", "--out", "d"], 2),  # --out is for --all
    (["--topic", T.STEP, "--format", "parquet"], 2),  # parquet to a terminal
    (["--topic", "/fggrl/nothing", "--format", "jsonl"], 2),
])
def test_bad_export_requests_are_one_line(log_path, capsys, args, code):
    capsys.readouterr()
    assert main(["log", "export", str(log_path), *args]) == code
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0]


def test_a_topic_filter_decodes_only_that_topic_and_still_names_every_topic(log_path, monkeypatch):
    from fggrl.log import reader

    decoded = []
    real = reader.json.loads
    monkeypatch.setattr(reader.json, "loads", lambda data: decoded.append(1) or real(data))
    whole = read_log(log_path)
    n_all = len(decoded)
    decoded.clear()
    steps = read_log(log_path, topics={T.STEP})
    assert {t for t, _, _ in steps.messages} == {T.STEP}
    assert [m for _, _, m in steps.messages] == list(whole.of(T.STEP))
    # decoded: each channel's schema, and the step messages; the other topics were framed, never decoded
    assert len(decoded) == len(steps.schemas) + len(steps.messages) < n_all
    assert steps.schemas.keys() == whole.schemas.keys() and steps.complete


def test_export_of_one_topic_reads_past_a_broken_message_of_another(log_path, tmp_path):
    """Only the exported topic is decoded: a message of another topic that is not JSON, which ends a
    whole read there, does not cut the export short."""
    from fggrl.log.writer import Encoded, LogWriter

    log, bad = read_log(log_path), tmp_path / "bad.mcap"
    with LogWriter(bad, metadata=log.metadata) as w:
        for i, (t, ns, m) in enumerate(log.messages):
            w.write(t, m, ns)
            if i == 100:
                w.write(T.LEG, Encoded("{not json"), ns)
    assert not read_log(bad).complete  # read whole, the log stops at the broken message
    out = tmp_path / "steps.csv"
    assert main(["log", "export", str(bad), "--topic", T.STEP, "--format", "csv", "-o", str(out)]) == 0
    assert len(list(csv.reader(out.open()))) == 1 + len(list(log.of(T.STEP)))
