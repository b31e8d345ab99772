"""The machine compiler: a loaded and proved machine (fggrl.runtime.machines.MachineSpec) as plain arrays.

The supervisor becomes, per leaf state and trigger, its alternatives: the guards each requires and
refuses, the actions it runs (the machine's ``before_state_change`` and the transition's ``before``, the
states left and entered as the transitions library leaves and enters nested states, the transition's
``after``) and its destination; beside them each leaf's automatic trigger and the triggers the episode
runner fires. The leg machine becomes the table of the moves it allows: for each move the supervisor
commands, speed, leg-state and target, where the leg ends, or -1 (its guards are the registry's own,
evaluated here once for every input they can be given).

The machine is data for fggrl.kernel.interpreter, so any machine that passes load runs compiled, with
no code generated. What the interpreter cannot run is refused here in one line naming the file, the
entry and the state or trigger (a SpecError).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np

from fggrl.errors import SpecError
from fggrl.kernel import codes as c
from fggrl.runtime.names import ANY, SEPARATOR

LEG_STATES = tuple(str(s) for s in range(6))
MAX_ALTERNATIVES = 100_000  # (leaf, trigger) alternatives of one machine, at most; the shipped supervisor has 34


@dataclass(frozen=True)
class CompiledSupervisor:
    """The supervisor's tables (fggrl.kernel.interpreter reads them) and the names for messages."""

    path: str
    leaves: tuple[str, ...]
    triggers: tuple[str, ...]
    MI: np.ndarray  # int64[8]: codes.MI_*
    AUTO: np.ndarray  # int64[leaves]: each leaf's automatic trigger, -1 where the machine waits
    ALT_PTR: np.ndarray  # int64[leaves * triggers + 1]: cell (leaf, trigger) -> its alternatives
    ALT_DEST: np.ndarray  # int64[alternatives]
    GRD_PTR: np.ndarray  # int64[alternatives + 1] -> GRD_ID, GRD_WANT
    GRD_ID: np.ndarray  # guard ids (codes.GUARDS)
    GRD_WANT: np.ndarray  # 1: required (conditions), 0: refused (unless)
    ACT_PTR: np.ndarray  # int64[alternatives + 1] -> ACT_ID
    ACT_MID: np.ndarray  # int64[alternatives]: the first action after the state changed
    ACT_ID: np.ndarray  # action ids (codes.ACTIONS)
    parents: tuple[int, ...]  # each state's parent (-1: a top-level state), over ``states``
    states: tuple[str, ...]  # every state, parents included
    finals: tuple[str, ...]
    max_events: int  # events of one step, at most (a livelock is stopped past it)

    @property
    def arrays(self) -> tuple:
        return (self.MI, self.AUTO, self.ALT_PTR, self.ALT_DEST, self.GRD_PTR, self.GRD_ID, self.GRD_WANT,
                self.ACT_PTR, self.ACT_MID, self.ACT_ID)


@dataclass(frozen=True)
class CompiledMachines:
    """A leg machine and a supervisor, compiled; ``leg_moves(rule)`` is the leg's table under a landing rule."""

    leg: object  # the leg MachineSpec (its guards are evaluated per landing rule)
    supervisor: CompiledSupervisor
    _moves: dict = field(default_factory=dict, compare=False, repr=False)

    def leg_moves(self, rule: str) -> np.ndarray:
        moves = self._moves.get(rule)
        if moves is None:
            moves = self._moves[rule] = _leg_moves(self.leg, rule)
        return moves

    @property
    def leg_initial(self) -> int:
        return int(self.leg.initial)


def compile_machines(leg, supervisor) -> CompiledMachines:
    """Compile a loaded leg machine and supervisor (each as fggrl.runtime.machines.load_machine gives it)."""
    _check_leg(leg)
    return CompiledMachines(leg, compile_supervisor(supervisor))


# --- the supervisor ---------------------------------------------------------------------------------

def _path_of(name: str) -> list[str]:
    return name.split(SEPARATOR)


