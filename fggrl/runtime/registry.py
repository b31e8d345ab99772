"""The fixed registry of guards and actions a machine file may name (docs/machines.md).

A machine file names callables; it never holds code. Each name resolves to a method of the machine's
model class, marked with ``@REGISTRY.guard`` or ``@REGISTRY.action``; the loader rejects every
other name, and a guard where an action is expected (or the reverse).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

GUARD, ACTION = "guard", "action"


@dataclass(frozen=True)
class Callback:
    name: str
    kind: str  # GUARD or ACTION
    doc: str
    selects_dest: bool = False  # a guard true for exactly one destination: the one the trigger commands


class Registry:
    """The callables of one machine's model, by name; filled by decorating the model's methods."""

    def __init__(self, model: str, doc: str = ""):
        self.model, self.doc = model, doc
        self.entries: dict[str, Callback] = {}
        self.model_class: type | None = None

    def _mark(self, kind: str, selects_dest: bool = False) -> Callable:
        def mark(func):
            if func.__name__ in self.entries:
                raise TypeError(f"the {self.model} registry already has {func.__name__!r}")
            doc = (func.__doc__ or "").strip().splitlines()[0] if func.__doc__ else ""
            self.entries[func.__name__] = Callback(func.__name__, kind, doc, selects_dest)
            return func
        return mark

    @property
    def guard(self) -> Callable:
        """Decorator: the method is a guard (returns whether the transition may fire)."""
        return self._mark(GUARD)

    @property
    def destination_guard(self) -> Callable:
        """Decorator: a guard that holds for exactly one destination, the one the trigger's arguments name;
        alternatives to different destinations that both carry it exclude each other."""
        return self._mark(GUARD, selects_dest=True)

    @property
    def action(self) -> Callable:
        """Decorator: the method is an action (runs on a transition or on entering/leaving a state)."""
        return self._mark(ACTION)

    def model_of(self, cls: type) -> type:
        """Class decorator: ``cls`` is the model whose methods the names resolve to."""
        self.model_class = cls
        return cls

    def names(self, kind: str) -> list[str]:
        return sorted(n for n, c in self.entries.items() if c.kind == kind)

    def problem(self, name: str, kind: str) -> str | None:
        """Why ``name`` cannot be used as a ``kind``, or None when it can."""
        entry = self.entries.get(name)
        if entry is None:
            known = ", ".join(self.names(kind)) or "none"
            return f"unknown {kind} {name!r} (the {self.model} registry has: {known})"
        if entry.kind != kind:
            return f"{name!r} is a registered {entry.kind}, not a {kind}"
        return None

