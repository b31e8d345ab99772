"""Check a message against a topic schema: the JSON Schema subset that fggrl.log.topics uses.

Supported keywords: type (one or a list), enum, minimum, maximum, items, minItems, maxItems,
properties, required, additionalProperties (false). Booleans are not numbers here.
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
