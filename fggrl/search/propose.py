"""Which points a batch tries: a constrained search for each level of departures.

The first ``startup_trials`` points are random with a given number of departures, level by level
(``stratified_point``): a uniform draw over the space would almost never make few departures, since
most keys have more departing values than faithful ones. After them, each slot of a batch takes one
level of the front in turn (slot s of the batch starting at trial h takes level (h + s) mod (most + 1))
and proposes a neighbour of that level's best trials: one of the level's three best, one or two of
its keys set to another value (a neighbour may change the level: that is how levels are reached
from their neighbours). A level that holds no trial yet gets a random point of its own. No point
is proposed twice: a neighbour already in the study or in the batch is redrawn.

Everything is drawn from ``numpy.random.default_rng([sampler seed, trial index])`` and reads only
the trials complete before the batch, so a batch is the same whatever the number of workers.
"""

from __future__ import annotations

import numpy as np

from fggrl.search.spec import SearchSpec

PARENTS = 3  # a level's best trials that its neighbours are drawn from
TRIES = 200  # redraws of a neighbour already tried, before a random point of the level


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


def _key(point: dict) -> tuple:
    return tuple(sorted((k, repr(v)) for k, v in point.items()))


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
        taken.add(_key(point))
        return point
    most = spec.max_departures()
    level = index % (most + 1)
    at_level = [(v, d, full) for v, d, full in held if len(spec.departures(v)) == level]
    ranked = sorted(at_level, key=lambda t: (not t[2], t[1]))[:PARENTS]  # fully screened first, then by fit
    for _ in range(TRIES):
        if ranked:
            point = neighbour(spec, ranked[int(rng.integers(len(ranked)))][0], rng)
        else:
            point = point_at_level(spec, level, rng)
        if _key(point) not in taken:
            break
    taken.add(_key(point))
    return point
