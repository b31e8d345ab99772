"""A log's topics as files for pandas: CSV, JSON Lines and Parquet, one topic or all (``fggrl log export``).

CSV (one row per message, for ``pandas.read_csv``): the first column is ``log_time_ns``, then the
topic's fields in schema order. A state (or any array of numbers) is one cell of space-separated
values, ``4 3 0 4 0 5``, which pandas keeps as a string, so states can be grouped and counted and
fggrl.model.state.parse reads them back; split one with ``df.state.str.split(expand=True).astype(int)``.
null is an empty cell (NaN), booleans are ``true``/``false``, other nested values are compact JSON.

JSON Lines: one object per message, ``{"log_time_ns": ..., <the message's fields>}``, nested values
kept. Parquet (pyarrow, the ``parquet`` extra): the columns of the CSV, states and other arrays of
numbers as lists, other nested values (the Foxglove topics) as compact JSON text. ``export_all``
writes one file per topic, named after it: ``/fggrl/step`` -> ``fggrl_step.<format>``.

CSV and JSON Lines are written as the log is read, and only the topic exported is decoded; Parquet
holds that one topic. So memory stays flat in the log's length, whatever the format.
"""

from __future__ import annotations

import contextlib
import csv
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Iterator

from fggrl.errors import one_line
from fggrl.log.errors import LogError
from fggrl.outputs import refuse_input_as_output, replacing, write_replacing

if TYPE_CHECKING:  # the reader loads the MCAP library; the command line needs only FORMATS
    from fggrl.log.reader import LogContents

FORMATS = ("csv", "jsonl", "parquet")
_compact = json.JSONEncoder(separators=(",", ":")).encode


def rows_of(log: LogContents, topic: str) -> Iterator[tuple[int, dict]]:
    """(log_time_ns, message) of ``topic``, as they are read; at the end a LogError naming the topics
    there are when the log has no ``topic``. ``log`` may be a stream (fggrl.log.reader.stream_log,
    best with ``topics={topic}``): nothing of it is held."""
    for t, ns, m in log.messages:
        if t == topic:
            yield ns, m
    if topic not in log.schemas:
        raise LogError(f"{log.path} has no topic {topic} (it has {', '.join(sorted(log.schemas)) or 'none'})")


def messages_of(log: LogContents, topic: str) -> list[tuple[int, dict]]:
    """The same, as a list."""
    return list(rows_of(log, topic))


def columns_of(log: LogContents, topic: str) -> list[str]:
    """The schema's fields, in its order."""
    return list(log.schemas[topic].get("properties", {}))


class _Unnamed:
    """Fields of a topic's messages that its schema does not name (a log not written by fggrl): counted, and
    said in one warning, since a CSV or Parquet column is fixed before the rows (JSON Lines keeps them,
    ``columns`` None). Messages whose fields are not of their schema's types (a hand-edited log) are counted
    too and said in one warning: exported as they are, never silently."""

    def __init__(self, topic: str, columns: list[str] | None):
        from fggrl.log.topics import SCHEMAS
        from fggrl.log.validate import Validator

        self.topic, self.columns, self.fields, self.messages = topic, columns and set(columns), {}, 0
        self.validator = Validator(SCHEMAS[topic]) if topic in SCHEMAS else None  # fggrl's own topics
        self.mistyped, self.first = 0, None

    def see(self, message: dict) -> None:
        if self.columns is not None and message.keys() - self.columns:
            self.messages += 1
            self.fields.update(dict.fromkeys(k for k in message if k not in self.columns))
        if self.validator is not None:
            wrong = [p for p in self.validator.problems(message) if "unexpected field" not in p]
            if wrong:
                self.mistyped += 1
                self.first = self.first or wrong[0]

    def warn(self) -> None:
        if self.messages:
            print(f"warning: {self.messages} messages of {self.topic} have fields its schema does not name "
                  f"({', '.join(list(self.fields)[:5])}): left out; --format jsonl keeps them", file=sys.stderr)
        if self.mistyped:
            print(f"warning: {self.mistyped} messages of {self.topic} do not fit its schema (the first: "
                  f"{one_line(self.first)[:120]}): exported as they are; fggrl check names each", file=sys.stderr)


def _numbers(value) -> bool:
    return isinstance(value, list) and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in value)


class _CsvRows:
    """One topic as CSV, a row at a time: ``log_time_ns``, then the schema's fields."""

    def __init__(self, log: LogContents, topic: str, out_stream):
        self.out, self.columns = csv.writer(out_stream, lineterminator="\n"), columns_of(log, topic)
        self.unnamed, self.n = _Unnamed(topic, self.columns), 0
        self.out.writerow(["log_time_ns", *self.columns])

    def add(self, ns: int, m: dict) -> None:
        self.unnamed.see(m)
        self.out.writerow([ns, *(_cell(m.get(c)) for c in self.columns)])
        self.n += 1

    def close(self) -> int:
        self.unnamed.warn()
        return self.n


