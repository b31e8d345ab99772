"""Structural checks of a machine definition: what would hang or cheat the driver, found at load time.

The driver fires an external trigger, then each automatic trigger of the state the machine is in, until
the machine waits (a state with no automatic trigger). So a definition is refused when:

- the machine can run into states from which automatic triggers never reach a waiting state (a cycle
  of automatic triggers with no way out: the driver would fire them forever);
- a cycle of automatic transitions carries no guard (nothing on the cycle can decide to leave it);
- a state can be left only by a transition from every state (``"*"``, e.g. ``halt``), or cannot reach a
  final state but through one (the machine could stop only by being halted);
- the supervisor's ``step`` can return the machine to a waiting state without recording a step: one
  step of the episode is one iteration, a five-legged give-up or a reset (section 5), each recorded by
  one of the actions of ``STEP_RECORDED``;
- the machine is not total: in some state, for some event the runtime can raise there (its automatic
  trigger, an external trigger with a transition from it, a leg move the speed rules allow), some
  value of the guards' inputs fits no alternative (the machine would stop with "no transition fits");
  the guards range over small finite domains, so every value is tried (``Totality``);
- a path stops the robot without its safe stop: ``halt`` (which the runtime fires on Ctrl-C or a fault)
  does not leave every state through ``stop_robot``, or a path into a final state does not pass it
  (``SAFE_STOP``);
- a guard reads what an action has not made yet on some path of the step: ``stable`` before the robot
  carried the iteration out (``execute``), a candidate before one was chosen (``GUARD_NEEDS``).

Every problem is a SpecError naming the file and the state or transition entry.
"""

from __future__ import annotations

import itertools
from collections import deque
from types import SimpleNamespace

from fggrl.errors import SpecError
from fggrl.runtime.names import ANY, SEPARATOR

# model -> (the external trigger that starts one step, the actions that record the step's StepRecord)
STEP_RECORDED = {"supervisor": ("step", frozenset({"reward_six", "reward_five", "give_up"}))}
# (leaf, dest) pairs the transitions stand for, at most: the checks are linear in them; the shipped
# supervisor stands for 34, the leg machine for 57
MAX_PAIRS = 100_000
# model -> (the external trigger the runtime fires to stop the robot at once, the action of the safe stop)
SAFE_STOP = {"supervisor": ("halt", "stop_robot")}
# model -> guard -> {action that makes what the guard reads: the values the guard can then take}; on every
# path of a step one of the actions runs before the guard is read, and the guard ranges over their values
GUARD_MADE_BY = {"supervisor": {
    "stable": {"execute": (False, True)},  # the outcome of the iteration on the robot (5.1)
    "has_candidate": {  # P*: the six-legged choices always find one (4.2, 4.3), the five-legged may not (5)
        "choose_at_speed": (True,), "choose_slowdown": (True,), "choose_five": (False, True)},
}}
MAX_GUARDS = 12  # guards of one (state, trigger) tried together: 2**12 combinations at most


def leaves_under(spec) -> dict[str, list[str]]:
    """The leaves each state name stands for as a source (itself, or every leaf below a parent); "*": all."""
    out: dict[str, list[str]] = {}

    def walk(state) -> list[str]:
        out[state.name] = [state.name] if not state.children else [leaf for c in state.children for leaf in walk(c)]
        return out[state.name]

    out[ANY] = [leaf for s in spec.states for leaf in walk(s)]
    return out


def check_size(spec) -> None:
    """Refuse transitions that stand for more than MAX_PAIRS (leaf, dest) pairs (a file of a few kB can)."""
    under = leaves_under(spec)
    n = sum(len(under.get(s, ())) * len(t.dests) for t in spec.transitions for s in t.sources)
    if n > MAX_PAIRS:
        raise SpecError(spec.path, "transitions", f"the entries stand for {n} (state, destination) pairs; "
                                                  f"a machine has at most {MAX_PAIRS}")


def check_structure(spec) -> None:
    """Raise SpecError for the first structural problem of ``spec`` (a validated MachineSpec)."""
    _Structure(spec).check()


def _reaching(targets, edges: dict[str, set[str]]) -> set[str]:
    """The states from which ``edges`` (state -> successors) lead to one of ``targets``, targets included."""
    into: dict[str, list[str]] = {}
    for a, ds in edges.items():
        for d in ds:
            into.setdefault(d, []).append(a)
    seen, todo = set(targets), deque(targets)
    while todo:
        for a in into.get(todo.popleft(), ()):
            if a not in seen:
                seen.add(a)
                todo.append(a)
    return seen


