"""A small declarative schema checker for TOML specs.

A schema is a dict ``key -> Field``; tables nest. Every error names the file, the dotted key
and what was expected, so a researcher who mistypes a key never sees a traceback.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from fggrl.errors import SpecError


@dataclass(frozen=True)
class Field:
    kind: Any  # a type, a tuple of types, a dict schema (table), or ListOf
    required: bool = True
    default: Any = None
    choices: tuple | None = None
    minimum: float | None = None
    maximum: float | None = None
    doc: str = ""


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
    if float in kinds and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if isinstance(value, bool) and bool not in kinds:
        raise SpecError(file, key, f"expected {_type_name(kind)}, got {value!r}")
    if not isinstance(value, kinds):
        raise SpecError(file, key, f"expected {_type_name(kind)}, got {value!r}")
    return value


def _check_value(value, f: Field | ListOf | dict | type, file, key):
    kind = f.kind if isinstance(f, Field) else f
    if isinstance(kind, dict):
        if not isinstance(value, dict):
            raise SpecError(file, key, f"expected a table, got {value!r}")
        return validate_table(value, kind, file, key)
    if isinstance(kind, ListOf):
        if not isinstance(value, list):
            raise SpecError(file, key, f"expected {_type_name(kind)}, got {value!r}")
        if len(value) < kind.min_len or (kind.max_len is not None and len(value) > kind.max_len):
            n = kind.min_len if kind.max_len == kind.min_len else f"{kind.min_len}..{kind.max_len or 'any'}"
            raise SpecError(file, key, f"expected {n} entries, got {len(value)}")
        return [_check_value(v, kind.item, file, f"{key}[{i}]") for i, v in enumerate(value)]
    value = _check_scalar(value, kind, file, key)
    if isinstance(f, Field):
        if f.choices is not None and value not in f.choices:
            raise SpecError(file, key, f"expected one of {', '.join(map(repr, f.choices))}, got {value!r}")
        if f.minimum is not None and value < f.minimum:
            raise SpecError(file, key, f"expected a value >= {f.minimum}, got {value!r}")
        if f.maximum is not None and value > f.maximum:
            raise SpecError(file, key, f"expected a value <= {f.maximum}, got {value!r}")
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


def read_toml(path: Path | str) -> dict:
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise SpecError(path, "", "no such file") from None
    except IsADirectoryError:
        raise SpecError(path, "", "is a directory, not a TOML file") from None
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(path, "", f"not valid TOML ({exc})") from None
    except UnicodeDecodeError:
        raise SpecError(path, "", "not a text file") from None


def load(path: Path | str, schema: dict, check: Callable[[dict, Path], None] | None = None) -> dict:
    """Read, validate against ``schema``, then run ``check`` for cross-field consistency."""
    path = Path(path)
    data = validate_table(read_toml(path), schema, path)
    if check is not None:
        check(data, path)
    return data


def load_text(text: str, where: str, schema: dict, check: Callable[[dict, str], None] | None = None) -> dict:
    """Like ``load`` for TOML text that is not a file (a spec stored in a log); ``where`` names it."""
    try:
        data = validate_table(tomllib.loads(text), schema, where)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(where, "", f"not valid TOML ({exc})") from None
    if check is not None:
        check(data, where)
    return data


__all__ = ["Field", "ListOf", "validate_table", "read_toml", "load", "load_text"]
