"""Fault tolerance beyond the rear legs: each leg lifted, or locked at each support position.

For every failure (a leg lifted: it never supports, section 5; or locked with its foot at support
position s and dragged along, still bearing weight), at the five-legged speed of the learning spec
(v = 1, section 5):
- which stable cycles exist at all (``fggrl.optimum``: the model space, every legal move of the
  working legs) and within what free state generation can command (the fggrl space): the best
  minimum and mean margins, and how many states lie on stable cycles;
- the classic gaits with that leg failed (``fggrl.agents.classic``): stable or not, their margins;
- what FGGRL learns in Table 1 with that leg failing in epoch E (section 6), through the one
  adapter ``fggrl.agents.fggrl_agent.fggrl_episode``.
A locked leg that stays planted admits no move of the model at all (it can neither retract nor
lift), so the robot cannot advance: that reading has no gait, and is not tabulated.
"""

from __future__ import annotations

import statistics

import numpy as np

from fggrl.agents.classic import classic_gaits
from fggrl.model.state import LEGS, fmt
from fggrl.optimum import best_cycle, failed_leg_margins, gait_graph

POSITIONS = (1, 2, 3, 4, 5)


def exact(tables, leg: int, held: int, speed: int = 1) -> dict:
    out = {}
    for space in ("model", "fggrl"):
        g = gait_graph(tables, speed, leg, held, space)
        lo, mean = best_cycle(g, "min-margin"), best_cycle(g, "mean-margin")
        out[space] = {"exists": lo is not None,
                      "cyclic_states": 0 if lo is None else lo.cyclic_states,
                      "best_min_margin": None if lo is None else lo.value,
                      "best_mean_margin": None if mean is None else mean.value,
                      "min_margin_cycle": [] if lo is None else [fmt(c, "dash", [leg]) for c in lo.cycle],
                      "mean_margin_cycle": [] if mean is None else [fmt(c, "dash", [leg]) for c in mean.cycle]}
    return out


def classic(tables, leg: int, held: int, speed: int = 1) -> dict:
    margins = failed_leg_margins(tables, leg, held)
    out = {}
    for name, cycle in classic_gaits(leg, speed).items():
        ms = [None if np.isnan(margins[c]) else float(margins[c]) for c in cycle]
        ok = all(m is not None and m >= tables.robot.stable_floor_cm for m in ms)
        out[name] = {"stable": ok, "margins": ms, "cycle": [fmt(c, "dash", [leg]) for c in cycle],
                     "min_margin": None if None in ms else min(ms)}
    return out


def _episodes(job) -> list:
    """Worker: FGGRL episodes ``start ..`` of Table 1 with ``leg`` failing in epoch E, its foot at ``held``."""
    from fggrl.agents.fggrl_agent import failing_leg_setup, fggrl_episode
    from fggrl.batch.summary import summarize

    base, leg, held, start, seeds = job
    setup = failing_leg_setup(base, leg)
    return [summarize(fggrl_episode(setup, s, start + i, held), setup, start + i) for i, s in enumerate(seeds)]


def fggrl_learns(base, configs, episodes: int, seed: int, jobs: int) -> dict:
    """For each (leg, held): epoch E's successes over ``episodes`` episodes and the cycles learned."""
    from fggrl.batch.runner import worker_pool
    from fggrl.batch.stats import wilson
    from fggrl.progress import track
    from fggrl.rng import episode_seeds

    tables = base.tables
    five_epoch = next(e.name for e in base.experiment.epochs if e.deficient_legs)
    seeds = episode_seeds(seed, episodes)
    size = 25
    work = [(base, leg, held, s, tuple(seeds[s:s + size])) for leg, held in configs
            for s in range(0, episodes, size)]
    total = sum(len(w[-1]) for w in work)
    if jobs > 1:
        with worker_pool(jobs, method="fork") as pool:
            done = list(track(pool.map(_episodes, work), total, "episodes", desc="faults: FGGRL", size=len))
    else:
        done = list(track((_episodes(w) for w in work), total, "episodes", desc="faults: FGGRL", size=len))
    by_config: dict = {}
    for (_, leg, held, _, _), summaries in zip(work, done):
        by_config.setdefault((leg, held), []).extend(summaries)
    out = {}
    for (leg, held), summaries in by_config.items():
        margins = failed_leg_margins(tables, leg, held)
        cycles = [s.five[five_epoch].cycle for s in summaries if s.five[five_epoch].cycle]
        means = [float(np.mean(margins[list(c)])) for c in cycles]
        mins = [float(np.min(margins[list(c)])) for c in cycles]
        wins = sum(s.success[five_epoch] for s in summaries)
        out[(leg, held)] = {
            "episodes": episodes, "E_success": wins, "E_ci95": list(wilson(wins, episodes)),
            "cycles_learned": len(cycles),
            "distinct_cycles": len({tuple(fmt(q, "dash", [leg]) for q in c) for c in cycles}),
            "learned_min_margin_mean": statistics.fmean(mins) if mins else None,
            "learned_mean_margin_mean": statistics.fmean(means) if means else None,
            "learned_best_mean_margin": max(means) if means else None,
            "falls_per_episode": statistics.fmean(s.five[five_epoch].falls for s in summaries),
            "never_fell": sum(s.five[five_epoch].falls == 0 for s in summaries),
            "stable_tail": sum(s.five[five_epoch].tail_falls == 0 and s.five[five_epoch].tail_resets == 0
                               for s in summaries)}
    return out


