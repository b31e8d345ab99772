"""Write a run's events to an MCAP file that survives the run dying.

Messages are compact JSON on channels with JSON Schema schemas (fggrl.log.topics). They go into
small zstd chunks; a background thread closes the current chunk and flushes the file (no fsync)
every ``flush_interval`` seconds while there is something new, so a run killed by SIGKILL leaves a
readable file holding every event older than about ``flush_interval``. ``close()`` (or leaving the
``with`` block, or interpreter exit) writes the summary and footer that make the file complete.
Leaving the ``with`` block on an exception also logs a /fggrl/run "interrupted" or "fault" event,
unless the caller logged the run's end already. Every /fggrl/run event gets its ``steps`` and ``digest``
here, unless the caller gave them: none on a start, the seal (fggrl.log.seal) of the /fggrl/step records
written so far on an end, interrupted or fault event. An optional field whose value is None is left out
(fggrl.log.topics.as_logged): a log holds no null.

The file has the mcap library's default indexes (a message index in every chunk, and the summary:
schemas, channels, chunk, attachment and metadata indexes, statistics), which Foxglove's file sources
need, and CRCs of every chunk and of the data section.
"""

from __future__ import annotations

import atexit
import json
import os
import threading
import time
from pathlib import Path

from mcap.writer import LIBRARY_IDENTIFIER, CompressionType, Writer

from fggrl import __version__
from fggrl.log.errors import LogError
from fggrl.log.seal import Seal
from fggrl.log.topics import LOG_FORMAT, OPTIONAL, RUN, SCHEMAS, STEP, as_logged
from fggrl.log.validate import problems

PROFILE = "fggrl"
METADATA_NAME = "fggrl"
MESSAGE_ENCODING = "json"
SCHEMA_ENCODING = "jsonschema"
FLUSH_INTERVAL = 0.5  # s: the most a killed run loses
CHUNK_SIZE = 64 * 1024  # bytes of uncompressed messages per chunk, at most (plus one message)


def _plain(value):
    """numpy scalars and arrays (the model's tables hold them) as plain JSON values."""
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


# json.dumps(message, separators=(",", ":"), sort_keys=False), without building an encoder per call
_encode = json.JSONEncoder(separators=(",", ":"), sort_keys=False, default=_plain).encode


class Encoded(str):
    """A message already encoded as a JSON object, written as it is (the 3D scene builds its messages so)."""
_open_writers: set[LogWriter] = set()


