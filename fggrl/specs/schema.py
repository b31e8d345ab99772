"""A small declarative schema checker for TOML specs.

A schema is a dict ``key -> Field``; tables nest. Every error names the file, the dotted key
and what was expected, so a researcher who mistypes a key never sees a traceback.

What every spec obeys, whatever its schema: it is a regular file of at most ``MAX_BYTES``, nested
at most ``MAX_DEPTH`` tables or lists deep; every number is finite (no ``nan``, no ``inf``) and
every integer lies within ``MAX_INT`` (a 64-bit integer, what numpy and the log store).
"""

from __future__ import annotations

import math
import os
import stat
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from fggrl.errors import SpecError

MAX_BYTES = 1 << 20  # 1 MiB: the largest shipped spec is a few kB
MAX_DEPTH = 32  # the deepest shipped file (machines/supervisor.toml) nests 6 levels
MAX_INT = 2 ** 63 - 1


def show(value, limit: int = 40) -> str:
    """``repr(value)``, cut to ``limit`` characters so that an error stays one readable line."""
    r = repr(value)
    return r if len(r) <= limit else f"{r[:limit]}... ({len(r)} characters)"


@dataclass(frozen=True)
class Field:
    kind: Any  # a type, a tuple of types, a dict schema (table), or ListOf
    required: bool = True
    default: Any = None
    choices: tuple | None = None
    minimum: float | None = None
    maximum: float | None = None
    doc: str = ""
    why: str = ""  # why the maximum: said when a value exceeds it


NAME_MAX = 80  # characters of a name in a spec (a robot, a leg): it is printed in tables and figures


def check_name(value: str, file, key: str) -> str:
    """A name as reports print it: not empty, at most NAME_MAX characters, printable on one line."""
    if not value.strip():
        raise SpecError(file, key, "expected a name, got an empty one")
    if len(value) > NAME_MAX:
        raise SpecError(file, key, f"expected a name of at most {NAME_MAX} characters, got {len(value):,}")
    if not value.isprintable():
        raise SpecError(file, key, f"expected a name printable on one line, got {show(value)}")
    return value


@dataclass(frozen=True)
class ListOf:
    item: Any  # a type or a dict schema
    min_len: int = 0
    max_len: int | None = None


def _type_name(kind) -> str:
    if isinstance(kind, dict):
        return "a table"
    if isinstance(kind, ListOf):
        return f"a list of {_type_name(kind.item)}"
    if isinstance(kind, tuple):
        return " or ".join(_type_name(k) for k in kind)
    return {int: "an integer", float: "a number", str: "a string", bool: "true or false"}.get(kind, kind.__name__)


def _check_scalar(value, kind, file, key):
    kinds = kind if isinstance(kind, tuple) else (kind,)
    integer = isinstance(value, int) and not isinstance(value, bool)
    if (isinstance(value, bool) and bool not in kinds) or not (isinstance(value, kinds) or (integer and float in kinds)):
        raise SpecError(file, key, f"expected {_type_name(kind)}, got {show(value)}")
    if integer and abs(value) > MAX_INT:
        raise SpecError(file, key, f"expected a number of at most {MAX_INT}, got {show(value)}")
    if integer and float in kinds:
        return float(value)
    if isinstance(value, float) and not math.isfinite(value):
        raise SpecError(file, key, f"expected a finite number, got {value!r}")
    return value


def _check_range(value, f: Field, file, key):
    """``f``'s choices and bounds (for a list, they apply to each entry)."""
    if f.choices is not None and value not in f.choices:
        raise SpecError(file, key, f"expected one of {', '.join(map(repr, f.choices))}, got {show(value)}")
    if f.minimum is not None and value < f.minimum:
        raise SpecError(file, key, f"expected a value >= {f.minimum}, got {value!r}")
    if f.maximum is not None and value > f.maximum:
        raise SpecError(file, key, f"expected a value <= {f.maximum}{f' ({f.why})' if f.why else ''}, "
                                   f"got {value!r}")


def _check_value(value, f: Field | ListOf | dict | type, file, key):
    kind = f.kind if isinstance(f, Field) else f
    if isinstance(kind, dict):
        if not isinstance(value, dict):
            raise SpecError(file, key, f"expected a table, got {show(value)}")
        return validate_table(value, kind, file, key)
    if isinstance(kind, ListOf):
        if not isinstance(value, list):
            raise SpecError(file, key, f"expected {_type_name(kind)}, got {show(value)}")
        if len(value) < kind.min_len or (kind.max_len is not None and len(value) > kind.max_len):
            n = kind.min_len if kind.max_len == kind.min_len else f"{kind.min_len}..{kind.max_len or 'any'}"
            raise SpecError(file, key, f"expected {n} entries, got {len(value)}")
        out = [_check_value(v, kind.item, file, f"{key}[{i}]") for i, v in enumerate(value)]
        if isinstance(f, Field) and not isinstance(kind.item, dict):
            for i, v in enumerate(out):
                _check_range(v, f, file, f"{key}[{i}]")
        return out
    value = _check_scalar(value, kind, file, key)
    if isinstance(f, Field):
        _check_range(value, f, file, key)
    return value


