"""A machine definition as text (states, transitions, registry) or as a mermaid state diagram."""

from __future__ import annotations

from fggrl.runtime.machines import ANY, SEPARATOR, MachineSpec, TransitionSpec
from fggrl.runtime.registry import ACTION, GUARD


def _names(names) -> str:
    return "|".join(names)


def _label(t: TransitionSpec, external: bool = False) -> str:
    guards = list(t.conditions) + [f"not {u}" for u in t.unless]
    actions = list(t.before) + list(t.after)
    text = t.trigger + ("*" if external else "")
    if guards:
        text += f" [{', '.join(guards)}]"
    if actions:
        text += f" / {', '.join(actions)}"
    return text


def to_text(spec: MachineSpec) -> str:
    lines = [f"machine {spec.name} (model {spec.model}, {'hierarchical' if spec.hierarchical else 'flat'}): "
             f"{spec.doc}", f"  file: {spec.path}", f"  initial: {spec.initial}"]
    if spec.final:
        lines.append(f"  final: {', '.join(spec.final)}")
    if spec.before_state_change:
        lines.append(f"  on every transition: {', '.join(spec.before_state_change)}")
    lines.append("states:")
    for s in spec.all_states():
        depth = s.name.count(SEPARATOR)
        hooks = [f"enter: {', '.join(s.on_enter)}"] * bool(s.on_enter) + [f"exit: {', '.join(s.on_exit)}"] * bool(s.on_exit)
        extra = f"  [{'; '.join(hooks)}]" if hooks else ""
        wait = "  (waits)" if not s.children and spec.waiting(s.name) and s.name not in spec.final else ""
        lines.append(f"  {'  ' * depth}{s.name:<{24 - 2 * depth}} {s.doc}{extra}{wait}")
    lines.append("transitions (* = external trigger, fired by the driver; the others fire on their own):")
    for t in spec.transitions:
        arrow = f"{_names(t.sources)} -> {_names(t.dests)}"
        lines.append(f"  {arrow:<44} {_label(t, t.trigger in spec.external)}")
        if t.doc:
            lines.append(f"  {'':<44}   {t.doc}")
    reg = spec.registry
    lines.append(f"registry of the {reg.model} model: {reg.doc}")
    for kind in (GUARD, ACTION):
        for name in reg.names(kind):
            lines.append(f"  {kind:<7}{name:<26}{reg.entries[name].doc}")
    return "\n".join(lines)


def _id(name: str) -> str:
    """A mermaid state id: dots become underscores, a leading digit gets an "s" (state 0 is s0)."""
    name = name.replace(SEPARATOR, "_")
    return f"s{name}" if name[0].isdigit() else name


def to_mermaid(spec: MachineSpec) -> str:
    lines = ["stateDiagram-v2", f"    %% {spec.name}: {spec.doc}"]

    def declare(states, indent):
        for s in states:
            pad = "    " * indent
            if s.children:
                lines.append(f"{pad}state \"{s.short}\" as {_id(s.name)} {{")
                declare(s.children, indent + 1)
                lines.append(f"{pad}}}")
            else:
                lines.append(f"{pad}state \"{s.short}\" as {_id(s.name)}")

    declare(spec.states, 1)
    lines.append(f"    [*] --> {_id(spec.initial)}")
    everywhere: dict[str, list[str]] = {}
    for t, s, d in spec.pairs():
        if s == ANY:
            everywhere.setdefault(t.trigger, []).append(d)
        else:
            lines.append(f"    {_id(s)} --> {_id(d)} : {_label(t)}")
    for trigger, dests in everywhere.items():
        lines.append(f"    note right of {_id(dests[0])} : {trigger} from every state to {_names(dests)}")
    for f in spec.final:
        lines.append(f"    {_id(f)} --> [*]")
    return "\n".join(lines)


FORMATS = {"text": to_text, "mermaid": to_mermaid}
