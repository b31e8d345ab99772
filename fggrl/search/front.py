"""The front of fit against departures, and the rule that picks the shipped profile from it.

For each number of departures d from 0 to the most the space allows, the front holds the best
confirmed trial with exactly d departures (none where the study holds no fully screened trial with d).

The rule: the profile is the front's entry with the fewest departures whose confirmed fit is within
noise of the best entry's. "Within noise" is a deviance per 1000 episodes at most
``NOISE_SE`` standard errors above the best's, the standard error of the difference being
sqrt(se_best^2 + se_entry^2), each se taken over the confirmation's replicates.
"""

from __future__ import annotations

import math

NOISE_SE = 2.0

RULE = ("the front's entry with the fewest departures whose confirmed deviance per 1000 episodes is at most "
        f"{NOISE_SE:g} standard errors of the difference above the best entry's (each standard error over the "
        "confirmation's replicates)")


def entry(c: dict, figures) -> dict:
    return {
        "count": len(c["departures"]), "departures": c["departures"], "trial": c["trial"], "readings": c["values"],
        "confirmed": {k: {"per_1000": round(1000 * c["rate"][k], 1),
                          "ci95": [round(1000 * x, 1) for x in c["ci95"][k]]} for k in figures},
        "deviance": round(c["deviance_per_1000"], 2), "deviance_se": round(c["deviance_se"], 2),
        "screening_deviance": round(c["screening"]["deviance_per_1000"], 2),
        "episodes": c["episodes"],
    }


def front(confirmed: list[dict], most: int, figures) -> list[dict]:
    """One entry per number of departures 0..most: the best confirmed trial there, or an empty one."""
    best: dict[int, dict] = {}
    for c in confirmed:  # best confirmed first
        best.setdefault(len(c["departures"]), c)
    return [entry(best[d], figures) if d in best else {"count": d, "departures": None, "trial": None}
            for d in range(most + 1)]


def best_entry(entries: list[dict]) -> dict | None:
    held = [e for e in entries if e["trial"] is not None]
    return min(held, key=lambda e: (e["deviance"], e["count"])) if held else None


def within_noise(e: dict, best: dict) -> bool:
    band = NOISE_SE * math.sqrt(e["deviance_se"] ** 2 + best["deviance_se"] ** 2)
    return e["deviance"] <= best["deviance"] + band


def profile_entry(entries: list[dict]) -> dict | None:
    """The rule's choice: the fewest departures within noise of the best."""
    best = best_entry(entries)
    if best is None:
        return None
    return next(e for e in entries if e["trial"] is not None and within_noise(e, best))
