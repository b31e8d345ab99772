"""Which parts of the reading matter: an ANOVA-style share of the variance of the trials' deviance.

Every trial, stopped at a rung or not, has its deviance per 1000 episodes at the first rung (the
same episodes for all), so
that is the response. For a key, its main effect is eta^2 = SS_between / SS_total over the groups of
its values; a pair's interaction is what the cells of the pair explain beyond the two main effects,
eta^2(a x b) - eta^2(a) - eta^2(b). The sampler does not draw values uniformly (TPE draws the
promising ones more), so the shares are descriptive of the trials run, not a designed experiment.
"""

from __future__ import annotations

import itertools
import statistics


def _eta2(groups: dict, ys_total: float, mean: float) -> float:
    between = sum(len(v) * (statistics.fmean(v) - mean) ** 2 for v in groups.values())
    return between / ys_total if ys_total > 0 else 0.0


def effects(rows: list[tuple[dict, float]], keys: list[str], top_pairs: int = 8) -> dict:
    """``rows`` are (values, response) pairs. Main effects per key with the mean response per value;
    the strongest pairwise interactions."""
    if len(rows) < 3:
        return {"trials": len(rows), "main": {}, "interactions": []}
    ys = [y for _, y in rows]
    mean = statistics.fmean(ys)
    total = sum((y - mean) ** 2 for y in ys)

    def grouped(key_fn) -> dict:
        g: dict = {}
        for values, y in rows:
            g.setdefault(key_fn(values), []).append(y)
        return g

    main = {}
    for k in keys:
        g = grouped(lambda v, k=k: v.get(k))
        main[k] = {"eta2": _eta2(g, total, mean),
                   "mean_by_value": {str(v): {"mean": statistics.fmean(y), "trials": len(y)} for v, y in g.items()}}
    pairs = []
    for a, b in itertools.combinations(keys, 2):
        g = grouped(lambda v, a=a, b=b: (v.get(a), v.get(b)))
        extra = _eta2(g, total, mean) - main[a]["eta2"] - main[b]["eta2"]
        pairs.append({"keys": [a, b], "eta2": max(0.0, extra)})
    pairs.sort(key=lambda p: -p["eta2"])
    ranked = dict(sorted(main.items(), key=lambda kv: -kv[1]["eta2"]))
    return {"trials": len(rows), "response": "deviance at the first rung", "main": ranked,
            "interactions": pairs[:top_pairs]}


def study_effects(study, spec) -> dict:
    from fggrl.search.optimize import complete, info

    step = str(spec.rungs[0])
    rows = [(t.params, info(t)["rungs"][step]) for t in complete(study)
            if "duplicate_of" not in info(t) and step in info(t).get("rungs", {})]
    return effects(rows, list(spec.space))
