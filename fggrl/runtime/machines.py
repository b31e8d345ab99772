"""Machine definitions (machines/*.toml): load, validate against the registry, build (docs/machines.md).

A definition names its model (``leg`` or ``supervisor``), its states (nested by ``children``; full
names join the levels with "."), and its transitions. ``source`` and ``dest`` take a state or a list
of states; an entry stands for every (source, dest) pair, and a source ``"*"`` is every state.
Alternatives (one trigger from one state) must exclude each other, so that their order in the file
cannot matter: each pair differs by a guard one requires (``conditions``) and the other refuses
(``unless``), or both carry a destination guard and go to different states. Triggers listed in
``machine.external`` are fired by whoever drives the machine; every other trigger is automatic: the driver fires it as soon as the machine is in one of its sources, so a
state has at most one automatic trigger. Every problem is a SpecError naming the file and the entry.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

from fggrl.errors import SpecError
from fggrl.runtime import machine_checks  # structural checks
from fggrl.runtime.names import ANY, SEPARATOR
from fggrl.runtime.registry import ACTION, GUARD, Registry
from fggrl.specs.paths import MACHINES_DIR, user_path
from fggrl.specs.schema import Field, ListOf, load_text, read_text

DEFAULT_MAX_EVENTS = 1000
MAX_EVENTS = 1_000_000
_NAME = (str, int)
_NAMES = (str, int, list)
_CALLBACKS = Field(ListOf(str), required=False, default=[])
RESERVED = ("trigger", "state")  # what transitions itself adds to a model

STATE_SCHEMA: dict = {
    "name": Field(_NAME),
    "doc": Field(str, required=False, default=""),
    "on_enter": _CALLBACKS,
    "on_exit": _CALLBACKS,
}
STATE_SCHEMA["children"] = Field(ListOf(STATE_SCHEMA), required=False, default=[])

TRANSITION_SCHEMA = {
    "trigger": Field(str),
    "source": Field(_NAMES),
    "dest": Field(_NAMES),
    "conditions": _CALLBACKS,
    "unless": _CALLBACKS,
    "before": _CALLBACKS,
    "after": _CALLBACKS,
    "doc": Field(str, required=False, default=""),
}

MACHINE_SCHEMA = {
    "machine": Field({
        "name": Field(str),
        "model": Field(str),
        "doc": Field(str, required=False, default=""),
        "initial": Field(_NAME),
        "external": Field(ListOf(str), required=False, default=[]),
        "final": Field(ListOf(_NAME), required=False, default=[]),
        "before_state_change": _CALLBACKS,
        # a livelock bound: the events (an external trigger and the automatic ones it sets off) one step of
        # the episode may fire before the machine waits again; past it both engines stop with one line
        "max_events_per_step": Field(int, required=False, default=DEFAULT_MAX_EVENTS, minimum=1,
                                     maximum=MAX_EVENTS, why="a bound on a machine that never waits again, not a budget"),
    }),
    "states": Field(ListOf(STATE_SCHEMA, min_len=1)),
    "transitions": Field(ListOf(TRANSITION_SCHEMA, min_len=1)),
}


@dataclass(frozen=True)
class StateSpec:
    name: str  # full name, levels joined by "."
    doc: str
    on_enter: tuple[str, ...]
    on_exit: tuple[str, ...]
    children: tuple["StateSpec", ...]
    key: str  # where it is written, e.g. states[2].children[0]

    @property
    def short(self) -> str:
        return self.name.rsplit(SEPARATOR, 1)[-1]


@dataclass(frozen=True)
class TransitionSpec:
    trigger: str
    sources: tuple[str, ...]  # full names, or ("*",)
    dests: tuple[str, ...]
    conditions: tuple[str, ...]
    unless: tuple[str, ...]
    before: tuple[str, ...]
    after: tuple[str, ...]
    doc: str
    key: str


@dataclass
class MachineSpec:
    """A validated machine definition."""

    name: str
    model: str
    doc: str
    initial: str
    external: tuple[str, ...]
    final: tuple[str, ...]
    before_state_change: tuple[str, ...]
    states: tuple[StateSpec, ...]
    transitions: tuple[TransitionSpec, ...]
    path: str
    text: str
    registry: Registry = field(repr=False, default=None)
    max_events_per_step: int = DEFAULT_MAX_EVENTS
    automatic: dict[str, str] = field(default_factory=dict)  # leaf state -> its automatic trigger

    @property
    def hierarchical(self) -> bool:
        return any(s.children for s in self.states)

    def all_states(self) -> list[StateSpec]:
        out, todo = [], list(reversed(self.states))
        while todo:
            s = todo.pop()
            out.append(s)
            todo.extend(reversed(s.children))
        return out

    def leaves(self) -> list[str]:
        return [s.name for s in self.all_states() if not s.children]

    def pairs(self):
        """Every (entry, source, dest) the entries stand for, in file order."""
        for t in self.transitions:
            for s in t.sources:
                for d in t.dests:
                    yield t, s, d

    def waiting(self, state: str) -> bool:
        """Whether the machine waits in ``state`` for an external trigger (it has no automatic one)."""
        return state not in self.automatic


# --- loading ---------------------------------------------------------------------------------------

def machine_path(name_or_path) -> Path:
    """``leg`` / ``supervisor`` name the shipped files under machines/; anything else is a path."""
    p = Path(name_or_path)
    return MACHINES_DIR / f"{p}.toml" if p.suffix == "" and p.parent == Path(".") else user_path(p)


def load_machine(path, registry: Registry | dict[str, Registry]) -> MachineSpec:
    """Read and validate a machine file against ``registry`` (or, given every model's, the one its
    ``machine.model`` names: fggrl.runtime.models.load_machine)."""
    path = machine_path(path)
    text = read_text(path)
    data = load_text(text, path, MACHINE_SCHEMA)
    return _Checker(str(path), data, text, _registry(data, path, registry)).spec()


def machine_from_text(text: str, where: str, registry: Registry | dict[str, Registry]) -> MachineSpec:
    """Like ``load_machine`` for a definition that is not a file (one stored in a log); ``where`` names it."""
    data = load_text(text, where, MACHINE_SCHEMA)
    return _Checker(where, data, text, _registry(data, where, registry)).spec()


def _registry(data: dict, where, registry: Registry | dict[str, Registry]) -> Registry:
    model = data["machine"]["model"]
    if isinstance(registry, dict):  # every model's registry (fggrl.runtime.models.registries)
        known = registry
        if model not in known:
            raise SpecError(where, "machine.model", f"unknown model {model!r} (expected one of: "
                                                    f"{', '.join(sorted(known))})")
        return known[model]
    if model != registry.model:
        raise SpecError(where, "machine.model", f"expected {registry.model!r}, got {model!r}")
    return registry


class _Checker:
    def __init__(self, path: str, data: dict, text: str, registry: Registry):
        self.path, self.data, self.text, self.registry = path, data, text, registry

    def fail(self, key: str, problem: str):
        raise SpecError(self.path, key, problem)

    def spec(self) -> MachineSpec:
        m = self.data["machine"]
        states = self._unique(tuple(self._state(s, f"states[{i}]", "") for i, s in enumerate(self.data["states"])))
        self._callbacks(m, ("before_state_change",), ACTION, "machine")
        spec = MachineSpec(m["name"], m["model"], m["doc"], "", tuple(m["external"]), (),
                           tuple(m["before_state_change"]), states, (), self.path, self.text, self.registry,
                           m["max_events_per_step"])
        by_name = {s.name: s for s in spec.all_states()}
        self.by_name, self.leaves = by_name, set(spec.leaves())
        spec.initial = self._leaf(str(m["initial"]), "machine.initial")
        spec.final = tuple(self._leaf(str(f), f"machine.final[{i}]") for i, f in enumerate(m["final"]))
        spec.transitions = tuple(self._transition(t, f"transitions[{i}]")
                                 for i, t in enumerate(self.data["transitions"]))
        machine_checks.check_size(spec)  # before the checks below, which are linear in the pairs
        self.leaves_of = machine_checks.leaves_under(spec)
        self._check_triggers(spec)
        self._check_reachable(spec)
        self._check_automatic(spec)
        machine_checks.check_structure(spec)  # what would hang the driver
        self._check_exclusive(spec)
        return spec

    def _state(self, s: dict, key: str, parent: str) -> StateSpec:
        short = str(s["name"])
        if not short or SEPARATOR in short or short == ANY:
            self.fail(f"{key}.name", f"a state name must be non-empty, without {SEPARATOR!r}, not {ANY!r}")
        name = f"{parent}{SEPARATOR}{short}" if parent else short
        self._callbacks(s, ("on_enter", "on_exit"), ACTION, key)
        children = self._unique(tuple(self._state(c, f"{key}.children[{i}]", name)
                                      for i, c in enumerate(s["children"])))
        return StateSpec(name, s["doc"], tuple(s["on_enter"]), tuple(s["on_exit"]), children, key)

    def _unique(self, states: tuple[StateSpec, ...]) -> tuple[StateSpec, ...]:
        seen = set()
        for s in states:
            if s.short in seen:
                self.fail(s.key + ".name", f"state {s.name!r} is defined twice")
            seen.add(s.short)
        return states

    def _callbacks(self, entry: dict, fields, kind: str, key: str) -> None:
        for f in fields:
            for i, name in enumerate(entry[f]):
                problem = self.registry.problem(name, kind)
                if problem:
                    self.fail(f"{key}.{f}[{i}]", problem)

    def _known(self, name: str, key: str) -> str:
        if name not in self.by_name:
            self.fail(key, f"unknown state {name!r} (states: {', '.join(self.by_name)})")
        return name

    def _leaf(self, name: str, key: str) -> str:
        self._known(name, key)
        if name not in self.leaves:
            self.fail(key, f"{name!r} has children; name one of them")
        return name

    def _names(self, value, key: str) -> list[tuple[str, str]]:
        if isinstance(value, list):
            return [(str(v), f"{key}[{i}]") for i, v in enumerate(value)]
        return [(str(value), key)]

    def _transition(self, t: dict, key: str) -> TransitionSpec:
        trigger = t["trigger"]
        if not trigger.isidentifier():
            self.fail(f"{key}.trigger", f"a trigger must be an identifier, got {trigger!r}")
        model = self.registry.model_class
        if trigger in RESERVED or trigger in self.registry.entries or (model is not None and hasattr(model, trigger)):
            self.fail(f"{key}.trigger", f"trigger {trigger!r} clashes with a name of the {self.registry.model} model")
        sources = self._names(t["source"], f"{key}.source")
        if not sources:
            self.fail(f"{key}.source", f"trigger {trigger!r} has no source state")
        if any(s == ANY for s, _ in sources):
            if len(sources) > 1:
                self.fail(f"{key}.source", f"{ANY!r} already means every state; list nothing beside it")
            src = (ANY,)
        else:
            src = tuple(self._known(s, k) for s, k in sources)
        dests = self._names(t["dest"], f"{key}.dest")
        if not dests:
            self.fail(f"{key}.dest", f"trigger {trigger!r} has no destination state")
        dst = tuple(self._leaf(d, k) for d, k in dests)
        self._callbacks(t, ("conditions", "unless"), GUARD, key)
        self._callbacks(t, ("before", "after"), ACTION, key)
        return TransitionSpec(trigger, src, dst, tuple(t["conditions"]), tuple(t["unless"]), tuple(t["before"]),
                              tuple(t["after"]), t["doc"], key)

    def _check_triggers(self, spec: MachineSpec) -> None:
        used = {t.trigger for t in spec.transitions}
        for i, name in enumerate(spec.external):
            if name not in used:
                self.fail(f"machine.external[{i}]", f"trigger {name!r} has no transition (no source state)")
        for t in spec.transitions:
            if t.sources == (ANY,) and t.trigger not in spec.external:
                self.fail(f"{t.key}.trigger", f"a trigger from every state ({ANY!r}) must be listed in machine.external")

    def _under(self, name: str) -> list[str]:
        """The leaves a source stands for: itself, or every leaf below a parent."""
        return self.leaves_of.get(name, [])

    def _check_reachable(self, spec: MachineSpec) -> None:
        edges: dict[str, set[str]] = {}
        for _, s, d in spec.pairs():
            for leaf in self._under(s):
                edges.setdefault(leaf, set()).add(d)
        seen, todo = {spec.initial}, deque([spec.initial])
        while todo:
            for d in edges.get(todo.popleft(), ()):
                if d not in seen:
                    seen.add(d)
                    todo.append(d)
        for s in spec.all_states():
            if not s.children and s.name not in seen:
                self.fail(s.key, f"state {s.name!r} is unreachable from the initial state {spec.initial!r}")

    def _check_automatic(self, spec: MachineSpec) -> None:
        leaving: dict[str, set[str]] = {}
        for t, s, _ in spec.pairs():
            for leaf in self._under(s):
                leaving.setdefault(leaf, set()).add(t.trigger)
                if t.trigger in spec.external:
                    continue
                other = spec.automatic.setdefault(leaf, t.trigger)
                if other != t.trigger:
                    self.fail(f"{t.key}.trigger", f"state {leaf!r} already leaves by the automatic trigger {other!r}; "
                                                  "a state has at most one (list the other in machine.external)")
        for s in spec.all_states():
            if not s.children and s.name not in spec.final and not leaving.get(s.name):
                self.fail(s.key, f"state {s.name!r} is a dead end: no transition leaves it (list it in machine.final)")


    def _excludes(self, a: TransitionSpec, b: TransitionSpec, dest_a: str, dest_b: str) -> bool:
        """Whether no state of the model can pass the guards of both ``a`` and ``b``."""
        if set(a.conditions) & set(b.unless) or set(b.conditions) & set(a.unless):
            return True
        entries = self.registry.entries
        selecting = {g for g in a.conditions if entries[g].selects_dest} & set(b.conditions)
        return bool(selecting) and dest_a != dest_b

    def _check_exclusive(self, spec: MachineSpec) -> None:
        alternatives: dict[tuple[str, str], list[tuple[TransitionSpec, str]]] = {}
        for t, s, d in spec.pairs():
            for leaf in self._under(s):
                alternatives.setdefault((t.trigger, leaf), []).append((t, d))
        for (trigger, leaf), alts in alternatives.items():
            for i, (a, da) in enumerate(alts):
                for b, db in alts[i + 1:]:
                    if not self._excludes(a, b, da, db):
                        where = a.key if a.key == b.key else f"{a.key} and {b.key}"
                        self.fail(f"{b.key}.conditions", f"the alternatives of {trigger!r} from {leaf!r} ({where}) "
                                  "do not exclude each other, so their order would decide: give one a guard in "
                                  "`conditions` that the other has in `unless`")


# --- building ------------------------------------------------------------------------------------

def _state_dicts(states) -> list[dict]:
    out = []
    for s in states:
        d = {"name": s.short, "on_enter": list(s.on_enter), "on_exit": list(s.on_exit)}
        if s.children:
            d["children"] = _state_dicts(s.children)
        out.append(d)
    return out


def _transition_dicts(spec: MachineSpec) -> list[dict]:
    return [{"trigger": t.trigger, "source": s, "dest": d, "conditions": list(t.conditions),
             "unless": list(t.unless), "before": list(t.before), "after": list(t.after)}
            for t, s, d in spec.pairs()]


def build_machine(spec: MachineSpec, models: list, initial: str | None = None):
    """A ``transitions`` machine for ``models`` (HierarchicalMachine when states nest).

    Guards and actions are passed by name: each resolves to the registered method of the model.
    Every callback receives the transition's EventData (``send_event``).
    """
    for model in models:
        for t in spec.transitions:
            if hasattr(model, t.trigger):
                raise SpecError(spec.path, f"{t.key}.trigger",
                                f"trigger {t.trigger!r} clashes with an attribute of the {spec.model} model")
    common = dict(model=models, initial=initial or spec.initial, auto_transitions=False, send_event=True,
                  ignore_invalid_triggers=False, model_override=False,
                  before_state_change=list(spec.before_state_change))
    if spec.hierarchical:
        return _hsm()(states=_state_dicts(spec.states), transitions=_transition_dicts(spec), **common)
    from transitions import Machine

    return Machine(states=_state_dicts(spec.states), transitions=_transition_dicts(spec), **common)


@cache
def _hsm():
    from transitions.extensions import HierarchicalMachine
    from transitions.extensions.nesting import NestedState

    class DottedState(NestedState):
        separator = SEPARATOR

    class DottedMachine(HierarchicalMachine):
        state_cls = DottedState

    return DottedMachine


def default_machines() -> tuple[Path, Path]:
    return MACHINES_DIR / "leg.toml", MACHINES_DIR / "supervisor.toml"