class _Structure:
    def __init__(self, spec):
        self.spec = spec
        self.leaves = spec.leaves()
        self.leaves_of = leaves_under(spec)
        self.by_name = {s.name: s for s in spec.all_states()}
        self.key = {name: s.key for name, s in self.by_name.items()}
        self.final = set(spec.final)
        self.auto: dict[str, list] = {leaf: [] for leaf in self.leaves}  # leaf -> (entry, dest) of its automatic trigger
        for t, s, d in spec.pairs():
            for leaf in self.under(s):
                if spec.automatic.get(leaf) == t.trigger:
                    self.auto[leaf].append((t, d))

    def fail(self, key: str, problem: str):
        raise SpecError(self.spec.path, key, problem)

    def under(self, name: str) -> list[str]:
        return self.leaves_of.get(name, [])

    def automatic_edges(self, leaf: str):
        """(entry, dest) of each alternative of ``leaf``'s automatic trigger, in file order."""
        return self.auto[leaf]

    def check(self) -> None:
        self._no_way_out_but_everywhere()
        self._automatic_loops()
        self._unguarded_cycles()
        self._steps_are_recorded()
        self._safe_stops()
        self._guards_read_what_was_made()
        self._total()

    # -- a state left only by "*" ------------------------------------------------------------------

    def _no_way_out_but_everywhere(self) -> None:
        local: dict[str, set[str]] = {leaf: set() for leaf in self.leaves}
        everywhere = sorted({t.trigger for t in self.spec.transitions if t.sources == (ANY,)})
        for t, s, d in self.spec.pairs():
            if s != ANY:
                for leaf in self.under(s):
                    local[leaf].add(d)
        names = " or ".join(repr(n) for n in everywhere) or "nothing"
        for leaf in self.leaves:
            if leaf not in self.final and not local[leaf]:
                self.fail(self.key[leaf], f"state {leaf!r} has no way out but {names} (a transition from every "
                                          "state); give it a transition of its own or list it in machine.final")
        if not self.final:
            return
        reaches = _reaching(self.final, local)  # without a transition from every state
        for leaf in self.leaves:
            if leaf not in reaches:
                self.fail(self.key[leaf], f"state {leaf!r} cannot reach a final state "
                                          f"({', '.join(sorted(self.final))}) but by {names}")

    # -- automatic triggers that never stop -------------------------------------------------------

    def _automatic_loops(self) -> None:
        waiting = {leaf for leaf in self.leaves if self.spec.waiting(leaf)}
        ends = _reaching(waiting, {leaf: {d for _, d in self.auto[leaf]} for leaf in self.leaves})
        for leaf in self.leaves:
            if leaf not in ends:
                trigger = self.spec.automatic[leaf]
                self.fail(self.key[leaf], f"state {leaf!r} loops forever: its automatic trigger {trigger!r} and the "
                                          "ones after it never reach a state that waits for an external trigger")

    def _unguarded_cycles(self) -> None:
        edges = {leaf: [(t, d) for t, d in self.automatic_edges(leaf) if not t.conditions and not t.unless]
                 for leaf in self.leaves}
        colour: dict[str, int] = {}  # 1 on the current path, 2 done
        for start in self.leaves:
            if start in colour:
                continue
            colour[start], stack = 1, [(start, iter(edges[start]))]
            while stack:
                leaf, it = stack[-1]
                step = next(it, None)
                if step is None:
                    colour[leaf] = 2
                    stack.pop()
                    continue
                t, d = step
                if colour.get(d) == 1:
                    cycle = [n for n, _ in stack][[n for n, _ in stack].index(d):] + [d]
                    self.fail(f"{t.key}.trigger", "a cycle of automatic transitions without a guard loops forever: "
                                                  + " -> ".join(cycle))
                if d not in colour:
                    colour[d] = 1
                    stack.append((d, iter(edges[d])))

    # -- a step that records nothing ----------------------------------------------------------------

    def _actions_into(self, t, dest: str) -> set[str]:
        """The actions a transition runs on its way into ``dest`` (its own, and dest's and its parents' on_enter)."""
        parts = dest.split(SEPARATOR)
        entered = [self.by_name[SEPARATOR.join(parts[:i])] for i in range(1, len(parts) + 1)]
        return set(t.before) | set(t.after) | {a for s in entered for a in s.on_enter}

    def _steps_are_recorded(self) -> None:
        if self.spec.model not in STEP_RECORDED:
            return
        trigger, recording = STEP_RECORDED[self.spec.model]
        for t, s, d in self.spec.pairs():
            if t.trigger != trigger:
                continue
            done = bool(self._actions_into(t, d) & recording)
            seen, todo = {(d, done)}, deque([(d, done, [s, d])])
            while todo:
                leaf, done, path = todo.popleft()
                if self.spec.waiting(leaf):
                    if not done:
                        self.fail(f"{t.key}.trigger", f"{trigger!r} can return to {leaf!r} without recording a step "
                                                      f"(through {' -> '.join(path)}; none of "
                                                      f"{', '.join(sorted(recording))} runs)")
                    continue
                for e, nxt in self.automatic_edges(leaf):
                    now = done or bool(self._actions_into(e, nxt) & recording)
                    if (nxt, now) not in seen:
                        seen.add((nxt, now))
                        todo.append((nxt, now, path + [nxt]))

    # -- the safe stop on every path that stops the robot ---------------------------------------------

    def _paths(self, t, s: str, d: str, tracked: frozenset):
        """Every path the driver can take from the external pair (t, s, d) through automatic transitions:
        (entry, dest, the tracked actions run before the entry, on it and on entering dest, the path)."""
        ran = frozenset(self._actions_into(t, d) & tracked)
        seen, todo = {(d, ran)}, deque([(d, ran, [s, d])])
        yield t, d, frozenset(), ran, [s, d]
        while todo:
            leaf, ran, path = todo.popleft()
            for e, nxt in self.automatic_edges(leaf):
                now = ran | (self._actions_into(e, nxt) & tracked)
                yield e, nxt, ran, now, path + [nxt]
                if (nxt, now) not in seen:
                    seen.add((nxt, now))
                    todo.append((nxt, now, path + [nxt]))

    def _external_pairs(self):
        for t, s, d in self.spec.pairs():
            if t.trigger in self.spec.external:
                yield t, s, d

    def _safe_stops(self) -> None:
        if self.spec.model not in SAFE_STOP:
            return
        halt, stop = SAFE_STOP[self.spec.model]
        from_every = {leaf for t, s, _ in self.spec.pairs() if t.trigger == halt for leaf in self.under(s)}
        for leaf in self.leaves:
            if leaf not in from_every:
                self.fail(self.key[leaf], f"state {leaf!r} has no {halt!r} transition: the runtime stops the robot "
                                          f"by {halt!r} from any state (give it source = \"*\")")
        for t, s, d in self.spec.pairs():
            if t.trigger == halt and stop not in self._actions_into(t, d):
                self.fail(f"{t.key}.after", f"{halt!r} from {s!r} does not run {stop!r}: the robot would not be "
                                            "left in its safe stop")
        for first, s, d in self._external_pairs():
            for e, nxt, _, ran, path in self._paths(first, s, d, frozenset({stop})):
                if nxt in self.final and stop not in ran:
                    self.fail(f"{e.key}.after", f"the path {' -> '.join(path)} stops in {nxt!r} without "
                                                f"{stop!r}: the robot would not be left in its safe stop")

    # -- guards that read what an action makes ----------------------------------------------------------

    def _made(self) -> dict:
        return GUARD_MADE_BY.get(self.spec.model, {})

    def _guards_read_what_was_made(self) -> None:
        made = self._made()
        if not made:
            return
        tracked = frozenset(a for makers in made.values() for a in makers)
        for first, s, d in self._external_pairs():
            for e, nxt, before, _, path in self._paths(first, s, d, tracked):
                if e is first:
                    before = frozenset()
                for g in (*e.conditions, *e.unless):
                    if g in made and not set(made[g]) & before:
                        self.fail(f"{e.key}.conditions", f"guard {g!r} is read on the path {' -> '.join(path)} "
                                  f"before any of {', '.join(sorted(made[g]))} has run: there is nothing to read")

    # -- totality ------------------------------------------------------------------------------------

    def _total(self) -> None:
        """In every state, every event the runtime can raise there fits some alternative, whatever the guards'
        inputs (Totality); an automatic trigger is proved on every path of a step, with the values its guards
        can take after the actions that ran on the path (GUARD_MADE_BY)."""
        total = Totality(self.spec, self.leaves_of)
        if self.spec.model == "leg" and self.spec.registry.model_class is not None:
            total.leg_moves()
            return
        made = self._made()
        tracked = frozenset(a for makers in made.values() for a in makers)

        def values(ran: frozenset | None):
            if ran is None:
                return lambda g: (False, True)
            return lambda g: (tuple(sorted({v for a, vs in made[g].items() if a in ran for v in vs}))
                              if g in made else (False, True))

        for (leaf, trigger) in total.alternatives:
            if trigger in self.spec.external or self.spec.automatic.get(leaf) != trigger:
                total.cover(leaf, trigger, values(None))  # fired by the runtime: its inputs are anything
        visited = set()
        for first, s, d in self._external_pairs():
            for _, leaf, _, ran, path in self._paths(first, s, d, tracked):
                trigger = self.spec.automatic.get(leaf)
                if trigger is not None and (leaf, ran) not in visited:
                    visited.add((leaf, ran))
                    total.cover(leaf, trigger, values(ran), path)
        for leaf, trigger in self.spec.automatic.items():  # an automatic state no step reaches: anything
            if not any(v == leaf for v, _ in visited):
                total.cover(leaf, trigger, values(None))


