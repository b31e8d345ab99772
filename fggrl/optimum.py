"""The exact optimum of free gait generation: the best cyclic gait on the exact transition graph.

A gait at speed v is a cycle of states P(1) -> P(2) -> ... -> P(1), each move legal at v
(paper section 2, Fig. 1). Its quality is judged by the stability margins of the states it
enters, the quantity Eq. (1) rewards:

- ``min-margin``: the largest minimum margin a cycle can keep (a bottleneck cycle: the largest
  threshold t such that the states with margin >= t still contain a cycle); among the cycles
  that keep it, the one with the largest mean margin is reported;
- ``mean-margin``: the largest mean margin over a cycle (a maximum mean cycle, by Howard's policy
  iteration on the edge list).

A graph is a set of nodes (states) and, per leg, a 6x6 matrix of allowed leg moves; successor
sets are Cartesian products of per-leg options, so "some successor lies in S" is six small tensor
products over the 6x6x6x6x6x6 array (as in fggrl.model.tables), and the edge list is built by
expanding one leg at a time.

Three graphs are posed (``gait_graph``):
- six legs at v: the states good at v (SSRN, neither -1 nor -2; section 3.1) that are stable on the
  robot given, and legal moves at v ("fggrl" space), or every stable state ("model" space: what an
  agent free of the rule of neighbourhood may walk);
- five legs, "fggrl" space: the commands free state generation can output at v (good at v on six
  legs, section 5: the robot does not know a leg failed), judged by the margin with the failed leg;
- five legs, "model" space: every command of the working legs; the failed leg is held at one
  leg-state (0 when it is lifted, s when it is locked at support position s) whatever it is
  commanded. This answers "does a stable cycle exist at all".
A failed leg changes only the geometry: its foot is removed (lifted) or fixed at s (locked).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fggrl.errors import UsageError
from fggrl.model.geometry import EPS
from fggrl.model.state import DIGITS, LEG_STATES, LEGS, N_STATES, RETURN, decode
from fggrl.model.stepping import option_matrix
from fggrl.model.tables import SHAPE, Tables

OBJECTIVES = ("min-margin", "mean-margin")
SPACES = ("fggrl", "model")
_WEIGHTS = 6 ** np.arange(LEGS - 1, -1, -1)
MAX_POLICY_ITERATIONS = 10_000


def with_leg_held(code: np.ndarray | int, leg: int, leg_state: int):
    """The state(s) with leg ``leg`` (1..6) replaced by ``leg_state``."""
    w = int(_WEIGHTS[leg - 1])
    digit = (np.asarray(code) // w) % LEG_STATES
    return code + (leg_state - digit) * w


def failed_leg_margins(tables: Tables, leg: int, held: int = RETURN) -> np.ndarray:
    """Margins of every commanded state when ``leg`` stands at ``held`` whatever it is commanded.

    ``held`` = 0: the leg is lifted (deficient, it never supports; section 5). ``held`` = s in 1..5:
    the leg is locked with its foot at support position s relative to the body.
    """
    return tables.margin[with_leg_held(np.arange(N_STATES), leg, held)]


@dataclass(frozen=True)
class Graph:
    """Nodes (a mask over all states), per-leg allowed moves, and a weight (margin) per node."""

    nodes: np.ndarray  # bool[N_STATES]
    leg_moves: tuple[np.ndarray, ...]  # six 6x6 0/1 matrices: M[x, y] = 1 if the leg may go x -> y
    weight: np.ndarray  # float[N_STATES], the margin of a state (cm)
    speed: int
    description: str

    def _apply(self, member: np.ndarray, transpose: bool) -> np.ndarray:
        t = member.astype(np.int64).reshape(SHAPE)
        for axis, m in enumerate(self.leg_moves):
            t = np.moveaxis(np.tensordot(m.T if transpose else m, t, axes=([1], [axis])), 0, axis)
        return t.reshape(N_STATES) > 0

    def has_successor_in(self, member: np.ndarray) -> np.ndarray:
        return self._apply(member, transpose=False)

    def has_predecessor_in(self, member: np.ndarray) -> np.ndarray:
        return self._apply(member, transpose=True)

    def cyclic_core(self, member: np.ndarray) -> np.ndarray:
        """The states of ``member`` with an endless walk inside it forwards and backwards; it is empty
        exactly when the subgraph has no cycle, and every cycle of the subgraph lies in it."""
        cur = member & self.nodes
        while True:
            nxt = cur & self.has_successor_in(cur) & self.has_predecessor_in(cur)
            if (nxt == cur).all():
                return cur
            cur = nxt

    def edges(self, member: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Every edge (src, dst) with both ends in ``member``, sorted by src."""
        src = np.flatnonzero(member)
        dst = np.zeros_like(src)
        for leg, m in enumerate(self.leg_moves):
            counts = m.sum(axis=1)
            targets = np.argsort(-m, axis=1, kind="stable")  # row x: its allowed targets first
            d = DIGITS[src, leg]
            n = counts[d]
            src, dst, d = np.repeat(src, n), np.repeat(dst, n), np.repeat(d, n)
            k = np.arange(len(src)) - np.repeat(np.cumsum(n) - n, n)
            dst = dst + targets[d, k] * _WEIGHTS[leg]
        keep = member[dst]
        return src[keep], dst[keep]

    def is_move(self, p: int, q: int) -> bool:
        return all(self.leg_moves[i][a, b] for i, (a, b) in enumerate(zip(decode(p), decode(q))))


