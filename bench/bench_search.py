"""Speed of `fggrl search`: the cost of the study around the episodes, and the figures of a full search.

The whole front search with its confirmation, timed for --jobs 1 and --jobs 2 in the same run, is
bench/reproduction.py (it also regenerates docs/reproduction.md).

    .venv/bin/python bench/bench_search.py [--storage sqlite:///logs/searches/section6/study.db]

1. baseline: episodes per second of the search's one call into the batch engine
   (fggrl.search.study.success_counts, the literal reading, one process), median of 3;
2. a small search (12 trials of specs/searches/section6.toml, rungs scaled to 60 episodes, one process)
   on a fresh SQLite file: episodes per second inside the search, as a ratio to the baseline of (1)
   measured in the same run (what optuna, the storage and the CSV cost);
3. with --storage, the figures of a finished search: trials (complete, stopped at a rung, repeated),
   episodes spent on screening and on confirmation, its wall time and its screening rate.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from fggrl.search import optimize  # noqa: E402
from fggrl.search import storage as st  # noqa: E402
from fggrl.search.pool import EpisodePool  # noqa: E402
from fggrl.search.spec import load_search  # noqa: E402
from fggrl.search.study import success_counts  # noqa: E402
from fggrl.specs.paths import SPECS_DIR  # noqa: E402

SPEC = SPECS_DIR / "searches" / "section6.toml"


def baseline(spec, episodes: int = 200) -> float:
    setup = spec.base.setup(spec.literal)
    success_counts(setup, 5, 99)  # warm the tables
    times = []
    for r in range(3):
        t0 = time.perf_counter()
        success_counts(setup, episodes, 50 + r)
        times.append(time.perf_counter() - t0)
    return episodes / statistics.median(times)


def small_search(trials: int = 12, episodes: int = 60) -> tuple[float, int, float]:
    spec = load_search(SPEC, episodes)
    with tempfile.TemporaryDirectory() as tmp:
        url = f"sqlite:///{Path(tmp) / 'study.db'}"
        t0 = time.perf_counter()
        study = optimize.make_study(spec, st.open_storage(url), url)
        ran = optimize.run_search(spec, study, EpisodePool(1), trials, url)
        seconds = time.perf_counter() - t0
        spent = ran["episodes"]
    return seconds, spent, spent / seconds


def full_search(url: str, spec, base: float) -> None:
    import optuna

    study = optuna.load_study(study_name=spec.name, storage=url)
    trials = study.get_trials(deepcopy=False)
    states = [t.state.name for t in trials]
    attrs = [optimize.info(t) for t in trials]
    repeats = sum("duplicate_of" in a for a in attrs)
    full = sum(a.get("reached") == spec.rungs[-1] and "duplicate_of" not in a for a in attrs)
    screening = sum(a.get("episodes", 0) for a in attrs)
    confirmation = sum(v["episodes"] for k, v in study.user_attrs.items() if k.startswith("fggrl_confirmation:"))
    wall = study.user_attrs.get("fggrl_wall_seconds", 0.0)
    starts = [t.datetime_start for t in trials if t.datetime_start]
    ends = [t.datetime_complete for t in trials if t.datetime_complete]
    span = (max(ends) - min(starts)).total_seconds() if starts and ends else 0.0
    print(f"full search {spec.name} ({url}):")
    print(f"  trials            {states.count('COMPLETE')} ({full} ran every rung, "
          f"{states.count('COMPLETE') - full - repeats} stopped at a rung, {repeats} repeats of an "
          f"earlier trial; {states.count('FAIL')} failed and run again)")
    print(f"  episodes          {screening} screening + {confirmation} confirmation = {screening + confirmation}")
    recorded = f"{wall / 60:.1f} min" if wall else "not recorded (a run was killed)"
    if wall:
        print(f"  screening rate    {screening / wall:.0f} episodes/s over the trials' wall time (measured when the "
              "search ran: compare with a baseline of that time, not this run's)")
    print(f"  wall time         {recorded} (every `fggrl search` run on the study, not counting the "
          f"confirmation); trials from first start to last end {span / 60:.1f} min")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--storage", help="a finished search's storage URL, to print its figures")
    args = ap.parse_args()
    spec = load_search(SPEC)
    base = baseline(spec)
    seconds, spent, rate = small_search()
    print(f"baseline success_counts, literal reading, 1 process: {base:.0f} episodes/s (median of 3 x 200)")
    print(f"12-trial search, rungs to 60 episodes, 1 process: {spent} episodes in {seconds:.1f} s = "
          f"{rate:.0f} episodes/s, {rate / base:.2f} x the baseline")
    if args.storage:
        full_search(args.storage, spec, base)


if __name__ == "__main__":
    main()