class LogWriter:
    """An MCAP log being written. Thread-safe; use as a context manager."""

    def __init__(self, path, *, metadata: dict[str, str], profile: str = PROFILE, overwrite: bool = False,
                 chunk_size: int = CHUNK_SIZE, flush_interval: float = FLUSH_INTERVAL, validate: bool = False):
        bad = [k for k, v in metadata.items() if not (isinstance(k, str) and isinstance(v, str))]
        if bad:
            raise TypeError(f"log metadata must map str to str; bad entries: {bad}")
        self.path = Path(path)
        try:
            self._file = open(self.path, "wb" if overwrite else "xb")
        except OSError as e:
            raise LogError(f"cannot create log {self.path}: {e.strerror or e}") from None
        self._validate = validate
        self._lock = threading.Lock()
        self._channels: dict[str, int] = {}
        self._schemas: dict[str, dict] = {}
        self._attachments: set[str] = set()
        self._seq = 0
        self._dirty = False
        self._closed = False
        self._ended = False  # the caller logged the run's end (a /fggrl/run event other than start)
        self._seal = Seal()  # of the /fggrl/step records written
        self._error: str | None = None
        self._pid = os.getpid()
        self._mcap = Writer(self._file, chunk_size=chunk_size, compression=CompressionType.ZSTD,
                            enable_data_crcs=True)  # the library's default indexes: IndexType.ALL
        meta = {"fggrl_version": __version__, "log_format": LOG_FORMAT, **metadata}
        try:
            self._guard(lambda: (self._mcap.start(profile, f"fggrl/{__version__} {LIBRARY_IDENTIFIER}"),
                                 self._mcap.add_metadata(METADATA_NAME, meta), self._mcap.flush()))
        except LogError:
            self._file.close()
            raise
        self._stop = threading.Event()
        self._flusher = threading.Thread(target=self._flush_loop, args=(flush_interval,),
                                         name=f"fggrl-log-flush {self.path.name}", daemon=True)
        self._flusher.start()
        _open_writers.add(self)

    # --- writing -------------------------------------------------------------------------------

    def register(self, topic: str, schema: dict) -> None:
        """Declare ``topic`` with a JSON Schema whose ``title`` names it; topics.SCHEMAS need not be."""
        if topic in SCHEMAS and schema != SCHEMAS[topic]:
            raise LogError(f"topic {topic} is defined in fggrl.log.topics; its schema cannot be replaced")
        if not isinstance(schema.get("title"), str) or not schema["title"]:
            raise LogError(f"schema for topic {topic} has no title (the schema's name)")
        with self._lock:
            if topic in self._schemas:
                if self._schemas[topic] != schema:
                    raise LogError(f"topic {topic} is already registered with another schema")
                return
            self._check_open()
            data = json.dumps(schema, separators=(",", ":")).encode()

            def add():
                sid = self._mcap.register_schema(schema["title"], SCHEMA_ENCODING, data)
                self._channels[topic] = self._mcap.register_channel(topic, MESSAGE_ENCODING, sid)

            self._guard(add)
            self._schemas[topic] = schema

    def write(self, topic: str, message: dict, log_time_ns: int | None = None) -> None:
        """Log ``message`` on ``topic`` at ``log_time_ns`` (default: now, ns since the Unix epoch)."""
        channel = self._channels.get(topic)
        if channel is None:
            if topic not in SCHEMAS:
                raise LogError(f"unknown log topic {topic}: register it with a schema first")
            self.register(topic, SCHEMAS[topic])
            channel = self._channels[topic]
        encoded = isinstance(message, Encoded)
        if not (encoded or isinstance(message, dict)):
            raise LogError(f"bad {topic} message: a message is a dict, not {type(message).__name__}")
        if topic == RUN:
            message = self._sealed(message)
        if not encoded and topic in OPTIONAL:
            message = as_logged(topic, message)
        if self._validate:
            found = problems(self._schemas[topic], json.loads(message) if encoded else message)
            if found:
                raise LogError(f"bad {topic} message: {found[0]}")
        try:
            data = (message if encoded else _encode(message)).encode()
        except (TypeError, ValueError) as e:
            raise LogError(f"bad {topic} message: {e}") from None
        t = time.time_ns() if log_time_ns is None else log_time_ns
        if not (isinstance(t, int) and 0 <= t < 2**64):  # mcap would fail half-way through the record
            raise LogError(f"bad log time for {topic}: {t!r} (expected ns since the epoch, an int >= 0)")
        with self._lock:
            if self._closed or self._error is not None:
                self._check_open()
            try:
                self._mcap.add_message(channel, t, data, t, self._seq)
            except OSError as e:
                self._failed(e)
            if topic == STEP:
                self._seal.add(data)
            self._seq = (self._seq + 1) & 0xFFFFFFFF
            self._dirty = True
        if topic == RUN and message.get("event") != "start":
            self._ended = True

    def attach(self, name: str, data: bytes, media_type: str) -> None:
        """Store a file (a spec, a machine definition) in the log under ``name``."""
        with self._lock:
            self._check_open()
            if name in self._attachments:
                raise LogError(f"log {self.path} already has an attachment named {name!r}")
            now = time.time_ns()
            self._guard(lambda: self._mcap.add_attachment(now, now, name, media_type, bytes(data)))
            self._attachments.add(name)
            self._dirty = True

    def flush(self) -> None:
        """Close the current chunk and hand everything to the OS (no fsync)."""
        with self._lock:
            self._check_open()
            self._guard(self._mcap.flush)
            self._dirty = False

    # --- closing -------------------------------------------------------------------------------

    def close(self) -> None:
        """Write the summary and footer and close the file; a second call does nothing."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
        _open_writers.discard(self)
        self._stop.set()
        if self._flusher is not threading.current_thread():
            self._flusher.join()
        try:
            if self._error is None:
                self._guard(self._mcap.finish)
        finally:
            self._file.close()

    def __enter__(self) -> LogWriter:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        try:
            clean_exit = isinstance(exc, SystemExit) and exc.code in (0, None)
            if exc is not None and not clean_exit and not self._ended and not self._closed and self._error is None:
                event = "interrupted" if isinstance(exc, (KeyboardInterrupt, SystemExit)) else "fault"
                detail = f"{type(exc).__name__}: {exc}".splitlines()[0] if str(exc) else type(exc).__name__
                self.write(RUN, {"event": event, "detail": detail})
        finally:
            self.close()

    # --- internals -----------------------------------------------------------------------------

    def _sealed(self, message: dict) -> dict:
        closing = message.get("event") != "start"
        with self._lock:
            seal = {"steps": self._seal.steps if closing else None, "digest": self._seal.digest if closing else None}
        return {**message, **{k: v for k, v in seal.items() if k not in message}}

    def _check_open(self) -> None:
        if self._closed:
            raise LogError(f"log {self.path} is closed")
        if self._error is not None:
            raise LogError(self._error)

    def _guard(self, action):
        """Run an mcap call; an OS error (disk full...) becomes a LogError, and later calls fail too."""
        try:
            return action()
        except OSError as e:
            self._failed(e)

    def _failed(self, e: OSError):
        self._error = f"cannot write log {self.path}: {e.strerror or e}"
        raise LogError(self._error) from None

    def _flush_loop(self, interval: float) -> None:
        while not self._stop.wait(interval):
            with self._lock:
                if self._dirty and not self._closed and self._error is None:
                    try:
                        self._guard(self._mcap.flush)
                    except LogError:
                        return  # reported by the next write or close
                    self._dirty = False


@atexit.register
def _close_open_writers() -> None:
    """Interpreter exit: finish logs still open (not in forked children, which do not own them)."""
    for w in list(_open_writers):
        if w._pid == os.getpid():
            try:
                w.close()
            except LogError:
                pass