def gait_graph(tables: Tables, speed: int, deficient: int = 0, held: int = RETURN,
               space: str = "fggrl") -> Graph:
    """The graph of stable gaits at ``speed`` on six legs, or with leg ``deficient`` failed (module doc)."""
    if space not in SPACES:
        raise UsageError(f"unknown space {space!r} (expected one of: {', '.join(SPACES)})")
    moves = option_matrix(speed, tables.rule)
    if not deficient:
        if space == "fggrl":  # good at v is the rule of neighbourhood's; stable is the robot's (Theorem 1 links
            # them for the paper's robot only: an edited robot may have good states that do not stand)
            return Graph(tables.speeds[speed].good & tables.stable, (moves,) * LEGS, tables.margin, speed,
                         f"six legs at v={speed}: states good at v and stable, legal moves at v")
        return Graph(tables.stable.copy(), (moves,) * LEGS, tables.margin, speed,
                     f"six legs at v={speed}: stable states, legal moves at v")
    margin = failed_leg_margins(tables, deficient, held)
    with np.errstate(invalid="ignore"):
        stable = margin >= tables.robot.stable_floor_cm
    how = "lifted" if held == RETURN else f"locked at {held}"
    if space == "fggrl":
        return Graph(tables.speeds[speed].good & stable, (moves,) * LEGS, margin, speed,
                     f"leg {deficient} {how}, v={speed}: commands good at v on six legs, stable on five")
    held_only = np.zeros((LEG_STATES, LEG_STATES), dtype=np.int64)
    held_only[held, held] = 1
    legs = tuple(held_only if i == deficient - 1 else moves for i in range(LEGS))
    on_held = (DIGITS[:, deficient - 1] == held)
    return Graph(on_held & stable, legs, margin, speed,
                 f"leg {deficient} {how}, v={speed}: every legal move of the other legs, stable states")


# --- maximum mean cycle (Howard's policy iteration) ---------------------------------------------

def _follow(nxt: np.ndarray, steps: int) -> np.ndarray:
    """``nxt`` applied at least ``steps`` times, by doubling."""
    f, k = nxt.copy(), 1
    while k < steps:
        f, k = f[f], k * 2
    return f


def max_mean_cycle(graph: Graph, member: np.ndarray) -> tuple[float, list[int]] | None:
    """The largest mean node weight over the cycles inside ``member``, and one such cycle."""
    core = graph.cyclic_core(member)
    if not core.any():
        return None
    src, dst = graph.edges(core)
    nodes = np.flatnonzero(core)
    index = np.full(N_STATES, -1, dtype=np.int64)
    index[nodes] = np.arange(len(nodes))
    s, d = index[src], index[dst]
    wn = graph.weight[nodes].astype(float)
    we = wn[d]
    starts = np.flatnonzero(np.r_[True, s[1:] != s[:-1]])  # every core node has an out-edge
    n = len(nodes)
    pi = d[starts].copy()  # first edge of each node
    tol = 1e-9
    for _ in range(MAX_POLICY_ITERATIONS):
        eta, h = _bias_and_gain(pi, wn)
        # improve the gain first
        cand = eta[d]
        best = np.maximum.reduceat(cand, starts)
        better = best > eta + tol
        if better.any():
            choice = _first_argmax(cand, best[s], s, n, tol)
            pi = np.where(better, d[choice], pi)
            continue
        val = np.where(eta[d] >= eta[s] - tol, we - eta[s] + h[d], -np.inf)
        best = np.maximum.reduceat(val, starts)
        better = best > h + tol
        if not better.any():
            break
        choice = _first_argmax(val, best[s], s, n, tol)
        pi = np.where(better, d[choice], pi)
    else:  # pragma: no cover - policy iteration terminates; this guards an endless loop
        raise RuntimeError("policy iteration did not converge")
    x = int(_follow(pi, n)[int(np.argmax(eta))])  # onto the best cycle
    cycle = [x]
    y = int(pi[x])
    while y != x:
        cycle.append(y)
        y = int(pi[y])
    codes = [int(nodes[i]) for i in cycle]
    return float(np.mean(graph.weight[codes])), codes


