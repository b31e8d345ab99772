"""Read an fggrl log robustly: a truncated or damaged file yields every message before the damage.

Records are read in file order with mcap's StreamReader, one well-framed record at a time. A cut
stops the reading at the record it falls in. A damaged record whose frame holds (a chunk failing
its CRC, a message that is not JSON, a record mcap cannot parse) is skipped and reading goes on
after it; each is described in ``recovered`` and listed in ``damage``, and with ``marks=True`` the
stream also yields an ``Undecodable`` in its place, so an audit knows where it was. Chunk,
attachment, data-section and summary CRCs are all checked. Files that cannot be read at all
(missing, empty, not a regular file, not MCAP, written by another program) raise LogError with a
one-line reason.

``read_log`` holds every message in memory; ``stream_log`` yields them one at a time, so that a
reader which keeps only what it needs (``fggrl check``, ``fggrl replay``) runs in memory that does not
grow with the log. The file itself is read through a small buffer, never whole.
"""

from __future__ import annotations

import json
import os
import stat
import struct
import zlib
from collections import deque
from dataclasses import dataclass, field
from io import BytesIO
from pathlib import Path
from typing import Collection, Iterable, Iterator, NamedTuple

from mcap.opcode import Opcode
from mcap.records import Attachment as _McapAttachment
from mcap.records import Channel, Chunk, DataEnd, Footer, Header, Message, Metadata, Schema, Statistics
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.stream_reader import StreamReader, get_chunk_data_stream
from mcap.writer import MCAP0_MAGIC

from fggrl.errors import Portable
from fggrl.log.errors import LogError, NotALogFile
from fggrl.log.topics import SCHEMAS
from fggrl.log.writer import MESSAGE_ENCODING, METADATA_NAME, PROFILE, SCHEMA_ENCODING

_OPCODES = {op.value: op.name for op in Opcode}
_MAX_CHUNK = 256 * 2**20  # a larger uncompressed size is damage, not data
_FOOTER = 9 + 20  # a footer record: opcode, length, summary start, summary offset start, summary CRC
_UNKNOWN = "\0unknown channel"  # _wanted's answer for a message on a channel the log never declared
_DAMAGE_SHOWN = 3  # damaged records described one by one in ``recovered``; the rest are counted


class Undecodable(NamedTuple):
    """In place of a message (``stream_log(..., marks=True)``): a record that is there but cannot be read."""

    topic: str | None  # None: a damaged chunk, whose messages (of any topic) are all lost
    pos: int  # the record's byte offset in the file
    reason: str


class Attachment(NamedTuple):
    name: str
    media_type: str
    data: bytes
    log_time_ns: int


@dataclass
class LogContents:
    """What a log holds. ``recovered`` says what was lost when ``complete`` is false.

    From ``read_log``, ``messages`` is a list. From ``stream_log`` it is a one-pass iterator, and
    ``complete`` and ``recovered`` are known once it is exhausted.
    """

    path: str
    size: int
    profile: str = ""
    library: str = ""
    metadata: dict[str, str] = field(default_factory=dict, repr=False)
    attachments: dict[str, Attachment] = field(default_factory=dict, repr=False)
    schemas: dict[str, dict] = field(default_factory=dict, repr=False)  # topic -> JSON Schema, as stored in the file
    messages: Iterable[tuple[str, int, dict]] = field(default_factory=list, repr=False)  # (topic, log_time_ns, message)
    complete: bool = False
    recovered: str | None = None
    closed: bool = False  # the file ends with its footer: the writer closed it
    damage: list[str] = field(default_factory=list, repr=False)  # records skipped as damaged
    cut_short: str | None = None  # why reading stopped early if not at the unfinished tail of an open log

    def of(self, topic: str) -> Iterator[dict]:
        """The messages of one topic, in file order."""
        return (m for t, _, m in self.messages if t == topic)


class _Stop(Portable, Exception):
    """Reading ends here: ``kind`` is "truncated" or "damaged"."""

    def __init__(self, kind: str, pos: int, reason: str):
        super().__init__(reason)
        self.kind, self.pos, self.reason = kind, pos, reason


def read_log(path, topics: Collection[str] | None = None, *, marks: bool = False) -> LogContents:
    """Read the log at ``path``; raise LogError if nothing of it can be read as an fggrl log.

    With ``topics``, ``messages`` holds only theirs: the others are framed and skipped, never decoded
    (``schemas`` still names every topic of the log)."""
    contents = stream_log(path, topics, marks=marks)
    contents.messages = list(contents.messages)
    return contents