def _chain(spec, src: str, dst: str, states: dict) -> tuple[list[str], list[str]]:
    """The actions of leaving ``src`` and entering ``dst`` (leaves), as the transitions library runs them:
    up from the source to below the nearest common ancestor, then down to the destination; a transition to
    the state it leaves leaves and enters that state (not its parents)."""
    a, b = _path_of(src), _path_of(dst)
    common = 0
    while common < min(len(a), len(b)) and a[common] == b[common]:
        common += 1
    if common == len(b):  # reflexive
        common -= 1
    exits = [x for depth in range(len(a), common, -1) for x in states[SEPARATOR.join(a[:depth])].on_exit]
    enters = [x for depth in range(common + 1, len(b) + 1) for x in states[SEPARATOR.join(b[:depth])].on_enter]
    return exits, enters


def _ids(names, table: dict, spec, key: str, kind: str) -> list[int]:
    out = []
    for name in names:
        if name not in table:
            raise SpecError(spec.path, key, f"{kind} {name!r} has no compiled form (fggrl.kernel.codes)")
        out.append(table[name])
    return out


def _leaves_under(spec) -> dict[str, list[str]]:
    """The leaves each state stands for as a source (itself, or every leaf below a parent); "*": all."""
    out: dict[str, list[str]] = {}
    for s in reversed(spec.all_states()):  # children before their parents
        out[s.name] = [s.name] if not s.children else [x for ch in s.children for x in out[ch.name]]
    out[ANY] = [x for s in spec.states for x in out[s.name]]
    return out


def compile_supervisor(spec) -> CompiledSupervisor:
    """The supervisor MachineSpec as the interpreter's tables."""
    leaves = tuple(spec.leaves())
    leaf_id = {name: i for i, name in enumerate(leaves)}
    all_states = spec.all_states()
    states = {s.name: s for s in all_states}
    names = tuple(s.name for s in all_states)
    parents = tuple(names.index(n.rsplit(SEPARATOR, 1)[0]) if SEPARATOR in n else -1 for n in names)
    triggers = tuple(dict.fromkeys(t.trigger for t in spec.transitions))
    trigger_id = {name: i for i, name in enumerate(triggers)}
    for name in c.NEEDED_TRIGGERS:
        if name not in spec.external:
            raise SpecError(spec.path, "machine.external", f"the episode runner fires {name!r}: list it in "
                                                           f"machine.external, with a transition from where it waits")
    under = _leaves_under(spec)
    cells: dict[tuple[int, int], list] = {}
    for t in spec.transitions:  # the leaf's own transitions before its parents' (the library's order)
        for s in t.sources:
            for leaf in under[s]:
                depth = 0 if s == ANY else len(_path_of(s))
                for d in t.dests:
                    cells.setdefault((leaf_id[leaf], trigger_id[t.trigger]), []).append((-depth, t, d))
    n_alts = sum(map(len, cells.values()))
    if n_alts > MAX_ALTERNATIVES:
        raise SpecError(spec.path, "transitions", f"the machine compiles to {n_alts} alternatives; at most "
                                                  f"{MAX_ALTERNATIVES}")
    alt_ptr = np.zeros(len(leaves) * len(triggers) + 1, dtype=np.int64)
    dest, grd_ptr, grd_id, grd_want, act_ptr, act_mid, act_id = [], [0], [], [], [0], [], []
    for leaf in range(len(leaves)):
        for trig in range(len(triggers)):
            alts = sorted(cells.get((leaf, trig), []), key=lambda x: x[0])
            for _, t, d in alts:
                where = f"{t.key} (trigger {t.trigger!r} from {leaves[leaf]!r})"
                dest.append(leaf_id[d])
                grd_id += _ids(t.conditions, c.GUARDS, spec, f"{where}.conditions", "guard")
                grd_id += _ids(t.unless, c.GUARDS, spec, f"{where}.unless", "guard")
                grd_want += [1] * len(t.conditions) + [0] * len(t.unless)
                grd_ptr.append(len(grd_id))
                exits, enters = _chain(spec, leaves[leaf], d, states)
                act_id += _ids([*spec.before_state_change, *t.before, *exits], c.ACTIONS, spec, where, "action")
                act_mid.append(len(act_id))
                act_id += _ids([*enters, *t.after], c.ACTIONS, spec, where, "action")
                act_ptr.append(len(act_id))
            alt_ptr[leaf * len(triggers) + trig + 1] = len(dest)
    auto = np.array([trigger_id[spec.automatic[x]] if x in spec.automatic else -1 for x in leaves], dtype=np.int64)
    mi = np.zeros(8, dtype=np.int64)
    mi[c.MI_N_TRIGGERS], mi[c.MI_INITIAL] = len(triggers), leaf_id[spec.initial]
    for slot, name in zip((c.MI_START, c.MI_EPOCH, c.MI_STEP, c.MI_FINISH, c.MI_HALT), c.RUNNER_TRIGGERS):
        mi[slot] = trigger_id.get(name, -1)

    def ints(x) -> np.ndarray:
        return np.array(x, dtype=np.int64)

    return CompiledSupervisor(spec.path, leaves, triggers, mi, auto, alt_ptr, ints(dest), ints(grd_ptr), ints(grd_id),
                              ints(grd_want), ints(act_ptr), ints(act_mid), ints(act_id), parents, names,
                              tuple(spec.final), spec.max_events_per_step)