class _JsonlRows:
    """One topic as JSON Lines, a row at a time: each message whole, with its log time."""

    def __init__(self, log: LogContents, topic: str, out_stream):
        self.out, self.n, self.unnamed = out_stream, 0, _Unnamed(topic, None)

    def add(self, ns: int, m: dict) -> None:
        self.unnamed.see(m)
        self.out.write(_compact({"log_time_ns": ns, **m}) + "\n")
        self.n += 1

    def close(self) -> int:
        self.unnamed.warn()
        return self.n


_ROWS = {"csv": _CsvRows, "jsonl": _JsonlRows}


def _write(fmt: str, log: LogContents, topic: str, out_stream) -> int:
    rows = None
    for ns, m in rows_of(log, topic):
        if rows is None:  # the topic's channel, and so its schema, comes before its first message
            rows = _ROWS[fmt](log, topic, out_stream)
        rows.add(ns, m)
    return (rows or _ROWS[fmt](log, topic, out_stream)).close()  # a topic with no message: its header alone


def write_csv(log: LogContents, topic: str, out_stream) -> int:
    """``topic`` as CSV, written as the log is read; the number of rows."""
    return _write("csv", log, topic, out_stream)


def write_jsonl(log: LogContents, topic: str, out_stream) -> int:
    """``topic`` as JSON Lines, written as the log is read; the number of rows."""
    return _write("jsonl", log, topic, out_stream)


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if _numbers(value):
        return " ".join(map(str, value))
    if isinstance(value, (list, dict)):
        return _compact(value)
    return str(value)


def write_parquet(log: LogContents, topic: str, path) -> int:
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        raise LogError("parquet export needs pyarrow: pip install 'fggrl[parquet]'") from None
    rows = messages_of(log, topic)  # a Parquet file is written whole: this topic's rows are held
    columns = columns_of(log, topic)
    unnamed = _Unnamed(topic, columns)
    for _, m in rows:
        unnamed.see(m)
    table = {"log_time_ns": pa.array([ns for ns, _ in rows], pa.int64())}
    try:
        for c in columns:
            table[c] = pa.array([_parquet_value(m.get(c)) for _, m in rows])
    except (pa.ArrowException, TypeError) as e:
        raise LogError(f"cannot write {topic} as parquet, column {c}: {e}") from None
    try:
        write_replacing(path, lambda where: pq.write_table(pa.table(table), str(where)))
    except OSError as e:
        raise LogError(f"cannot write {path}: {e}") from None
    unnamed.warn()
    return len(rows)


def _parquet_value(value):
    """Numbers, strings, booleans, null and lists of numbers as they are; other nested values as JSON text."""
    return _compact(value) if isinstance(value, (list, dict)) and not _numbers(value) else value


def export(log: LogContents, topic: str, fmt: str, path) -> int:
    """Write ``topic`` to the file ``path`` in ``fmt``; the number of rows."""
    if fmt == "parquet":
        refuse_input_as_output(path, log.path)
        return write_parquet(log, topic, path)
    refuse_input_as_output(path, log.path)
    try:
        with replacing(path, "w", newline="", encoding="utf-8") as out:
            return (write_csv if fmt == "csv" else write_jsonl)(log, topic, out)
    except OSError as e:
        raise LogError(f"cannot write {path}: {e.strerror or e}") from None


def file_name(topic: str, fmt: str) -> str:
    """``/fggrl/step`` -> ``fggrl_step.csv``."""
    return topic.strip("/").replace("/", "_") + "." + fmt


def export_all(path, fmt: str, folder) -> tuple[list[tuple[str, Path, int]], LogContents]:
    """Every topic of the log at ``path`` into ``folder`` (created if need be): (topic, file, rows) for
    each, and the log as read (``complete`` and ``recovered`` say what was lost). CSV and JSON Lines
    are written in one pass over the log, every topic's file open at once; Parquet one topic at a
    time, each on its own pass. Memory never holds the whole log."""
    from fggrl.log.reader import stream_log

    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise LogError(f"cannot create {folder}: {e.strerror or e}") from None
    if fmt == "parquet":
        survey = stream_log(path, topics=())
        for _ in survey.messages:  # decodes nothing: the channels name the topics
            pass
        return [(t, folder / file_name(t, fmt), export(stream_log(path, topics={t}), t, fmt, folder / file_name(t, fmt)))
                for t in sorted(survey.schemas)], survey
    log, rows = stream_log(path), {}
    with contextlib.ExitStack() as files:  # each file renamed into place once every topic is written
        def open_rows(topic: str):
            where = folder / file_name(topic, fmt)
            refuse_input_as_output(where, path)
            try:
                out = files.enter_context(replacing(where, "w", newline="", encoding="utf-8"))
            except OSError as e:
                raise LogError(f"cannot write {where}: {e.strerror or e}") from None
            rows[topic] = _ROWS[fmt](log, topic, out)
            return rows[topic]

        try:
            for t, ns, m in log.messages:
                (rows.get(t) or open_rows(t)).add(ns, m)
            for t in sorted(set(log.schemas) - set(rows)):  # topics with no message: their header alone
                open_rows(t)
            written = [(t, folder / file_name(t, fmt), rows[t].close()) for t in sorted(rows)]
        except OSError as e:
            raise LogError(f"cannot write into {folder}: {e.strerror or e}") from None
    return written, log
