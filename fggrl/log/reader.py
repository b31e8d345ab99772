"""Read an fggrl log robustly: a truncated or damaged file yields every message before the damage.

Records are read in file order with mcap's StreamReader, one well-framed record at a time, so a
cut or a flipped byte stops the reading at that record and is described in ``recovered``. Chunk,
attachment, data-section and summary CRCs are all checked. Files that cannot be read at all
(missing, empty, not MCAP, written by another program) raise LogError with a one-line reason.
"""

from __future__ import annotations

import json
import struct
import zlib
from dataclasses import dataclass, field
from io import BytesIO
from pathlib import Path
from typing import Iterator, NamedTuple

from mcap.opcode import Opcode
from mcap.records import Attachment as _McapAttachment
from mcap.records import Channel, Chunk, DataEnd, Footer, Header, Message, Metadata, Schema, Statistics
from mcap.stream_reader import CRCValidationError, StreamReader, breakup_chunk
from mcap.writer import MCAP0_MAGIC

from fggrl.log.errors import LogError
from fggrl.log.topics import SCHEMAS
from fggrl.log.writer import MESSAGE_ENCODING, METADATA_NAME, PROFILE, SCHEMA_ENCODING

_OPCODES = {op.value: op.name for op in Opcode}
_MAX_CHUNK = 256 * 2**20  # a larger uncompressed size is damage, not data


class Attachment(NamedTuple):
    name: str
    media_type: str
    data: bytes
    log_time_ns: int


@dataclass
class LogContents:
    """What a log holds. ``recovered`` says what was lost when ``complete`` is false."""

    path: str
    size: int
    profile: str = ""
    library: str = ""
    metadata: dict[str, str] = field(default_factory=dict)
    attachments: dict[str, Attachment] = field(default_factory=dict)
    schemas: dict[str, dict] = field(default_factory=dict)  # topic -> JSON Schema, as stored in the file
    messages: list[tuple[str, int, dict]] = field(default_factory=list)  # (topic, log_time_ns, message)
    complete: bool = False
    recovered: str | None = None

    def of(self, topic: str) -> Iterator[dict]:
        """The messages of one topic, in file order."""
        return (m for t, _, m in self.messages if t == topic)


class _Stop(Exception):
    """Reading ends here: ``kind`` is "truncated" or "damaged"."""

    def __init__(self, kind: str, pos: int, reason: str):
        super().__init__(reason)
        self.kind, self.pos, self.reason = kind, pos, reason


def read_log(path) -> LogContents:
    """Read the log at ``path``; raise LogError if nothing of it can be read as an fggrl log."""
    return _Reader(Path(path)).read()


def _load(path: Path) -> bytes:
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise LogError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise LogError(f"{path} is a directory, not a log file") from None
    except OSError as e:
        raise LogError(f"cannot read {path}: {e.strerror or e}") from None
    if not data:
        raise LogError(f"{path} is empty (0 bytes), not a log")
    if len(data) < len(MCAP0_MAGIC) and MCAP0_MAGIC.startswith(data):
        raise LogError(f"{path} is truncated at byte {len(data)}, inside the MCAP magic: nothing to recover")
    if not data.startswith(MCAP0_MAGIC):
        raise LogError(f"{path} is not an MCAP file (it does not start with the MCAP magic)")
    return data