def _first_argmax(val: np.ndarray, best_of_src: np.ndarray, s: np.ndarray, n: int, tol: float) -> np.ndarray:
    """For each node, the index of its first edge whose value reaches the node's best."""
    hit = np.flatnonzero(val >= best_of_src - tol)
    first = np.full(n, -1, dtype=np.int64)
    uniq, at = np.unique(s[hit], return_index=True)
    first[uniq] = hit[at]
    return np.where(first < 0, 0, first)


def _bias_and_gain(pi: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Value determination for the policy ``pi`` (node -> node; the edge x -> pi[x] weighs w[pi[x]]):
    the gain eta (the mean weight of the cycle a node ends in) and the bias h, 0 at the smallest
    node of each cycle, h(x) = w[pi[x]] - eta + h(pi[x]) elsewhere. All by pointer doubling."""
    n = len(pi)
    idx = np.arange(n)
    landed = _follow(pi, n)  # every node walked onto its cycle
    on_cycle = np.zeros(n, dtype=bool)
    on_cycle[landed] = True
    label = np.where(on_cycle, idx, n)  # each cycle is labelled by its smallest node
    f, k = pi.copy(), 1
    while k < n:
        label = np.minimum(label, label[f])
        f, k = f[f], k * 2
    cyc = np.flatnonzero(on_cycle)
    length = np.bincount(label[cyc], minlength=n + 1)
    total = np.bincount(label[cyc], weights=w[pi[cyc]], minlength=n + 1)
    reach = label[landed]
    eta = total[reach] / length[reach]
    ref = on_cycle & (label == idx)
    g = np.where(ref, idx, pi)  # the reference node absorbs, with nothing to add
    h = np.where(ref, 0.0, w[pi] - eta)
    k = 1
    while k < n:
        h, g, k = h + h[g], g[g], k * 2
    return eta, h


# --- the optimum ---------------------------------------------------------------------------------

@dataclass(frozen=True)
class Optimum:
    """The best cycle for one objective on one graph."""

    objective: str
    value: float  # cm: the cycle's minimum (min-margin) or mean (mean-margin) margin
    cycle: tuple[int, ...]  # state codes in walking order, from the smallest code
    speed: int
    description: str
    cyclic_states: int  # states on or between stable cycles (the cyclic core of the graph)
    margins: tuple[float, ...]  # the margin of each state of the cycle

    @property
    def min_margin(self) -> float:
        return min(self.margins)

    @property
    def mean_margin(self) -> float:
        return sum(self.margins) / len(self.margins)


def _rotated(codes: list[int]) -> tuple[int, ...]:
    i = codes.index(min(codes))
    return tuple(codes[i:] + codes[:i])


def best_cycle(graph: Graph, objective: str) -> Optimum | None:
    """The optimum of ``objective`` on ``graph``, or None when the graph has no cycle at all."""
    if objective not in OBJECTIVES:
        raise UsageError(f"unknown objective {objective!r} (expected one of: {', '.join(OBJECTIVES)})")
    core = graph.cyclic_core(graph.nodes)
    if not core.any():
        return None
    member = core
    if objective == "min-margin":  # the largest threshold whose states still hold a cycle
        levels = np.unique(graph.weight[core])
        lo, hi = 0, len(levels) - 1  # levels[lo] always holds a cycle
        while lo < hi:
            mid = (lo + hi + 1) // 2
            if graph.cyclic_core(core & (graph.weight >= levels[mid] - EPS)).any():
                lo = mid
            else:
                hi = mid - 1
        member = core & (graph.weight >= levels[lo] - EPS)
    found = max_mean_cycle(graph, member)
    assert found is not None  # member holds a cycle by construction
    mean, codes = found
    cycle = _rotated(codes)
    margins = tuple(float(graph.weight[c]) for c in cycle)
    value = min(margins) if objective == "min-margin" else mean
    return Optimum(objective, value, cycle, graph.speed, graph.description, int(core.sum()), margins)
