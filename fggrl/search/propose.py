"""Which points a batch tries: a constrained search for each level of departures.

The first ``startup_trials`` points are random with a given number of departures, level by level
(``stratified_point``): a uniform draw over the space would almost never make few departures, since
most keys have more departing values than faithful ones. After them, each slot of a batch takes one
level of the front in turn (slot s of the batch starting at trial h takes level (h + s) mod (most + 1))
and proposes a point with exactly that many departures, a neighbour of one of the three best trials
of that level or of the levels beside it (``move_to_level``): from the level below, one departure
more; from the level above, one put back to the text; from the level itself, a departure exchanged
for another; and half the time one more change that keeps the level (a reading). A level with no
trial near it gets a random point of its own. No point is proposed twice: a neighbour already in
the study or in the batch is redrawn.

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


def _departs(spec: SearchSpec, key: str, value) -> bool:
    return spec.grades[key][value].grade == "departure"


def move_to_level(spec: SearchSpec, parent: dict, level: int, rng) -> dict:
    """A neighbour of ``parent`` with exactly ``level`` departures: from a parent one level below, one
    more departure; from one above, one departure put back to a faithful value; from the same level,
    a departure exchanged for another or a reading changed. Then, half the time, one more key that
    keeps the level (a reading, or another departing value of a departing key)."""
    child = dict(parent)
    departing = _departing(spec)
    now = [k for k in departing if _departs(spec, k, child[k])]
    faithful = [k for k in departing if k not in now]

    def set_random(k, departs: bool):
        pool = [v for v in spec.space[k] if _departs(spec, k, v) == departs and v != child[k]]
        if pool:
            child[k] = pool[int(rng.integers(len(pool)))]

    if len(now) < level and faithful:
        set_random(faithful[int(rng.integers(len(faithful)))], True)
    elif len(now) > level and now:
        set_random(now[int(rng.integers(len(now)))], False)
    elif now and faithful and rng.random() < 0.5:
        set_random(now[int(rng.integers(len(now)))], False)
        set_random(faithful[int(rng.integers(len(faithful)))], True)
    if child == parent or rng.random() < 0.5:  # a change that keeps the level
        now = [k for k in departing if _departs(spec, k, child[k])]
        keepers = [k for k in spec.space if len(spec.space[k]) > 1 and
                   sum(_departs(spec, k, v) == _departs(spec, k, child[k]) for v in spec.space[k]) > 1]
        if keepers:
            k = keepers[int(rng.integers(len(keepers)))]
            set_random(k, _departs(spec, k, child[k]))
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
    near = [(v, d, full) for v, d, full in held if abs(len(spec.departures(v)) - level) <= 1]
    best = {}
    for v, d, full in sorted(near, key=lambda t: (not t[2], t[1])):  # fully screened first, then by fit
        best.setdefault(len(spec.departures(v)), []).append(v)
    parents = [v for lv in sorted(best) for v in best[lv][:PARENTS]]
    for _ in range(TRIES):
        if parents:
            point = move_to_level(spec, parents[int(rng.integers(len(parents)))], level, rng)
        else:
            point = point_at_level(spec, level, rng)
        if _key(point) not in taken:
            break
    taken.add(_key(point))
    return point
