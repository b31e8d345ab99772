"""Which points a batch tries: a constrained search for each level of departures.

The first ``startup_trials`` points are random with a given number of departures, level by level
(``stratified_point``): a uniform draw over the space would almost never make few departures, since
most keys have more departing values than faithful ones. After them, each slot of a batch takes one
level of the front in turn (slot s of the batch starting at trial h takes level (h + s) mod (most + 1))
and proposes a neighbour of that level's best trial: the best with one key set to another value, the
untried ones of its neighbourhood in a seeded order, so that the whole neighbourhood of a level's best
is tried before any point farther away (a local search for each level), and its knock-outs first: the
neighbours with a departure put back to the text's value, so a departure the fit does not need is
found before the rest (a point one level down, as good). Other neighbours may add a departure. When the
best's neighbourhood is all tried, the level's next best takes its place, up to its three best; past
them a neighbour changes one or two keys at random. A level that holds no trial yet gets a random
point of its own. No point is proposed twice.

Everything is drawn from ``numpy.random.default_rng([sampler seed, trial index])`` and reads only
the trials complete before the batch, so a batch is the same whatever the number of workers.
"""

from __future__ import annotations

import numpy as np

from fggrl.search.spec import SearchSpec

PARENTS = 3  # a level's best trials whose neighbourhoods are tried in turn
TRIES = 200  # redraws of a farther neighbour already tried, before a random point of the level


def _departing(spec: SearchSpec) -> list[str]:
    return [k for k in spec.space if any(g.grade == "departure" for g in spec.grades[k].values())]


def point_at_level(spec: SearchSpec, level: int, rng) -> dict:
    """A random point with ``level`` departures."""
    departing = _departing(spec)
    chosen = {departing[j] for j in rng.choice(len(departing), size=level, replace=False)}
    point = {}
    for k, values in spec.space.items():
        pool = values
        if k in departing:
            pool = [v for v in values if (spec.grades[k][v].grade == "departure") == (k in chosen)]
        point[k] = pool[int(rng.integers(len(pool)))]
    return point


def stratified_point(spec: SearchSpec, index: int) -> dict:
    """Startup trial ``index``: a random point with ``index mod (most + 1)`` departures."""
    return point_at_level(spec, index % (spec.max_departures() + 1), np.random.default_rng([spec.sampler_seed, index]))


def point_key(point: dict) -> tuple:
    """A point as a hashable key, the same for equal points (the study's trials and the proposals)."""
    return tuple(sorted((k, repr(v)) for k, v in point.items()))


def neighbourhood(spec: SearchSpec, parent: dict) -> list[dict]:
    """Every point one key away from ``parent``, in the space's order."""
    out = []
    for k, values in spec.space.items():
        for v in values:
            if v != parent[k]:
                out.append({**parent, k: v})
    return out


def neighbour(spec: SearchSpec, parent: dict, rng) -> dict:
    child = dict(parent)
    keys = [k for k in spec.space if len(spec.space[k]) > 1]
    for j in rng.choice(len(keys), size=min(len(keys), 1 + int(rng.random() < 0.4)), replace=False):
        k = keys[j]
        others = [v for v in spec.space[k] if v != child[k]]
        child[k] = others[int(rng.integers(len(others)))]
    return child


def propose(spec: SearchSpec, index: int, held: list[tuple[dict, float, bool]], taken: set) -> dict:
    """The point of trial ``index``. ``held``: (values, deviance, ran every rung) of the complete trials;
    ``taken``: the keys of every point tried or proposed (updated here)."""
    rng = np.random.default_rng([spec.sampler_seed, index])
    if index < spec.startup_trials:
        point = stratified_point(spec, index)
        taken.add(point_key(point))
        return point
    most = spec.max_departures()
    level = index % (most + 1)
    at_level = [(v, d, full) for v, d, full in held if len(spec.departures(v)) == level]
    ranked = sorted(at_level, key=lambda t: (not t[2], t[1]))[:PARENTS]  # fully screened first, then by fit
    for parent, _, _ in ranked:  # the nearest untried point first, its knock-outs before the rest
        near = neighbourhood(spec, parent)
        order = rng.permutation(len(near))
        fewer = len(spec.departures(parent))
        order = sorted(order, key=lambda j: len(spec.departures(near[j])) >= fewer)  # (stable: seeded within)
        for j in order:
            if point_key(near[j]) not in taken:
                taken.add(point_key(near[j]))
                return near[j]
    for _ in range(TRIES):
        if ranked:
            point = neighbour(spec, ranked[int(rng.integers(len(ranked)))][0], rng)
        else:
            point = point_at_level(spec, level, rng)
        if point_key(point) not in taken:
            break
    taken.add(point_key(point))
    return point
