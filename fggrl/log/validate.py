"""Check a message against a topic schema: the JSON Schema subset that fggrl.log.topics uses.

Supported keywords: type (one or a list), enum, minimum, maximum, items, minItems, maxItems,
properties, required, additionalProperties (false). Booleans are not numbers here. fggrl's own schemas
give each field one type, never "null" (Foxglove's schema parser refuses a list of types), so a
message with null where a value may be left out is refused, as it should be.
"""

from __future__ import annotations

import math

_TYPES = {
    "null": lambda x: x is None,
    "boolean": lambda x: isinstance(x, bool),
    "integer": lambda x: isinstance(x, int) and not isinstance(x, bool),
    "number": lambda x: isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x),
    "string": lambda x: isinstance(x, str),
    "array": lambda x: isinstance(x, (list, tuple)),
    "object": lambda x: isinstance(x, dict),
}


def problems(schema: dict, value, where: str = "") -> list[str]:
    """Every way ``value`` breaks ``schema``, each as "where: what" (empty when it conforms)."""
    at = where or "message"
    types = schema.get("type")
    if types is not None:
        types = [types] if isinstance(types, str) else types
        if not any(_TYPES[t](value) for t in types):
            return [f"{at}: expected {' or '.join(types)}, got {value!r}"]
    if value is None:
        return []
    out = []
    if "enum" in schema and value not in schema["enum"]:
        out.append(f"{at}: {value!r} is not one of {', '.join(map(repr, schema['enum']))}")
    if "minimum" in schema and value < schema["minimum"]:
        out.append(f"{at}: {value!r} is below {schema['minimum']}")
    if "maximum" in schema and value > schema["maximum"]:
        out.append(f"{at}: {value!r} is above {schema['maximum']}")
    if isinstance(value, (list, tuple)):
        if len(value) < schema.get("minItems", 0) or len(value) > schema.get("maxItems", math.inf):
            out.append(f"{at}: has {len(value)} items")
        if "items" in schema:
            for i, item in enumerate(value):
                out += problems(schema["items"], item, f"{at}[{i}]")
    if isinstance(value, dict):
        props = schema.get("properties", {})
        out += [f"{at}: missing field {k!r}" for k in schema.get("required", ()) if k not in value]
        if schema.get("additionalProperties") is False:
            out += [f"{at}: unexpected field {k!r}" for k in value if k not in props]
        for k, v in value.items():
            if k in props:
                out += problems(props[k], v, f"{where}.{k}" if where else k)
    return out


class Validator:
    """``problems`` for one schema, with a compiled fast path for the messages that conform (nearly all)."""

    def __init__(self, schema: dict):
        self.schema = schema
        self._conforms = _compile(schema)

    def problems(self, value) -> list[str]:
        return [] if self._conforms(value) else problems(self.schema, value)


_EXACT = {"null": (type(None),), "boolean": (bool,), "integer": (int,), "number": (int, float), "string": (str,),
          "array": (list,), "object": (dict,)}


def _compile(schema: dict):
    """A predicate that is true only for values ``problems`` accepts (it may reject more: then
    ``problems`` decides). Exact types are tested, so numpy scalars take the slow path."""
    names = schema.get("type")
    names = [names] if isinstance(names, str) else list(names or [])
    nullable = "null" in names
    if "properties" in schema or "required" in schema:
        inner = _object(schema)
    elif "items" in schema or "minItems" in schema or "maxItems" in schema:
        item = _compile(schema.get("items", {}))
        lo, hi = schema.get("minItems", 0), schema.get("maxItems", math.inf)

        def inner(x):
            return type(x) is list and lo <= len(x) <= hi and all(map(item, x))
    else:
        inner = _scalar(schema, [n for n in names if n != "null"])
    if nullable:
        return lambda x: x is None or inner(x)
    return inner


def _scalar(schema: dict, names: list[str]):
    allowed = tuple({t for n in names for t in _EXACT[n]}) if names else None
    lo, hi = schema.get("minimum", -math.inf), schema.get("maximum", math.inf)
    bounded = "minimum" in schema or "maximum" in schema
    options = list(schema["enum"]) if "enum" in schema else None
    if options is not None and allowed == (str,):
        return lambda x: type(x) is str and x in options
    if bounded and allowed == (int,):
        return lambda x: type(x) is int and lo <= x <= hi

    def conforms(x):
        t = type(x)
        if allowed is not None and t not in allowed:
            return False
        if t is float and not math.isfinite(x):
            return False
        if options is not None and (t is not str or x not in options):
            return False
        return not bounded or (t in (int, float) and lo <= x <= hi)

    return conforms


def _object(schema: dict):
    props = {k: _compile(s) for k, s in schema.get("properties", {}).items()}
    required = tuple(schema.get("required", ()))
    closed = schema.get("additionalProperties") is False

    def conforms(x):
        if type(x) is not dict or (closed and not x.keys() <= props.keys()):
            return False
        for k in required:
            if k not in x:
                return False
        for k, v in x.items():
            f = props.get(k)
            if f is not None and not f(v):
                return False
        return True

    return conforms


def stored_schema_problems(stored: dict[str, dict], ours: dict[str, dict]) -> list[str]:
    """How the schemas a log stores (topic -> JSON Schema) differ from fggrl's (``ours``), and where one
    has a field of several types or of type null, which Foxglove's schema parser refuses ("Unsupported
    type"): so that check fails a log the Foxglove app would not open."""
    out = []
    for topic, schema in stored.items():
        many = _several_types(schema)
        if many:
            out.append(f"the log's schema of {topic} types {many[0]} as {many[1]!r}, which Foxglove refuses")
        elif topic in ours and schema != ours[topic]:
            out.append(f"the log's schema of {topic} is not fggrl's ({ours[topic].get('title')})")
    return out


def _several_types(schema, where: str = "") -> tuple[str, object] | None:
    """The first field (``where``, its type) of ``schema`` typed by a list or as null, if any."""
    if not isinstance(schema, dict):
        return None
    kind = schema.get("type")
    if isinstance(kind, list) or kind == "null":
        return where or "the message", kind
    subs = [(f"{where}.{k}" if where else k, v) for k, v in schema.get("properties", {}).items()]
    subs += [(f"{where}[]", schema["items"])] if "items" in schema else []
    for at, sub in subs:
        found = _several_types(sub, at)
        if found:
            return found
    return None

