"""Confirmation: the best screened trials of each level of departures, re-run on held-out seeds.

Replicate r of a confirmation runs ``confirmation_episodes`` episodes with run seed
``confirmation_seed + r``; the search file refuses confirmation seeds that are screening seeds, so
these episodes are ones the search never saw. Only confirmed figures are reported: the counts pooled
over the replicates, their 95% Wilson intervals, and the deviance per 1000 episodes (the mean of the
replicates', rescaled) with its standard error over the replicates. The overfit is the difference
between a trial's screening deviance and its confirmation deviance, both per 1000 episodes.
Results are kept in the study's user attributes, so a resumed search does not re-run them.
"""

from __future__ import annotations

import statistics

from fggrl.batch.stats import wilson
from fggrl.progress import Bar
from fggrl.search.objective import per_1000, summed_deviance
from fggrl.search.optimize import fully_screened, info
from fggrl.search.spec import SearchSpec
from fggrl.search.study import counts
from fggrl.signals import critical


def _key(spec: SearchSpec, name) -> str:
    return f"fggrl_confirmation:{name}:{spec.confirmation_seed}:{spec.replicates}x{spec.confirmation_episodes}"


def confirm_many(spec: SearchSpec, points: list[dict], pool) -> list[dict]:
    """The confirmation figures of several combinations of values of the space, run together."""
    n = spec.confirmation_episodes
    setups = [spec.base.setup(v) for v in points]
    reps: list[list] = [[] for _ in points]
    seeds = spec.confirmation_seeds()
    with Bar(len(seeds) * len(points) * n, "episodes", desc="confirmation") as bar:
        for seed in seeds:
            for j, tally in enumerate(pool.tallies(setups, n, seed)):
                c, mean = counts(tally)
                reps[j].append({"seed": seed, "success": c, "success_mean_margin": mean,
                                "deviance": summed_deviance(c, n, spec.figures)})
            bar.update(len(points) * n)
    out = []
    total = n * spec.replicates
    for values, replicates in zip(points, reps):
        pooled = {k: sum(r["success"][k] for r in replicates) for k in replicates[0]["success"]}
        pooled_mean = {k: sum(r["success_mean_margin"][k] for r in replicates)
                       for k in replicates[0]["success_mean_margin"]}
        devs = [per_1000(r["deviance"], n) for r in replicates]
        se = statistics.stdev(devs) / len(devs) ** 0.5 if len(devs) > 1 else 0.0
        out.append({
            "values": values, "episodes": total, "success": pooled,
            "rate": {k: c / total for k, c in pooled.items()},
            "ci95": {k: list(wilson(c, total)) for k, c in pooled.items()},
            "deviance_per_1000": statistics.fmean(devs), "deviance_se": se,
            "success_mean_margin": pooled_mean,
            "rate_mean_margin": {k: c / total for k, c in pooled_mean.items()},
            "replicates": replicates,
        })
    return out


def _cached(spec, study, pool, named: list[tuple[object, dict]]) -> dict:
    """Confirmations by name, from the study where it holds them, else run (together) and stored."""
    results = {name: study.user_attrs.get(_key(spec, name)) for name, _ in named}
    todo = [(name, values) for name, values in named if results[name] is None]
    if todo:
        for (name, _), r in zip(todo, confirm_many(spec, [v for _, v in todo], pool)):
            with critical():
                study.set_user_attr(_key(spec, name), r)
            results[name] = r
    return results


def confirm(spec: SearchSpec, study, pool) -> dict:
    """The best ``top`` fully screened trials of each level of departures, confirmed; the literal reading
    confirmed on the same seeds, as the reference. Returns every confirmed trial, best first."""
    by_level: dict[int, list] = {}
    for t in sorted(fully_screened(spec, study), key=lambda t: (t.values[0], t.number)):
        by_level.setdefault(len(info(t)["departures"]), []).append(t)
    chosen = [t for level in sorted(by_level) for t in by_level[level][:spec.top]]
    named = [(t.number, dict(t.params)) for t in chosen]
    literal = len(spec.literal) == len(spec.space)
    if literal:
        named.append(("literal", dict(spec.literal)))
    results = _cached(spec, study, pool, named) if named else {}
    out = []
    for t in chosen:
        r, a = results[t.number], info(t)
        screening = t.values[0]
        out.append({"trial": t.number, **r, "departures": a["departures"],
                    "screening": {"episodes": a["episodes"], "success": a["counts"], "deviance_per_1000": screening},
                    "overfit": {"deviance_per_1000": r["deviance_per_1000"] - screening}})
    out.sort(key=lambda r: (round(r["deviance_per_1000"], 6), len(r["departures"]), r["trial"]))
    reference = None
    if literal:
        reference = {**results["literal"], "departures": spec.departures(spec.literal)}
    return {"confirmed": out, "literal": reference}