def run_faults(setup, episodes: int, seed: int, jobs: int, locked_episodes: int | None = None) -> dict:
    """The whole table for ``setup``'s specs: exact cycles and classic gaits for every failure; FGGRL
    with ``episodes`` episodes per lifted leg and ``locked_episodes`` (default: the same) per locked
    leg and position."""
    from fggrl.errors import UsageError

    locked_episodes = episodes if locked_episodes is None else locked_episodes
    if episodes < 0 or locked_episodes < 0 or jobs < 1:
        raise UsageError("--episodes and --locked-episodes must be at least 0, --jobs at least 1")
    tables, speed = setup.tables, setup.learning.five_speed
    learned = {}
    if episodes > 0:
        learned.update(fggrl_learns(setup, [(leg, 0) for leg in range(1, LEGS + 1)], episodes, seed, jobs))
    if locked_episodes > 0:
        learned.update(fggrl_learns(setup, [(leg, s) for leg in range(1, LEGS + 1) for s in POSITIONS],
                                    locked_episodes, seed, jobs))
    from fggrl.progress import track

    failures = [(leg, held) for leg in range(1, LEGS + 1) for held in (0,) + POSITIONS]
    rows = list(track(({"leg": leg, "failure": "lifted" if held == 0 else f"locked at {held}",
                        "exact": exact(tables, leg, held, speed), "classic": classic(tables, leg, held, speed),
                        "fggrl": learned.get((leg, held))} for leg, held in failures),
                      len(failures), "failures", desc="faults: exact optima"))
    return {"speed": speed, "episodes": episodes, "locked_episodes": locked_episodes, "seed": seed,
            "specs": dict(setup.paths), "rows": rows}


def _num(x, fmt_="{:g}") -> str:
    return "-" if x is None else fmt_.format(x)


def format_report(result: dict) -> str:
    lines = [f"five-legged cycles at v={result['speed']}: best min / mean margin (cm), states on stable cycles; "
             "classic gaits' min margin (* stable); FGGRL over Table 1 episodes with the leg failing in E: "
             "E successes, episodes whose last 10 steps neither fall nor reset, episodes without a fall in E, "
             "five-legged cycles learned and their mean margin",
             f"{'leg':>3} {'failure':<12} {'model: min / mean (states)':>28} {'fggrl: min / mean (states)':>28} "
             f"{'tripod':>7} {'ripple':>7} {'wave':>7}  FGGRL"]
    for r in result["rows"]:
        cells = []
        for space in ("model", "fggrl"):
            e = r["exact"][space]
            cells.append(f"{_num(e['best_min_margin'])} / {_num(e['best_mean_margin'], '{:.3g}')} ({e['cyclic_states']})"
                         if e["exists"] else "none")
        gaits = [f"{_num(g['min_margin'])}{'*' if g['stable'] else ''}" for g in r["classic"].values()]
        f = r["fggrl"]
        learned = (f"E {f['E_success']}/{f['episodes']}, stable tail {f['stable_tail']}, never fell "
                   f"{f['never_fell']}, {f['cycles_learned']} cycles of mean "
                   f"{_num(f['learned_mean_margin_mean'], '{:.2f}')}") if f else ""
        lines.append(f"{r['leg']:>3} {r['failure']:<12} {cells[0]:>28} {cells[1]:>28} "
                     + " ".join(f"{g:>7}" for g in gaits) + f"  {learned}")
    return "\n".join(lines)
