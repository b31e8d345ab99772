"""The Lynxmotion SSC-32 / SSC-32U serial protocol: encoders, reply parsers, a command parser (no I/O).

Host to board, each command ended by a carriage return:
  ``#<ch>P<pulse>[S<speed>]...[T<ms>]``  group move: every listed servo arrives together after T ms
  ``#<ch>P0``                           stop sending pulses on a channel (the servo goes limp)
  ``Q``                                 move status: ``.`` done, ``+`` still moving (no CR)
  ``A B C D``                           digital inputs: one ``0``/``1`` per input (no CR); AL..DL latched
  ``QP<ch>``                            pulse of a channel / 10 as one byte
  ``VER``                               firmware version, e.g. ``SSC32-V2.50USB`` then CR
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Iterable, Mapping

from fggrl.errors import Verdict

CR = b"\r"
PULSE_RANGE_US = (500, 2500)
CHANNELS = range(32)
MAX_TIME_MS = 65535
INPUTS = tuple("ABCDEF") + tuple(c + "L" for c in "ABCDEF")  # digital reads; E, F on the SSC-32U only
VERSION = b"VER\r"
STATUS = b"Q\r"
DONE, MOVING = b".", b"+"


class ProtocolError(Verdict):
    """A command that would be malformed or out of limits, or a reply that is not what the board sends."""


# ----- host side: encoders ---------------------------------------------------------------------

def _check_channel(ch) -> int:
    if isinstance(ch, bool) or not isinstance(ch, int) or ch not in CHANNELS:
        raise ProtocolError(f"servo channel {ch!r} is not one of 0..31")
    return ch


def group_move(pulses: Mapping[int, int], time_ms: int | None = None,
               limits: Mapping[int, tuple[int, int]] | None = None) -> bytes:
    """``#<ch>P<pulse>...T<ms>\\r``; every pulse checked against ``limits`` (channel -> (min, max) µs)."""
    if not pulses:
        raise ProtocolError("a group move needs at least one servo")
    parts = []
    for ch in sorted(pulses):
        _check_channel(ch)
        p = pulses[ch]
        if isinstance(p, bool) or not isinstance(p, int):
            raise ProtocolError(f"channel {ch}: pulse {p!r} is not a whole number of microseconds")
        lo, hi = limits[ch] if limits is not None and ch in limits else PULSE_RANGE_US
        if limits is not None and ch not in limits:
            raise ProtocolError(f"channel {ch} has no pulse limits in the hardware spec")
        if not (max(lo, PULSE_RANGE_US[0]) <= p <= min(hi, PULSE_RANGE_US[1])):
            raise ProtocolError(f"channel {ch}: pulse {p} us outside its limits {lo}..{hi} us")
        parts.append(f"#{ch}P{p}")
    if time_ms is not None:
        if isinstance(time_ms, bool) or not isinstance(time_ms, int) or not 0 <= time_ms <= MAX_TIME_MS:
            raise ProtocolError(f"move time {time_ms!r} ms is not one of 0..{MAX_TIME_MS}")
        parts.append(f"T{time_ms}")
    return ("".join(parts)).encode("ascii") + CR


def release(channels: Iterable[int]) -> bytes:
    """``#<ch>P0...\\r``: stop the pulses of every channel (an SSC-32 servo without pulses goes limp)."""
    chs = sorted({_check_channel(ch) for ch in channels})
    if not chs:
        raise ProtocolError("nothing to release")
    return "".join(f"#{ch}P0" for ch in chs).encode("ascii") + CR


def read_inputs(names: Iterable[str] = ("A", "B", "C", "D")) -> bytes:
    names = tuple(names)
    for n in names:
        if n not in INPUTS:
            raise ProtocolError(f"{n!r} is not an SSC-32 digital input (A..F, AL..FL)")
    if not names:
        raise ProtocolError("no inputs to read")
    return " ".join(names).encode("ascii") + CR


# ----- host side: reply parsers ----------------------------------------------------------------

def parse_status(reply: bytes) -> bool:
    """Whether servos are still moving, from the one-byte reply to ``Q``."""
    if reply == DONE:
        return False
    if reply == MOVING:
        return True
    raise ProtocolError(f"garbage in the reply to Q: {reply!r} (expected '.' or '+')")


def parse_inputs(reply: bytes, n: int) -> str:
    """The ``n`` input levels ('0'/'1') from the reply to an input query."""
    if len(reply) != n or any(b not in b"01" for b in reply):
        raise ProtocolError(f"garbage in the reply to the input query: {reply!r} (expected {n} of '0'/'1')")
    return reply.decode("ascii")


def parse_version(reply: bytes) -> str:
    """The version string from the CR-terminated reply to ``VER`` (the last line if several)."""
    if not reply.endswith(CR):
        raise ProtocolError(f"incomplete reply to VER: {reply!r}")
    lines = [ln for ln in reply.replace(b"\n", b"").split(CR) if ln]
    if not lines or any(not 32 <= b < 127 for b in lines[-1]):
        raise ProtocolError(f"garbage in the reply to VER: {reply!r}")
    return lines[-1].decode("ascii")


# ----- board side: command parser --------------------------------------------------------------

@dataclass(frozen=True)
class Move:
    targets: dict[int, tuple[int, int | None]]  # channel -> (pulse µs, 0 = off; speed µs/s or None)
    time_ms: int | None


@dataclass(frozen=True)
class Query:
    kind: str  # "version", "status", "pulse", "inputs"
    args: tuple = ()


_SERVO = re.compile(r"#\s*(\d+)\s*P\s*(\d+)(?:\s*S\s*(\d+))?\s*")
_MOVE = re.compile(r"^(?:#\s*\d+\s*P\s*\d+(?:\s*S\s*\d+)?\s*)+(?:T\s*(\d+))?\s*$")
_PULSE_QUERY = re.compile(r"^QP\s*(\d+)$")


def parse_command(line: bytes) -> Move | Query:
    """One command line (without its CR) as the board reads it; ProtocolError if the board ignores it."""
    try:
        text = line.decode("ascii").strip().upper()
    except UnicodeDecodeError:
        raise ProtocolError(f"not ASCII: {line!r}") from None
    if text == "VER":
        return Query("version")
    if text == "Q":
        return Query("status")
    m = _PULSE_QUERY.match(text)
    if m:
        return Query("pulse", (_check_channel(int(m.group(1))),))
    words = text.split()
    if words and all(w in INPUTS for w in words):
        return Query("inputs", tuple(words))
    m = _MOVE.match(text)
    if not m:
        raise ProtocolError(f"not an SSC-32 command: {line!r}")
    targets = {}
    for ch, p, s in _SERVO.findall(text):
        ch, p = int(ch), int(p)
        _check_channel(ch)
        if p != 0 and not PULSE_RANGE_US[0] <= p <= PULSE_RANGE_US[1]:
            raise ProtocolError(f"channel {ch}: pulse {p} outside {PULSE_RANGE_US[0]}..{PULSE_RANGE_US[1]}")
        targets[ch] = (p, int(s) if s else None)
    t = int(m.group(1)) if m.group(1) else None
    if t is not None and t > MAX_TIME_MS:
        raise ProtocolError(f"move time {t} beyond {MAX_TIME_MS} ms")
    return Move(targets, t)


__all__ = ["ProtocolError", "group_move", "release", "read_inputs", "parse_status", "parse_inputs",
           "parse_version", "parse_command", "Move", "Query", "VERSION", "STATUS"]
