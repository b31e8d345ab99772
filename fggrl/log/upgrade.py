"""Log formats: refuse a log of an older format (``check``, ``replay``), and rewrite one into the current
format (``fggrl log upgrade IN OUT``).

What changed in each format is ``fggrl.log.topics.OLD_FORMATS`` (docs/log-topics.md). An upgrade keeps
every fggrl event (optional values that were ``null`` are left out), the metadata (``upgraded_from``
added) and the attachments, and draws the 3D scene again from the events, as ``fggrl run`` draws it now
(seek-safe, REP 103 axes), when the original had one; the scene's kinematics are those of the shipped
hardware spec, since a log does not store one. A run's end event is sealed again over the rewritten step
records when its seal held the original ones; a seal that did not hold is kept, so that ``check`` still
fails a log that was tampered with before it was upgraded. A log cut (or damaged) before its end gets a
``fault`` end event saying so, after the events it held. OUT is written to a temporary file beside it
and renamed into place; it is never IN, also through a link.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from fggrl.log.errors import LogError
from fggrl.log.topics import LOG_FORMAT, OLD_FORMATS, RUN, STEP, VIEW

LEGACY_FORMAT = "1"  # what a log without the log_format key is: it was written before the key existed


class LogFormatError(LogError):
    """A log of a format this fggrl does not read, or cannot upgrade: a user input error."""


def log_format(metadata: dict[str, str]) -> str:
    """The format of a log, from its fggrl metadata."""
    return metadata.get("log_format", LEGACY_FORMAT)


def require_current(contents) -> None:
    """Raise LogFormatError, in one line naming the format, unless ``contents`` is of the current format."""
    found = log_format(contents.metadata)
    if found == LOG_FORMAT:
        return
    if found in OLD_FORMATS:
        raise LogFormatError(f"{contents.path} is a format-{found} log; this fggrl reads format {LOG_FORMAT}: "
                             f"rewrite it with `fggrl log upgrade {contents.path} NEW.mcap`")
    raise LogFormatError(f"{contents.path} is a format-{found!r} log, which this fggrl does not know (it reads "
                         f"format {LOG_FORMAT}; a newer fggrl wrote it?)")


@dataclass
class Upgraded:
    path: Path
    from_format: str
    messages: int  # fggrl events written
    scene: int  # scene messages drawn again
    resealed: bool  # the end event was sealed again (its seal held the original steps)
    recovered: str | None  # what was lost, when the original was damaged or cut


def upgrade(src, dst) -> Upgraded:
    """Rewrite the log ``src`` into the current format at ``dst``."""
    from fggrl.log.reader import stream_log

    src, dst = Path(src), Path(dst)
    _refuse_same(src, dst)
    try:
        survey = stream_log(src, topics=())  # the channels and completeness, nothing decoded
        for _ in survey.messages:
            pass
    except LogFormatError:
        raise
    except LogError as e:  # missing, not MCAP, another program's, no fggrl metadata: the user's input
        raise LogFormatError(f"cannot upgrade: {e}") from None
    found = log_format(survey.metadata)
    if found == LOG_FORMAT:
        raise LogFormatError(f"{src} is already a format-{LOG_FORMAT} log: nothing to upgrade")
    if found not in OLD_FORMATS:
        raise LogFormatError(f"{src} is a format-{found!r} log, which this fggrl cannot upgrade")
    had_scene = any(t in survey.schemas for t in VIEW)
    tmp = dst.with_name(f".{dst.name}.{os.getpid()}.upgrade")
    try:
        result = _rewrite(stream_log(src), tmp, found, had_scene)
        os.replace(tmp, dst)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    result.path = dst
    return result


def _refuse_same(src: Path, dst: Path) -> None:
    same = src.resolve() == dst.resolve()
    try:
        same = same or os.path.samefile(src, dst)
    except OSError:  # dst (or src) does not exist: not the same file
        pass
    if same:
        raise LogFormatError(f"{dst} is the log being upgraded ({src}): give another file to write")


def _rewrite(log, path: Path, found: str, had_scene: bool) -> Upgraded:
    from fggrl.log.seal import Seal, step_text
    from fggrl.log.topics import as_logged
    from fggrl.log.writer import LogWriter
    from fggrl.runtime.recorder import RUN_CHUNK_SIZE

    old = dict(log.metadata)
    meta = {k: v for k, v in old.items() if k not in ("fggrl_version", "log_format")}
    meta["upgraded_from"] = f"format {found}, fggrl {old.get('fggrl_version', '?')}"
    scene = _scene_of(log) if had_scene else None
    seal = Seal()  # of the original step records, as they were written
    written = drawn = 0
    last = None  # the last event written: (topic, ns, message)
    resealed = False
    with LogWriter(path, metadata=meta, chunk_size=RUN_CHUNK_SIZE) as w:
        for a in log.attachments.values():
            w.attach(a.name, a.data, a.media_type)
        for topic, ns, m in log.messages:
            if topic in VIEW:
                continue
            if topic == STEP:
                seal.add(step_text(m))
            elif topic == RUN and m.get("event") != "start" and (m.get("steps"), m.get("digest")) == (
                    seal.steps, seal.digest):
                m = {k: v for k, v in m.items() if k not in ("steps", "digest")}  # the writer seals it again
                resealed = True
            elif topic == RUN and m.get("event") == "start":
                m = {k: v for k, v in m.items() if k not in ("steps", "digest")}
            drawing = scene(topic, m, ns) if scene is not None else []
            closing = topic == RUN and m.get("event") != "start"  # a run's end is its log's last event
            for view_topic, view_message in drawing if closing else ():
                w.write(view_topic, view_message, ns)
            w.write(topic, as_logged(topic, m), ns)
            for view_topic, view_message in () if closing else drawing:
                w.write(view_topic, view_message, ns)
            written += 1
            drawn += len(drawing)
            last = (topic, ns, m)
        if log.recovered and not (last and last[0] == RUN and last[2].get("event") != "start"):
            # the original was cut (or damaged) before its end: say so where check and replay look, sealed
            # over the steps it held (the scene is not drawn after a run's end)
            w.write(RUN, {"event": "fault", "detail": f"fggrl log upgrade: the original log ends early: "
                                                      f"{log.recovered}"}, last[1] + 1 if last else 0)
            resealed = True
    return Upgraded(path, found, written, drawn, resealed, log.recovered)


def _scene_of(log):
    """The SceneBuilder ``fggrl run`` would have drawn the log with (shipped hardware spec)."""
    from fggrl.episode import setup_of
    from fggrl.view import scene_builder

    realtime = log.metadata.get("clock") == "wall"
    return scene_builder(setup_of(log), simulated=not realtime, every_phase=realtime)