def stream_log(path, topics: Collection[str] | None = None, *, marks: bool = False,
               upto: int | None = None) -> LogContents:
    """Like read_log, with ``messages`` an iterator that reads the file as it goes. ``marks``: an
    Undecodable takes the place of each damaged record in the stream. ``upto``: read no further than
    that byte (a second pass over a log still being written sees what the first saw)."""
    reader = _Reader(Path(path), None if topics is None else frozenset(topics), marks=marks, upto=upto)
    try:
        messages = reader.messages()
        head = deque()
        for m in messages:  # up to the fggrl metadata, which the writer puts before every message
            head.append(m)
            if reader.has_metadata:
                break
        if not reader.has_metadata:
            raise NotALogFile(f"{path} has the fggrl profile but no fggrl metadata record: not an fggrl log")
    except BaseException:
        reader.close()
        raise
    reader.out.messages = _chain(head, messages)
    return reader.out


def _chain(head: deque, rest: Iterator) -> Iterator:
    while head:
        yield head.popleft()
    yield from rest


def _open(path: Path, upto: int | None = None):
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        raise LogError(f"{path}: no such file") from None
    except OSError as e:
        raise LogError(f"cannot read {path}: {e.strerror or e}") from None
    if stat.S_ISDIR(mode):
        raise NotALogFile(f"{path} is a directory, not a log file")
    if not stat.S_ISREG(mode):  # a FIFO or a device would block the reading, or never end
        kind = "a FIFO" if stat.S_ISFIFO(mode) else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) \
            else "a socket" if stat.S_ISSOCK(mode) else "not a regular file"
        raise NotALogFile(f"{path} is {kind}, not a log file")
    try:
        f = open(path, "rb")
    except FileNotFoundError:
        raise LogError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise NotALogFile(f"{path} is a directory, not a log file") from None
    except OSError as e:
        raise LogError(f"cannot read {path}: {e.strerror or e}") from None
    try:
        size = os.fstat(f.fileno()).st_size
        if upto is not None:
            size = min(size, upto)
        start = f.read(len(MCAP0_MAGIC))
        f.seek(0)
    except OSError as e:
        f.close()
        raise LogError(f"cannot read {path}: {e.strerror or e}") from None
    problem = None
    if not start:
        problem = f"{path} is empty (0 bytes), not a log"
    elif len(start) < len(MCAP0_MAGIC) and MCAP0_MAGIC.startswith(start):
        problem = f"{path} is truncated at byte {len(start)}, inside the MCAP magic: nothing to recover"
    elif not start.startswith(MCAP0_MAGIC):
        problem = f"{path} is not an MCAP file (it does not start with the MCAP magic)"
    if problem:
        f.close()
        raise LogError(problem)
    return f, size