class Totality:
    """Proof that a machine is total: in a state, for an event the runtime can raise there and every value
    the guards' inputs can take, some alternative's guards hold.

    A guard ranges over the values it is given (a free boolean unless it reads what an action made); a
    destination guard holds for the one destination the event commands. The leg machine's events are its
    moves: from leg-state s towards every leg-state t, at every speed under every landing rule, the move
    leg_move_name names (section 1), and ``place`` towards every t; its guards are evaluated as they are.
    """

    def __init__(self, spec, leaves_of: dict):
        self.spec, self.leaves_of = spec, leaves_of
        self.alternatives: dict[tuple[str, str], list] = {}
        for t, s, d in spec.pairs():
            for leaf in leaves_of.get(s, []):
                self.alternatives.setdefault((leaf, t.trigger), []).append((t, d))
        self.keys = {st.name: st.key for st in spec.all_states()}

    def fail(self, leaf: str, problem: str):
        raise SpecError(self.spec.path, self.keys[leaf], f"not total: in state {leaf!r}, {problem}")

    def cover(self, leaf: str, trigger: str, values, path=None) -> None:
        """Every combination of the guards' ``values(guard)`` fits an alternative of ``trigger`` from ``leaf``."""
        entries = self.spec.registry.entries
        alts = self.alternatives.get((leaf, trigger), [])
        guards = sorted({g for t, _ in alts for g in (*t.conditions, *t.unless) if not entries[g].selects_dest})
        if len(guards) > MAX_GUARDS:
            raise SpecError(self.spec.path, f"{alts[0][0].key}.conditions",
                            f"{len(guards)} guards decide {trigger!r} from {leaf!r}; at most {MAX_GUARDS}")
        selecting = any(entries[g].selects_dest for t, _ in alts for g in t.conditions)
        targets = sorted({d for _, d in alts}) if selecting else [None]
        for target in targets:
            for combination in itertools.product(*(values(g) for g in guards)):
                holds = dict(zip(guards, combination))
                if not any(self._fits(t, d, target, holds) for t, d in alts):
                    inputs = ", ".join(f"{g} {'true' if v else 'false'}" for g, v in holds.items()) or "no guard"
                    towards = f" towards {target!r}" if target is not None else ""
                    via = f" (reached by {' -> '.join(path)})" if path else ""
                    self.fail(leaf, f"{trigger!r}{towards} with {inputs} fits no alternative{via}")

    def _fits(self, t, dest: str, target, holds: dict) -> bool:
        entries = self.spec.registry.entries

        def value(g):
            return dest == target if entries[g].selects_dest else holds[g]

        return all(value(g) for g in t.conditions) and not any(value(g) for g in t.unless)

    def leg_moves(self) -> None:
        from fggrl.model.state import LEG_STATES, SPEEDS
        from fggrl.model.stepping import LANDING_RULES, leg_move_name

        model = self.spec.registry.model_class
        states = [str(x) for x in range(LEG_STATES)]
        sources = [leaf for leaf in self.spec.leaves() if leaf in states]  # the leg-states the legs are in
        for leaf, target, rule in itertools.product(sources, states, LANDING_RULES):
            events = [("place", None)]
            for v in SPEEDS:
                name = leg_move_name(int(leaf), int(target), v, rule)
                if name is not None:
                    events.append((name, v))
            leg = model.__new__(model)  # only its landing rule: the guards read nothing else of it
            leg.landing_rule = rule
            for trigger, v in events:
                if not any(self._leg_guards_hold(leg, t, leaf, d, trigger, target, v)
                           for t, d in self.alternatives.get((leaf, trigger), [])):
                    at = f" at v={v}" if v is not None else ""
                    self.fail(leaf, f"{trigger!r} towards {target!r}{at} (landing rule {rule!r}) fits no alternative")

    @staticmethod
    def _leg_guards_hold(leg, t, source: str, dest: str, trigger: str, target: str, v) -> bool:
        ev = SimpleNamespace(transition=SimpleNamespace(source=source, dest=dest), event=SimpleNamespace(name=trigger),
                             kwargs={"target": target, "v": v})
        return all(getattr(leg, g)(ev) for g in t.conditions) and not any(getattr(leg, g)(ev) for g in t.unless)