# --- the leg machine --------------------------------------------------------------------------------

def _check_leg(spec) -> None:
    states = [s.name for s in spec.all_states()]
    if sorted(states) != sorted(LEG_STATES):
        raise SpecError(spec.path, "states", "the leg machine's states are the leg-states 0..5, named 0 to 5 "
                                             f"(fggrl.runtime.leg reads them as numbers); got {', '.join(states)}")
    triggers = {t.trigger for t in spec.transitions}
    for move in c.LEG_MOVES:
        if move not in triggers or move not in spec.external:
            raise SpecError(spec.path, "machine.external", f"the supervisor commands the leg move {move!r}: "
                                                           "give it a transition and list it in machine.external")
    for t in spec.transitions:
        for g in (*t.conditions, *t.unless):
            if g not in c.LEG_GUARDS:
                raise SpecError(spec.path, f"{t.key}.conditions", f"guard {g!r} has no compiled form")


def _leg_moves(spec, rule: str) -> np.ndarray:
    """NEXT[move, v, s, target]: the leg-state a leg in ``s`` ends in when commanded ``move`` towards
    ``target`` at speed v (v = 0: a placement, fired without a speed), or -1 when no alternative's guards
    pass (fggrl.runtime.leg.Leg.move then raises MoveRefused). The guards are the leg model's own methods."""
    model = spec.registry.model_class
    leg = model.__new__(model)  # the guards read only its landing rule
    leg.landing_rule = rule
    out = np.full((len(c.LEG_MOVES), 5, 6, 6), -1, dtype=np.int64)
    alternatives: dict[tuple[str, str], list] = {}
    for t, s, d in spec.pairs():
        for leaf in (LEG_STATES if s == ANY else (s,)):
            alternatives.setdefault((leaf, t.trigger), []).append((t, d))
    for m, move in enumerate(c.LEG_MOVES):
        for v in range(5):
            speed = None if move == "place" else v
            if speed == 0:
                continue
            for s in LEG_STATES:
                for target in LEG_STATES:
                    for t, d in alternatives.get((s, move), []):
                        ev = SimpleNamespace(transition=SimpleNamespace(source=s, dest=d),
                                             event=SimpleNamespace(name=move), kwargs={"target": target, "v": speed})
                        if all(getattr(leg, g)(ev) for g in t.conditions) and \
                                not any(getattr(leg, g)(ev) for g in t.unless):
                            out[m, v, int(s), int(target)] = int(d)
                            break
            if speed is None:
                break  # a placement has one row, v = 0
    return out