class _Reader:
    def __init__(self, path: Path):
        self.path = path
        self.data = _load(path)
        self.out = LogContents(str(path), len(self.data))
        self.schema_records: dict[int, Schema] = {}
        self.channels: dict[int, str] = {}
        self.has_metadata = False
        self.data_end: int | None = None  # offset of the DataEnd record
        self.counted: int | None = None  # message count in the summary's statistics
        self.notes: list[str] = []

    def read(self) -> LogContents:
        buf = BytesIO(self.data)
        records = StreamReader(buf, emit_chunks=True).records
        pos = len(MCAP0_MAGIC)
        try:
            while True:
                opcode, end = self._frame(pos)
                try:
                    record = next(records)
                except Exception as e:  # the mcap parser on untrusted bytes: any failure is damage
                    raise _Stop("damaged", pos, f"the {_OPCODES[opcode]} record at {self._at(pos)} "
                                                f"cannot be parsed ({e})")
                if buf.tell() != end:
                    raise _Stop("damaged", pos, f"the {_OPCODES[opcode]} record at {self._at(pos)} "
                                                "overruns its length")
                if pos == len(MCAP0_MAGIC) and not isinstance(record, Header):
                    raise _Stop("damaged", pos, "the file does not begin with an MCAP header")
                self._take(record, pos, end)
                if isinstance(record, Footer):
                    self._check_footer(record, pos, end)
                    break
                pos = end
        except _Stop as stop:
            self._stopped(stop)
        else:
            self.out.complete = not self.notes
        if not self.has_metadata:
            raise LogError(f"{self.path} has the fggrl profile but no fggrl metadata record: not an fggrl log")
        self.out.recovered = "; ".join(self.notes) or None
        return self.out

    # --- framing --------------------------------------------------------------------------------

    def _frame(self, pos: int) -> tuple[int, int]:
        """Opcode and end of the record at ``pos``, if it is whole; else why reading stops."""
        size = len(self.data)
        if pos == size:
            raise _Stop("truncated", pos, f"it ends at byte {pos} without a footer: the writer never closed it "
                                          "(the run was killed, or is still running)")
        if pos + 9 > size:
            raise _Stop("truncated", pos, f"it ends inside the record header at {self._at(pos)}")
        opcode, length = struct.unpack_from("<BQ", self.data, pos)
        if opcode not in _OPCODES:
            raise _Stop("damaged", pos, f"the record at {self._at(pos)} has unknown type 0x{opcode:02x}")
        if length > size - pos - 9:
            raise _Stop("truncated", pos, f"the {_OPCODES[opcode]} record at {self._at(pos)} claims {length} bytes, "
                                          "past the end of the file (cut off mid-write, or a damaged length)")
        return opcode, pos + 9 + length

    def _stopped(self, stop: _Stop) -> None:
        n = len(self.out.messages)
        if not self.has_metadata:
            raise LogError(f"{self.path} is {stop.kind} before its fggrl metadata, nothing to recover: {stop.reason}")
        if self.data_end is None:
            self.notes.insert(0, f"recovered {n} messages from a {stop.kind} file: {stop.reason}")
        else:
            self.notes.append(f"all {n} messages read, but the summary after them is {stop.kind}: {stop.reason}")

    def _at(self, pos: int) -> str:
        return f"byte {pos} of {len(self.data)}"

    # --- records --------------------------------------------------------------------------------

    def _take(self, record, pos: int, end: int) -> None:
        if isinstance(record, Header):
            self.out.profile, self.out.library = record.profile, record.library
            if record.profile != PROFILE:
                raise LogError(f"{self.path} is an MCAP file from another program (profile {record.profile!r}, "
                               f"library {record.library!r}), not an fggrl log")
        elif self.data_end is not None:
            if isinstance(record, Statistics):
                self.counted = record.message_count  # checked once the summary CRC is known good
        elif isinstance(record, Metadata):
            if record.name == METADATA_NAME:
                self.out.metadata.update(record.metadata)
                self.has_metadata = True
        elif isinstance(record, _McapAttachment):
            stored = struct.unpack_from("<I", self.data, end - 4)[0]
            if stored and stored != zlib.crc32(self.data[pos + 9:end - 4]):
                raise _Stop("damaged", pos, f"the attachment {record.name!r} at {self._at(pos)} fails its CRC check")
            self.out.attachments[record.name] = Attachment(record.name, record.media_type, record.data,
                                                           record.log_time)
        elif isinstance(record, Chunk):
            for inner in self._unchunk(record, pos):
                self._take_data(inner, pos)
        elif isinstance(record, DataEnd):
            self.data_end = pos
            if record.data_section_crc and record.data_section_crc != zlib.crc32(self.data[:pos]):
                self.notes.append(f"all {len(self.out.messages)} messages read, but the data-section CRC does not "
                                  "match: a byte outside the chunk contents (header, metadata or a chunk's time "
                                  "range) is damaged, so the metadata may be wrong")
        else:
            self._take_data(record, pos)

    def _unchunk(self, chunk: Chunk, pos: int) -> list:
        if chunk.uncompressed_size > _MAX_CHUNK:
            raise _Stop("damaged", pos, f"the CHUNK record at {self._at(pos)} claims an impossible size")
        try:
            return breakup_chunk(chunk, validate_crc=True)
        except CRCValidationError:
            raise _Stop("damaged", pos, f"the CHUNK record at {self._at(pos)} fails its CRC check") from None
        except Exception as e:  # decompression or parsing of untrusted bytes
            raise _Stop("damaged", pos, f"the CHUNK record at {self._at(pos)} cannot be unpacked ({e})") from None

    def _take_data(self, record, pos: int) -> None:
        """A schema, channel or message (in a chunk or not); other records carry nothing we need."""
        if isinstance(record, Schema):
            self.schema_records[record.id] = record
        elif isinstance(record, Channel):
            self.channels[record.id] = record.topic
            self.out.schemas[record.topic] = self._channel_schema(record)
        elif isinstance(record, Message):
            topic = self.channels.get(record.channel_id)
            if topic is None:
                raise _Stop("damaged", pos, f"a message at {self._at(pos)} is on unknown channel {record.channel_id}")
            try:
                message = json.loads(record.data)
            except ValueError:
                message = None
            if not isinstance(message, dict):
                raise _Stop("damaged", pos, f"a {topic} message at {self._at(pos)} is not a JSON object")
            self.out.messages.append((topic, record.log_time, message))

    def _channel_schema(self, channel: Channel) -> dict:
        def foreign(why: str) -> LogError:
            return LogError(f"{self.path} is not an fggrl log: channel {channel.topic} {why}")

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
        n = len(self.out.messages)
        start = footer.summary_start or pos
        if footer.summary_crc and footer.summary_crc != zlib.crc32(self.data[start:end - 4]):
            self.notes.append(f"all {n} messages read, but the summary fails its CRC check "
                              f"(a byte from {start} to {end} is damaged)")
        elif self.counted is not None and self.counted != n:
            self.notes.append(f"the file's statistics count {self.counted} messages but {n} were read")
        tail = self.data[end:]
        if tail != MCAP0_MAGIC:
            problem = "without its closing magic" if len(tail) <= len(MCAP0_MAGIC) else \
                f"with {len(tail) - len(MCAP0_MAGIC)} unexpected bytes after the footer"
            self.notes.append(f"all {len(self.out.messages)} messages read, but the file ends {problem}")
