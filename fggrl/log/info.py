"""Summaries of a log, for ``fggrl log info``; ``export_csv`` for a topic as CSV (fggrl.log.export)."""

from __future__ import annotations

from collections import Counter
from datetime import datetime, timezone

from fggrl.log.export import write_csv
from fggrl.log.reader import read_log, stream_log
from fggrl.log.topics import RUN, STEP, TOPICS

_YEAR_2000_NS = 946_684_800 * 10**9


def info(path) -> dict:
    """What ``fggrl log info`` shows, as plain data (read as a stream: memory does not grow with the log)."""
    log = stream_log(path)
    counts, episodes, start, end, last_run = Counter(), set(), None, None, None
    for topic, ns, m in log.messages:
        counts[topic] += 1
        start, end = (ns, ns) if start is None else (min(start, ns), max(end, ns))
        if topic == STEP:
            episodes.add(m.get("episode"))
        elif topic == RUN:
            last_run = m
    order = [t.name for t in TOPICS if t.name in counts] + sorted(set(counts) - {t.name for t in TOPICS})
    return {
        "path": log.path,
        "bytes": log.size,
        "complete": log.complete,
        "recovered": log.recovered,
        "library": log.library,
        "fggrl_version": log.metadata.get("fggrl_version"),
        "seed": log.metadata.get("seed"),
        "backend": log.metadata.get("backend"),
        "clock": log.metadata.get("clock") or _guess_clock(start),
        "metadata_keys": sorted(log.metadata),
        "attachments": [{"name": a.name, "media_type": a.media_type, "bytes": len(a.data)}
                        for a in log.attachments.values()],
        "messages": sum(counts.values()),
        "topics": {t: counts[t] for t in order},
        "start_ns": start,
        "end_ns": end,
        "duration_s": (end - start) / 1e9 if start is not None else 0.0,  # span of the log times
        "episodes": len(episodes),
        "steps": counts[STEP],
        "outcome": last_run.get("event") if last_run and last_run.get("event") != "start" else None,
    }


def _guess_clock(start: int | None) -> str | None:
    """For logs older than the ``clock`` metadata: fggrl run's logical clock starts at 0 s."""
    return None if start is None else ("logical" if start < _YEAR_2000_NS else "wall")


def _backend(name: str | None) -> str:
    from fggrl.backends import BACKENDS
    from fggrl.errors import one_line

    if name is None:
        return "(none: sim, as written before the key existed)"
    shown = one_line(name)[:40]
    return shown if name in BACKENDS else f"{shown!r}: NOT a backend of fggrl ({', '.join(BACKENDS)})"


def format_info(d: dict) -> str:
    """The info dict as the aligned text ``fggrl log info`` prints."""
    def when(start, span):
        if start is None:
            return "(no messages)"
        if d["clock"] == "logical":  # fggrl run stamps step * 1 s + event number
            return f"log times {start / 1e9:.3f} to {(start + span * 1e9) / 1e9:.3f} s (a logical clock)"
        if d["clock"] == "simulated":  # the physics robot's simulated time since the run began
            return f"log times {start / 1e9:.3f} to {(start + span * 1e9) / 1e9:.3f} s (simulated time)"
        return f"{datetime.fromtimestamp(start / 1e9, timezone.utc):%Y-%m-%d %H:%M:%S} UTC, {span:.3f} s (wall clock)"

    rows = [
        ("log", f"{d['path']} ({d['bytes']:,} bytes)"),
        ("status", "complete" if d["complete"] else f"INCOMPLETE: {d['recovered']}"),
        ("written by", f"fggrl {d['fggrl_version'] or '?'} ({d['library']})"),
        ("seed", d["seed"] if d["seed"] is not None else "(none)"),
        ("backend", _backend(d.get("backend"))),
        ("time", when(d["start_ns"], d["duration_s"])),
        ("outcome", d["outcome"] or "(no end event: the run was killed, or is still running)"),
        ("episodes", f"{d['episodes']} ({d['steps']:,} steps)"),
        ("messages", f"{d['messages']:,}"),
    ]
    width = max(len(t) for t in d["topics"]) if d["topics"] else 0
    rows += [("", f"{t:<{width}}  {n:>9,}") for t, n in d["topics"].items()]
    rows.append(("metadata", ", ".join(d["metadata_keys"])))
    rows += [("attachment", f"{a['name']} ({a['media_type']}, {a['bytes']:,} bytes)") for a in d["attachments"]]
    return "\n".join(f"{k:<11} {v}".rstrip() for k, v in rows)


def export_csv(path, topic: str, out_stream) -> int:
    """Write the messages of ``topic`` in the log at ``path`` as CSV; returns the number of rows."""
    return write_csv(read_log(path, topics={topic}), topic, out_stream)