def validate_table(data: dict, schema: dict, file, prefix: str = "") -> dict:
    """Return ``data`` with defaults filled in; raise SpecError naming file and key on any problem."""
    out = {}
    for key in data:
        if key not in schema:
            where = f"{prefix}.{key}" if prefix else key
            known = ", ".join(sorted(schema))
            raise SpecError(file, where, f"unknown key (expected one of: {known})")
    for key, f in schema.items():
        where = f"{prefix}.{key}" if prefix else key
        if key not in data:
            if isinstance(f, Field) and not f.required:
                out[key] = f.default
                continue
            if isinstance(f, Field) and isinstance(f.kind, dict):
                out[key] = validate_table({}, f.kind, file, where)
                continue
            raise SpecError(file, where, f"missing (expected {_type_name(f.kind if isinstance(f, Field) else f)})")
        out[key] = _check_value(data[key], f, file, where)
    return out


def _read_regular_file(path: Path) -> bytes:
    """The bytes of ``path`` if it is a regular file of at most MAX_BYTES; never blocks on a FIFO or device."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except FileNotFoundError:
        raise SpecError(path, "", "no such file") from None
    except OSError as exc:
        raise SpecError(path, "", f"cannot open ({exc.strerror.lower() if exc.strerror else exc})") from None
    try:
        mode = os.fstat(fd).st_mode
        if stat.S_ISDIR(mode):
            raise SpecError(path, "", "is a directory, not a TOML file")
        if not stat.S_ISREG(mode):
            raise SpecError(path, "", "not a regular file (a FIFO, socket or device); a spec is a TOML file")
        data = b""
        while len(data) <= MAX_BYTES and (chunk := os.read(fd, MAX_BYTES + 1 - len(data))):
            data += chunk
    finally:
        os.close(fd)
    if len(data) > MAX_BYTES:
        raise SpecError(path, "", f"larger than {MAX_BYTES} bytes; a spec is a small TOML file")
    return data


def _nesting(doc) -> int:
    """How deep tables and lists nest in ``doc`` (iteratively: a deep document cannot exhaust the stack)."""
    deepest, todo = 0, [(doc, 1)]
    while todo:
        node, depth = todo.pop()
        deepest = max(deepest, depth)
        if depth <= MAX_DEPTH:
            todo.extend((v, depth + 1) for v in (node.values() if isinstance(node, dict) else node)
                        if isinstance(v, (dict, list)))
    return deepest


def parse_toml(text: str, where) -> dict:
    """The TOML document ``text`` read from ``where``, or a SpecError naming it."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(where, "", f"not valid TOML ({exc})") from None
    except RecursionError:
        raise SpecError(where, "", f"nested deeper than {MAX_DEPTH} levels") from None
    except ValueError as exc:  # e.g. an integer of more than 4300 digits
        raise SpecError(where, "", f"not valid TOML ({str(exc).split(':')[0]})") from None
    if _nesting(doc) > MAX_DEPTH:
        raise SpecError(where, "", f"nested deeper than {MAX_DEPTH} levels")
    return doc


def read_text(path: Path | str) -> str:
    """The text of the spec file ``path``: a regular UTF-8 file of at most MAX_BYTES."""
    path = Path(path)
    try:
        return _read_regular_file(path).decode("utf-8")
    except UnicodeDecodeError:
        raise SpecError(path, "", "not a text file") from None


def read_toml(path: Path | str) -> dict:
    path = Path(path)
    return parse_toml(read_text(path), path)


def load(path: Path | str, schema: dict, check: Callable[[dict, Path], None] | None = None) -> dict:
    """Read, validate against ``schema``, then run ``check`` for cross-field consistency."""
    path = Path(path)
    data = validate_table(read_toml(path), schema, path)
    if check is not None:
        check(data, path)
    return data


def load_text(text: str, where: str, schema: dict, check: Callable[[dict, str], None] | None = None) -> dict:
    """Like ``load`` for TOML text that is not a file (a spec stored in a log); ``where`` names it."""
    data = validate_table(parse_toml(text, where), schema, where)
    if check is not None:
        check(data, where)
    return data


__all__ = ["Field", "ListOf", "validate_table", "parse_toml", "read_text", "read_toml", "load", "load_text", "show",
           "MAX_BYTES", "MAX_DEPTH", "MAX_INT"]
