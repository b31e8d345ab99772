"""Monte Carlo runs of an experiment (section 6: 1000 episodes of Table 1) and what they show.

Success counts per epoch with a criterion and for all of them together, each with its 95% Wilson
interval and the paper's figure beside it; the causes of failures; when five-legged cycles were
established and which.
"""

from __future__ import annotations

import statistics
import time
from collections import Counter
from dataclasses import dataclass

from fggrl.batch import runner
from fggrl.batch.stats import wilson
from fggrl.batch.summary import Tally
from fggrl.episode import Setup
from fggrl.model.state import fmt


def _physical(cycle: tuple[int, ...], deficient) -> tuple[str, ...]:
    """A cycle as the robot walks it: deficient legs printed X (their commands do not matter)."""
    shown = [fmt(q, deficient=deficient) for q in cycle]
    i = shown.index(min(shown))
    return tuple(shown[i:] + shown[:i])


@dataclass
class MonteCarlo:
    setup: Setup
    episodes: int
    seed: int
    tally: Tally  # every episode's summary folded in, in episode order
    seconds: float = 0.0
    jobs: int = 1
    executor: str = "local"

    @property
    def names(self) -> list[str]:
        return self.tally.names

    def counts(self) -> dict[str, int]:
        return {k: self.tally.success[k] for k in self.names}

    def intervals(self) -> dict[str, tuple[float, float]]:
        return {k: wilson(n, self.episodes) for k, n in self.counts().items()}

    def paper(self) -> dict | None:
        return self.setup.experiment.paper

    def paper_rates(self) -> dict[str, float]:
        p = self.paper()
        return {k: v / p["episodes"] for k, v in p["success"].items()} if p else {}

    def failures(self) -> dict[str, dict]:
        """Why episodes failed, per epoch with a criterion."""
        out = {}
        for name, t in self.tally.epochs.items():
            if t.kind == "margin-above":
                out[name] = {
                    "failed": t.failed,
                    "mean_tail_margin_cm": t.tail_margin_sum / t.tail_margins if t.tail_margins else None,
                    "tail_mean_above_criterion": t.tail_above,
                }
            else:
                out[name] = {
                    "failed": t.failed,
                    "falls_per_episode": t.falls / self.episodes,
                    "resets_per_episode": t.resets / self.episodes,
                    "failed_with_reset_in_tail": t.failed_with_reset_in_tail,
                    "failed_with_fall_in_tail": t.failed_with_fall_in_tail,
                    "failed_six_legged_in_tail": t.failed_six_legged_in_tail,
                }
        return out

    def cycles(self, top: int = 5) -> dict[str, dict]:
        """Five-legged cycles (fggrl.batch.summary): how many episodes established one, when, and which
        (counted as the robot walks them, the deficient legs' commands left out)."""
        out = {}
        for e in self.setup.experiment.criteria:
            t = self.tally.epochs[e.name]
            if t.kind == "margin-above":
                continue
            steps = sorted(t.cycle_steps.elements())
            runs = sorted(t.clean_run_steps.elements())
            patterns = Counter()
            for cycle, n in t.cycles.items():
                patterns[_physical(cycle, e.deficient_legs)] += n
            out[e.name] = {
                "established": len(steps),
                "distinct": len(patterns),
                "median_step": statistics.median(steps) if steps else None,
                "quartiles": statistics.quantiles(steps, n=4) if len(steps) > 1 else None,
                "clean_run_established": len(runs),
                "clean_run_median_step": statistics.median(runs) if runs else None,
                "top": [{"cycle": " -> ".join(c), "episodes": n} for c, n in patterns.most_common(top)],
            }
        return out

    def to_json(self) -> dict:
        counts, ci = self.counts(), self.intervals()
        return {
            "episodes": self.episodes, "seed": self.seed, "success": counts,
            "rate": {k: n / self.episodes for k, n in counts.items()},
            "ci95": {k: list(v) for k, v in ci.items()},
            "paper": self.paper(), "seconds": round(self.seconds, 3),
            "jobs": self.jobs, "executor": self.executor,
            "specs": dict(self.setup.paths),
            "failures": self.failures(), "five_legged_cycles": self.cycles(),
        }


def run_montecarlo(setup: Setup, episodes: int, seed: int, jobs: int = 1, executor: str = "local",
                   scheduler: str | None = None, progress: bool | None = None,
                   machines: tuple | None = None, engine: str = "compiled") -> MonteCarlo:
    """``episodes`` episodes of ``setup`` walked by ``machines`` (leg, supervisor; None: the shipped ones)
    on ``engine`` (fggrl.batch.runner.ENGINES)."""
    t0 = time.perf_counter()
    bar = runner.Progress(episodes, enabled=progress) if progress is not False else None
    tally = runner.run([setup], episodes, seed, jobs, executor, scheduler, bar, machines, engine=engine)[0]
    return MonteCarlo(setup, episodes, seed, tally, time.perf_counter() - t0, jobs, executor)


def format_report(mc: MonteCarlo) -> str:
    counts, ci, paper = mc.counts(), mc.intervals(), mc.paper_rates()
    p = mc.paper()
    lines = [f"{mc.episodes} episodes of {mc.setup.experiment.name}, seed {mc.seed}: {mc.seconds:.1f} s "
             f"({mc.jobs} {'process' if mc.jobs == 1 else 'processes'}, {mc.executor})", "",
             f"{'epoch':<6} {'success':>9} {'rate':>6}  {'95% CI':<15}  paper"]
    for k in mc.names:
        lo, hi = ci[k]
        if k in paper:
            inside = "inside" if lo <= paper[k] <= hi else "outside"
            ref = f"{p['success'][k]}/{p['episodes']} = {paper[k]:.3f} ({inside} the CI)"
        else:
            ref = "-"
        lines.append(f"{k:<6} {counts[k]:>9} {counts[k] / mc.episodes:>6.3f}  [{lo:.3f}, {hi:.3f}]   {ref}")
    lines.append("")
    for name, f in mc.failures().items():
        if "mean_tail_margin_cm" in f:
            m = f["mean_tail_margin_cm"]
            lines.append(f"{name}: {f['failed']} failed; their last steps' mean margin "
                         f"{'-' if m is None else f'{m:.2f} cm'}, {f['tail_mean_above_criterion']} of them "
                         f"with a mean above the criterion")
        else:
            lines.append(f"{name}: {f['failed']} failed; per episode {f['falls_per_episode']:.1f} falls, "
                         f"{f['resets_per_episode']:.1f} resets; failed with a reset in the last steps "
                         f"{f['failed_with_reset_in_tail']}, with a fall only {f['failed_with_fall_in_tail']}, "
                         f"still on six legs {f['failed_six_legged_in_tail']}")
    for name, c in mc.cycles().items():
        med = "-" if c["median_step"] is None else f"{c['median_step']:g}"
        lines.append(f"{name}: a five-legged cycle established in {c['established']} episodes "
                     f"(median step {med} of the epoch), {c['distinct']} distinct cycles; most frequent:")
        lines += [f"    {t['episodes']:>5}  {t['cycle']}" for t in c["top"]]
    return "\n".join(lines)
