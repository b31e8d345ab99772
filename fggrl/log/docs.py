"""Render docs/log-topics.md from fggrl.log.topics: ``python -m fggrl.log.docs docs/log-topics.md``."""

from __future__ import annotations

import sys

from fggrl.log.topics import LOG_FORMAT, METADATA_KEYS, OLD_FORMATS, TOPICS, VIEW_TOPICS
from fggrl.log.writer import FLUSH_INTERVAL

_OLD = "\n".join(f"- format {k}: {v}" for k, v in OLD_FORMATS.items())
_HEADER = f"""\
# fggrl log topics

<!-- Generated from fggrl/log/topics.py by `python -m fggrl.log.docs docs/log-topics.md`; do not edit. -->

A run's log is an MCAP file with profile `fggrl` (log format {LOG_FORMAT}). Each topic is a channel with
message encoding `json` and a `jsonschema` schema whose name is the schema title below. Each field
has exactly one JSON type (Foxglove's schema parser refuses a list of types). Every field is required
but those marked *optional*, which a message leaves out when it has no value: a log holds no `null`.
No other field is allowed. A *state* is an array of six leg-states 0..5, leg 1 first, e.g.
`[4, 3, 0, 4, 0, 5]` for the paper's `[4 3 0 4 0 5]`.

The file has the MCAP library's default indexes (a message index in every chunk; a summary with the
schemas, channels, chunk, attachment and metadata indexes and the statistics) and CRCs of every chunk
and of the data section. `fggrl check`, `replay`, `log info` and `log export` read a log as a stream,
so they also read one without indexes or summary (written by another tool, or cut off).

A log of an older format is refused by `check` and `replay`, in one line naming its format;
`fggrl log upgrade OLD NEW` rewrites it into the current format (`fggrl.log.upgrade`). The older formats:

{_OLD}

Message log times depend on the run, and the metadata key `clock` says which:

- `wall`: nanoseconds since the Unix epoch. Runs that drive a robot in real time (the serial backend,
  on a real or a virtual SSC-32, or `--dry-run`) use it, so Foxglove's timeline shows the run's real
  duration and date.
- `logical`: a simulated run is not tied to any moment. Its events are stamped `step * 1 s + n` ns
  (n counts the events within the step), so two runs with one seed give identical logs; Foxglove
  shows such a log as starting in 1970, one second per step. The phases of an iteration are then
  nanoseconds apart.

Logs written before the `clock` key existed are on the logical clock when they start before 2000.

The file also holds a metadata record named `fggrl`:

| key | meaning |
|---|---|
"""

_VIEW_HEADER = """
## The 3D scene: Foxglove's own message types

These topics draw the robot in Foxglove's 3D panel and fill its Log panel (`docs/viewing.md`). Their
schemas are Foxglove's (field names, nesting and enums as Foxglove publishes them: times `{sec, nsec}`,
colours r, g, b, a in 0..1, enums as integers), JSON-encoded like every other topic. Every message of
these topics has the log time of the event it was drawn from, and its `timestamp` fields say the same
time. Lengths are metres. Nothing of the run depends on them: `fggrl check` and `fggrl replay` leave
them out.
"""

_FOOTER = f"""
## Files and recovery

Specs are stored as attachments (name = file name). Messages go into small zstd chunks and the writer
flushes the current chunk every {FLUSH_INTERVAL} s while there is something new, so a run that is killed leaves a
file whose events up to about {FLUSH_INTERVAL} s before the end can be read back (`fggrl.log.reader.read_log`,
`fggrl log info`).

## The end of a run, and what check and replay read

Every `/fggrl/run` event other than `start` carries the seal of the run: `steps`, the number of
`/fggrl/step` records written before it, and `digest`, the SHA-256 of their compact JSON texts each
followed by a newline (`fggrl.log.seal`). `fggrl check` validates every record against its topic's
schema, recomputes the seal and fails a log whose end does not close exactly the step records it
holds; it prints the topics no rule reads as "not audited". `fggrl replay` compares every event except
`/fggrl/run`, `/fggrl/serial` and the view topics (and what a real or physics robot measured:
`/fggrl/phase`, `/fggrl/physics`); a run halted by Ctrl-C, a signal or a fault is compared up to the
supervisor's `halt`, a killed run up to the last event its file holds. Both read the log as a stream, in memory that does not grow with its size.

## Export

`fggrl log export LOG --topic T --format csv` (or `--csv`) writes one row per message: `log_time_ns`,
then the fields in the order above. A state is one cell `4 3 0 4 0 5` (space-separated, read by pandas
as a string); an optional field left out is an empty cell; booleans are `true` / `false`; nested values (the Foxglove topics)
are compact JSON.

`--format jsonl` writes one JSON object per line, `{{"log_time_ns": ..., <the message's fields>}}`,
nested values kept (`pandas.read_json(path, lines=True)`). `--format parquet` (`pip install
'fggrl[parquet]'`) writes a Parquet table with the CSV's columns, states as lists of ints.
`--all --out DIR` writes every topic, one file per topic named after it (`/fggrl/step` ->
`fggrl_step.csv`, `/tf` -> `tf.csv`).
"""


def _type(s: dict) -> str:
    """A field's JSON Schema as a short phrase."""
    kind = s["type"]
    if "enum" in s:
        text = " or ".join(f'`"{v}"`' for v in s["enum"])
    elif kind == "array" and s.get("minItems") == s.get("maxItems") == 6:
        text = f"state ({s['minItems']} ints {s['items']['minimum']}..{s['items']['maximum']})"
    elif kind == "array":
        text = f"array of {_type(s['items'])}"
    elif kind == "integer" and "maximum" in s:
        text = f"int {s['minimum']}..{s['maximum']}"
    elif kind == "integer" and "minimum" in s:
        text = f"int >= {s['minimum']}"
    else:
        text = {"integer": "int", "boolean": "bool"}.get(kind, kind)
    return text


def render() -> str:
    """The whole of docs/log-topics.md."""
    out = [_HEADER]
    out += [f"| `{k}` | {v} |\n" for k, v in METADATA_KEYS.items()]
    for t in TOPICS:
        out.append(f"\n## `{t.name}` ({t.title})\n\n{t.doc}\n\n| field | type | meaning |\n|---|---|---|\n")
        optional = set(t.optional)
        out += [f"| `{name}` | {_type(s)}{', optional' if name in optional else ''} | {doc} |\n"
                for name, s, doc in t.fields]
    out.append(_VIEW_HEADER)
    for t in VIEW_TOPICS:
        out.append(f"\n### `{t.name}` ({t.title})\n\n{t.doc}\n\n")
        out += [f"- {line}\n" for line in t.contents]
    out.append(_FOOTER)
    return "".join(out)


def main(argv: list[str]) -> int:
    text = render()
    if argv:
        with open(argv[0], "w", encoding="utf-8") as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