class _Reader:
    def __init__(self, path: Path, topics: frozenset[str] | None = None, *, marks: bool = False,
                 upto: int | None = None):
        self.path, self.topics, self.marks = path, topics, marks  # topics: those to decode (None: all)
        self.file, self.size = _open(path, upto)
        self.out = LogContents(str(path), self.size)
        self.out.closed = self._ends_with_footer()
        self.schema_records: dict[int, Schema] = {}
        self.channels: dict[int, str] = {}
        self.has_metadata = False
        self.data_end: int | None = None  # offset of the DataEnd record
        self.counted: int | None = None  # message count in the summary's statistics
        self.read_count = 0  # messages read (yielded, or skipped as not of ``topics``)
        self.notes: list[str] = []

    def close(self) -> None:
        self.file.close()

    def messages(self) -> Iterator[tuple[str, int, dict]]:
        """Every message up to the footer or the damage; then ``out.complete`` and ``out.recovered``."""
        try:
            yield from self._records()
        except _Stop as stop:
            self._stopped(stop)
        else:
            self.out.complete = not self.notes and not self.out.damage
        finally:
            self.close()
        if not self.has_metadata:
            raise NotALogFile(f"{self.path} has the fggrl profile but no fggrl metadata record: not an fggrl log")
        damage = self.out.damage
        if damage:
            more = f" and {len(damage) - _DAMAGE_SHOWN} more" if len(damage) > _DAMAGE_SHOWN else ""
            self.notes.insert(0, f"{len(damage)} damaged record{'s' if len(damage) > 1 else ''} skipped, reading "
                                 "went on after each "
                                 f"({'; '.join(damage[:_DAMAGE_SHOWN])}{more})")
        self.out.recovered = "; ".join(self.notes) or None

    def _records(self) -> Iterator[tuple[str, int, dict]]:
        buf = self.file
        records = StreamReader(buf, emit_chunks=True).records
        pos = len(MCAP0_MAGIC)
        while True:
            opcode, end = self._frame(pos)
            try:
                record, problem = next(records), None
            except Exception as e:  # the mcap parser on untrusted bytes: any failure is damage
                record, problem = None, f"the {_OPCODES[opcode]} record at {self._at(pos)} cannot be parsed ({e})"
            if problem is None and buf.tell() != end:
                problem = f"the {_OPCODES[opcode]} record at {self._at(pos)} overruns its length"
            if problem is not None:
                if pos == len(MCAP0_MAGIC) or not self.has_metadata or self.data_end is not None:
                    raise _Stop("damaged", pos, problem)
                yield from self._damaged(None, pos, problem)  # its frame holds: read on after it
                buf.seek(end)
                records = StreamReader(buf, skip_magic=True, emit_chunks=True).records
                pos = end
                continue
            if pos == len(MCAP0_MAGIC) and not isinstance(record, Header):
                raise _Stop("damaged", pos, "the file does not begin with an MCAP header")
            for message in self._take(record, pos, end):
                self.read_count += 1
                yield message
            if isinstance(record, Footer):
                self._check_footer(record, pos, end)
                return
            pos = end

    def _damaged(self, topic: str | None, pos: int, reason: str) -> list[tuple[str, int, Undecodable]]:
        """A record that is there but cannot be read: listed, and marked in the stream if asked."""
        self.out.damage.append(reason)
        return [(topic or "", 0, Undecodable(topic, pos, reason))] if self.marks else []

    def _ends_with_footer(self) -> bool:
        if self.size < len(MCAP0_MAGIC) * 2 + _FOOTER:
            return False
        try:
            tail = self._bytes(self.size - len(MCAP0_MAGIC) - _FOOTER, self.size)
        except _Stop:  # cut since it was opened: the reading will say so
            return False
        return tail[-len(MCAP0_MAGIC):] == MCAP0_MAGIC and struct.unpack_from("<BQ", tail) == (Opcode.FOOTER, 20)

    def _bytes(self, start: int, end: int) -> bytes:
        data = os.pread(self.file.fileno(), end - start, start)
        if len(data) < end - start:
            raise _Stop("truncated", start, f"the file ends at byte {start + len(data)} while it is read, where it "
                                            f"had {self.size} bytes (another program is cutting or rewriting it)")
        return data

    def _crc(self, start: int, end: int) -> int:
        crc = 0
        for at in range(start, end, 2**20):
            crc = zlib.crc32(self._bytes(at, min(end, at + 2**20)), crc)
        return crc

    # --- framing --------------------------------------------------------------------------------

    def _frame(self, pos: int) -> tuple[int, int]:
        """Opcode and end of the record at ``pos``, if it is whole; else why reading stops."""
        size = self.size
        if pos == size:
            raise _Stop("truncated", pos, f"it ends at byte {pos} without a footer: the writer never closed it "
                                          "(the run was killed, or is still running)")
        if pos + 9 > size:
            raise _Stop("truncated", pos, f"it ends inside the record header at {self._at(pos)}")
        opcode, length = struct.unpack("<BQ", self._bytes(pos, pos + 9))
        if opcode not in _OPCODES:
            raise _Stop("damaged", pos, f"the record at {self._at(pos)} has unknown type 0x{opcode:02x}")
        if length > size - pos - 9:
            raise _Stop("truncated", pos, f"the {_OPCODES[opcode]} record at {self._at(pos)} claims {length} bytes, "
                                          "past the end of the file (cut off mid-write, or a damaged length)")
        return opcode, pos + 9 + length

    def _stopped(self, stop: _Stop) -> None:
        n = self.read_count
        if not self.has_metadata:
            raise LogError(f"{self.path} is {stop.kind} before its fggrl metadata, nothing to recover: {stop.reason}")
        if self.data_end is None:
            self.notes.insert(0, f"recovered {n} messages from a {stop.kind} file: {stop.reason}")
            if stop.kind == "damaged" or self.out.closed:  # not the unfinished tail of a killed or running run
                self.out.cut_short = f"reading stopped at {self._at(stop.pos)}, before the end of a " \
                                     f"{'closed' if self.out.closed else 'damaged'} file: {stop.reason}"
        else:
            self.notes.append(f"all {n} messages read, but the summary after them is {stop.kind}: {stop.reason}")

    def _at(self, pos: int) -> str:
        return f"byte {pos} of {self.size}"

    # --- records --------------------------------------------------------------------------------

    def _take(self, record, pos: int, end: int) -> Iterator[tuple[str, int, dict]]:
        """The messages ``record`` holds (none, one, or a chunk's), after taking what else it carries."""
        if isinstance(record, Header):
            self.out.profile, self.out.library = record.profile, record.library
            if record.profile != PROFILE:
                raise NotALogFile(f"{self.path} is an MCAP file from another program (profile {record.profile!r}, "
                               f"library {record.library!r}), not an fggrl log")
        elif self.data_end is not None:
            if isinstance(record, Statistics):
                self.counted = record.message_count  # checked once the summary CRC is known good
        elif isinstance(record, Metadata):
            if record.name == METADATA_NAME:
                self.out.metadata.update(record.metadata)
                self.has_metadata = True
        elif isinstance(record, _McapAttachment):
            stored = struct.unpack("<I", self._bytes(end - 4, end))[0]
            if stored and stored != self._crc(pos + 9, end - 4):
                yield from self._damaged(None, pos, f"the attachment {record.name!r} at {self._at(pos)} fails its "
                                                    "CRC check")
            else:
                self.out.attachments[record.name] = Attachment(record.name, record.media_type, record.data,
                                                               record.log_time)
        elif isinstance(record, Chunk):
            yield from self._take_chunk(record, pos)
        elif isinstance(record, DataEnd):
            self.data_end = pos
            if record.data_section_crc and not self.out.damage and record.data_section_crc != self._crc(0, pos):
                yield from self._damaged(None, pos, "the data-section CRC does not match: a byte outside the chunk "
                                                    "contents (header, metadata or a chunk's time range) is "
                                                    "damaged, so the metadata may be wrong")
        else:
            yield from self._take_data(record, pos)

    def _take_chunk(self, chunk: Chunk, pos: int) -> Iterator[tuple[str, int, dict]]:
        """A chunk's messages. Its records are framed here (struct, not mcap's record classes: reading
        is most of what check and replay spend); schemas and channels are rare and go through mcap."""
        where = f"the CHUNK record at {self._at(pos)}"
        if chunk.uncompressed_size > _MAX_CHUNK:
            yield from self._damaged(None, pos, f"{where} claims an impossible size (its messages are lost)")
            return
        try:
            if chunk.compression == "zstd":
                data = zstandard.decompress(chunk.data, chunk.uncompressed_size)
            elif chunk.compression == "":
                data = chunk.data
            else:  # fggrl writes zstd; mcap knows the other compressions
                stream, _ = get_chunk_data_stream(chunk)
                data = stream.read(chunk.uncompressed_size) if chunk.uncompressed_size else b""
        except Exception as e:  # decompression of untrusted bytes
            yield from self._damaged(None, pos, f"{where} cannot be unpacked ({e}; its messages are lost)")
            return
        if chunk.uncompressed_crc and zlib.crc32(data) != chunk.uncompressed_crc:
            yield from self._damaged(None, pos, f"{where} fails its CRC check (its messages are lost)")
            return
        at, size = 0, len(data)
        while at < size:
            if at + 9 > size:
                yield from self._damaged(None, pos, f"{where} ends inside a record (the rest of it is lost)")
                return
            opcode, length = struct.unpack_from("<BQ", data, at)
            start, end = at + 9, at + 9 + length
            if end > size or (opcode == Opcode.MESSAGE and length < 22):
                yield from self._damaged(None, pos, f"{where} holds a record that overruns it (the rest of it is "
                                                    "lost)")
                return
            if opcode == Opcode.MESSAGE:
                channel_id, _, log_time, _ = struct.unpack_from("<HIQQ", data, start)
                topic = self._wanted(channel_id)
                if topic is _UNKNOWN:
                    yield from self._damaged(None, pos, f"a message in {where} is on unknown channel {channel_id}")
                elif topic is not None:
                    m = self._message(topic, log_time, data[start + 22:end])
                    if m is None:
                        yield from self._damaged(topic, pos, f"a {topic} message in {where} is not a JSON object")
                    else:
                        yield m
            elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
                kind = Schema if opcode == Opcode.SCHEMA else Channel
                try:
                    record = kind.read(ReadDataStream(BytesIO(data[start:end])))
                except Exception as e:  # parsing untrusted bytes
                    yield from self._damaged(None, pos, f"{where} holds a {kind.__name__} that cannot be parsed "
                                                        f"({e})")
                else:
                    yield from self._take_data(record, pos)
            at = end

    def _take_data(self, record, pos: int) -> Iterator[tuple[str, int, dict]]:
        """A schema, channel or message outside a chunk; other records carry nothing we need."""
        if isinstance(record, Schema):
            self.schema_records[record.id] = record
        elif isinstance(record, Channel):
            self.channels[record.id] = record.topic
            self.out.schemas[record.topic] = self._channel_schema(record)
        elif isinstance(record, Message):
            topic = self._wanted(record.channel_id)
            if topic is _UNKNOWN:
                yield from self._damaged(None, pos, f"a message at {self._at(pos)} is on unknown channel "
                                                    f"{record.channel_id}")
            elif topic is not None:
                m = self._message(topic, record.log_time, record.data)
                if m is None:
                    yield from self._damaged(topic, pos, f"a {topic} message at {self._at(pos)} is not a JSON object")
                else:
                    yield m

    def _wanted(self, channel_id: int) -> str | None:
        """The topic of a message on ``channel_id`` when it is to be decoded, else None (counted as read);
        _UNKNOWN for a message on no known channel (damage)."""
        topic = self.channels.get(channel_id)
        if topic is None:
            return _UNKNOWN
        if self.topics is None or topic in self.topics:
            return topic
        self.read_count += 1
        return None

    @staticmethod
    def _message(topic: str, log_time: int, data: bytes) -> tuple[str, int, dict] | None:
        """The decoded message, or None if its bytes are not a JSON object."""
        try:
            message = json.loads(data)
        except (ValueError, RecursionError):
            return None
        return (topic, log_time, message) if isinstance(message, dict) else None

    def _channel_schema(self, channel: Channel) -> dict:
        def foreign(why: str) -> LogError:
            return NotALogFile(f"{self.path} is not an fggrl log: channel {channel.topic} {why}")

        if channel.message_encoding != MESSAGE_ENCODING:
            raise foreign(f"has message encoding {channel.message_encoding!r} (fggrl writes {MESSAGE_ENCODING})")
        schema = self.schema_records.get(channel.schema_id)
        if schema is None or schema.encoding != SCHEMA_ENCODING:
            raise foreign(f"has no {SCHEMA_ENCODING} schema")
        known = SCHEMAS.get(channel.topic)
        if known is not None and schema.name != known["title"]:
            raise foreign(f"has schema {schema.name!r}, where fggrl's is {known['title']!r}")
        try:
            parsed = json.loads(schema.data)
        except ValueError:
            raise foreign(f"has a schema {schema.name!r} that is not JSON") from None
        return parsed if isinstance(parsed, dict) else {}

    def _check_footer(self, footer: Footer, pos: int, end: int) -> None:
        if self.data_end is None:
            raise _Stop("damaged", pos, f"a footer at {self._at(pos)} comes before the end of the data section")
        n = self.read_count
        start = footer.summary_start or pos
        if footer.summary_crc and footer.summary_crc != self._crc(start, end - 4):
            self.notes.append(f"all {n} messages read, but the summary fails its CRC check "
                              f"(a byte from {start} to {end} is damaged)")
        elif self.counted is not None and self.counted != n:
            self.notes.append(f"the file's statistics count {self.counted} messages but {n} were read")
        tail = self._bytes(end, min(self.size, end + 64))
        if tail != MCAP0_MAGIC:
            problem = "without its closing magic" if len(tail) <= len(MCAP0_MAGIC) else \
                f"with {self.size - end - len(MCAP0_MAGIC)} unexpected bytes after the footer"
            self.notes.append(f"all {n} messages read, but the file ends {problem}")
