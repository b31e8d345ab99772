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
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import TYPE_CHECKING

from fggrl.log.errors import LogError

if TYPE_CHECKING:  # the reader loads the MCAP library; the command line needs only FORMATS
    from fggrl.log.reader import LogContents

FORMATS = ("csv", "jsonl", "parquet")
_compact = json.JSONEncoder(separators=(",", ":")).encode


def messages_of(log: LogContents, topic: str) -> list[tuple[int, dict]]:
    """(log_time_ns, message) of ``topic``; a LogError naming the topics there are when it has none."""
    if topic not in log.schemas:
        raise LogError(f"{log.path} has no topic {topic} (it has {', '.join(sorted(log.schemas)) or 'none'})")
    return [(ns, m) for t, ns, m in log.messages if t == topic]


def columns_of(log: LogContents, topic: str, rows) -> list[str]:
    """The schema's fields in order, then any other field the messages have."""
    columns = list(log.schemas[topic].get("properties", {}))
    return columns + [k for k in dict.fromkeys(k for _, m in rows for k in m) if k not in columns]


def _numbers(value) -> bool:
    return isinstance(value, list) and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in value)


def write_csv(log: LogContents, topic: str, out_stream) -> int:
    rows = messages_of(log, topic)
    columns = columns_of(log, topic, rows)
    out = csv.writer(out_stream, lineterminator="\n")
    out.writerow(["log_time_ns", *columns])
    out.writerows([ns, *(_cell(m.get(c)) for c in columns)] for ns, m in rows)
    return len(rows)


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


def write_jsonl(log: LogContents, topic: str, out_stream) -> int:
    rows = messages_of(log, topic)
    for ns, m in rows:
        out_stream.write(_compact({"log_time_ns": ns, **m}) + "\n")
    return len(rows)


def write_parquet(log: LogContents, topic: str, path) -> int:
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        raise LogError("parquet export needs pyarrow: pip install 'fggrl[parquet]'") from None
    rows = messages_of(log, topic)
    columns = columns_of(log, topic, rows)
    table = {"log_time_ns": pa.array([ns for ns, _ in rows], pa.int64())}
    try:
        for c in columns:
            table[c] = pa.array([_parquet_value(m.get(c)) for _, m in rows])
    except (pa.ArrowException, TypeError) as e:
        raise LogError(f"cannot write {topic} as parquet, column {c}: {e}") from None
    try:
        pq.write_table(pa.table(table), str(path))
    except OSError as e:
        raise LogError(f"cannot write {path}: {e}") from None
    return len(rows)


def _parquet_value(value):
    """Numbers, strings, booleans, null and lists of numbers as they are; other nested values as JSON text."""
    return _compact(value) if isinstance(value, (list, dict)) and not _numbers(value) else value


def export(log: LogContents, topic: str, fmt: str, path) -> int:
    """Write ``topic`` to the file ``path`` in ``fmt``; the number of rows."""
    if fmt == "parquet":
        return write_parquet(log, topic, path)
    try:
        with open(path, "w", newline="", encoding="utf-8") as out:
            return (write_csv if fmt == "csv" else write_jsonl)(log, topic, out)
    except OSError as e:
        raise LogError(f"cannot write {path}: {e.strerror or e}") from None


def file_name(topic: str, fmt: str) -> str:
    """``/fggrl/step`` -> ``fggrl_step.csv``."""
    return topic.strip("/").replace("/", "_") + "." + fmt


def export_all(log: LogContents, fmt: str, folder) -> list[tuple[str, Path, int]]:
    """Every topic of the log into ``folder`` (created if need be): (topic, file, rows) for each."""
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise LogError(f"cannot create {folder}: {e.strerror or e}") from None
    return [(t, folder / file_name(t, fmt), export(log, t, fmt, folder / file_name(t, fmt)))
            for t in sorted(log.schemas)]
