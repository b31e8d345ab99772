"""Regenerate docs/reproduction.md and specs/learning-section6.toml by re-running the documented commands.

    nice -n 10 .venv/bin/python bench/reproduction.py            # run everything, then write
    .venv/bin/python bench/reproduction.py --write-only           # write again from logs/reproduction/

The run phase (its outputs in logs/reproduction/):

1. ``fggrl search specs/searches/section6.toml --trials N --jobs 2 --json`` on a fresh storage, timed;
2. the same with ``--jobs 1`` on another fresh storage, timed: trials, episodes and wall time of each,
   and whether the two gave the same trials, front and best (they must);
3. for the profile's entry and the best entry of the front: every one-key change of the entry (each other
   value of each key of the space, and each other reading of the success criteria), confirmed on the same
   held-out seeds: what each departure buys, and which reading moves which count; and the profile shipped
   at revision PREVIOUS (a search that did not count departures), confirmed the same way.

The write phase renders docs/reproduction.md (the grades table from ``fggrl.specs.grades``, the front,
the literal reading, the knock-outs, the time and episodes) and writes the profile chosen by the rule
of ``fggrl.search.front`` as specs/learning-section6.toml, each non-literal value graded in its comments.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fggrl.specs.paths import LOGS_DIR  # noqa: E402

OUT = LOGS_DIR / "reproduction"
SEARCH = "specs/searches/section6.toml"
TRIALS = 1000


def command(jobs: int, trials: int) -> list[str]:
    return ["fggrl", "search", SEARCH, "--trials", str(trials), "--jobs", str(jobs), "--json"]


def run_search(jobs: int, trials: int) -> dict:
    folder = OUT / f"jobs{jobs}"
    shutil.rmtree(folder, ignore_errors=True)
    folder.mkdir(parents=True)
    args = [sys.executable, "-m", *command(jobs, trials), "--storage", f"sqlite:///{folder / 'study.db'}"]
    t0 = time.time()
    with open(folder / "stderr.txt", "w") as err:
        out = subprocess.run(args, cwd=ROOT, stdout=subprocess.PIPE, stderr=err, text=True, check=True).stdout
    wall = time.time() - t0
    result = json.loads(out)
    result["wall_seconds"] = round(wall, 1)
    (folder / "result.json").write_text(json.dumps(result, indent=1))
    print(f"--jobs {jobs}: {result['trials']} trials, {result['episodes']['screening']} screening + "
          f"{result['episodes']['confirmation']} confirmation episodes in {wall:.0f} s", flush=True)
    return result


def neighbours(result: dict) -> dict:
    """Every one-key change of the best and the profile's entry, confirmed on the held-out seeds: each other
    value of each key of the space (which reading moves which count, and by how much), and each other
    reading of the success criteria (what measuring section 6 another way would give; never searched)."""
    from fggrl.search.confirm import confirm_many
    from fggrl.search.pool import EpisodePool
    from fggrl.search.spec import CRITERIA, load_search
    from fggrl.specs.learning import DEFAULT_READINGS, READING_TYPES

    spec = load_search(ROOT / SEARCH)
    criteria = {}
    for key in CRITERIA:
        name = key.removeprefix("learning.readings.")
        kind, default = READING_TYPES[name], getattr(DEFAULT_READINGS, name)
        criteria[key] = [v.value for v in kind if v != default]
    entries = {e["trial"]: e for e in (result["profile"], result["best"]) if e}
    points, names = [], []
    for trial, e in entries.items():
        for key, values in spec.space.items():
            for v in values:
                if v != e["readings"][key]:
                    points.append({**e["readings"], key: v})
                    names.append((trial, key, v, "space"))
        for key, values in criteria.items():
            for v in values:
                points.append({**e["readings"], key: v})
                names.append((trial, key, v, "criterion"))
    out = {}
    with EpisodePool(2, spec.base.setup(spec.literal)) as pool:
        for (trial, key, v, kind), r in zip(names, confirm_many(spec, points, pool)):
            values = {k: x for k, x in r["values"].items() if k in spec.space}
            out.setdefault(str(trial), []).append({
                "key": key, "value": v, "kind": kind, "departures": len(spec.departures(values)),
                "per_1000": {k: round(1000 * x, 1) for k, x in r["rate"].items()},
                "deviance": round(r["deviance_per_1000"], 1), "deviance_se": round(r["deviance_se"], 1)})
    (OUT / "neighbours.json").write_text(json.dumps(out, indent=1))
    knock = {trial: {n["key"]: n for n in rows if n["kind"] == "space" and n["key"] in entries[int(trial)]["departures"]
                     and n["value"] == spec.text_value(n["key"])} for trial, rows in out.items()}
    (OUT / "knockouts.json").write_text(json.dumps(knock, indent=1))
    return out


PREVIOUS = "5038695"  # the revision of the single-objective search's profile (8 departures), confirmed beside the front


def reference() -> dict:
    """The profile shipped at revision PREVIOUS, confirmed on the same held-out seeds."""
    from fggrl.search.confirm import confirm_many
    from fggrl.search.pool import EpisodePool
    from fggrl.search.profile import point_of
    from fggrl.search.spec import load_search

    spec = load_search(ROOT / SEARCH)
    old = OUT / "previous-profile.toml"
    old.write_text(subprocess.run(["git", "show", f"{PREVIOUS}:specs/learning-section6.toml"], cwd=ROOT, text=True,
                                  stdout=subprocess.PIPE, check=True).stdout)
    values = point_of(spec, old)
    with EpisodePool(2, spec.base.setup(spec.literal)) as pool:
        r = confirm_many(spec, [values], pool)[0]
    out = {"revision": PREVIOUS, "values": values, "departures": spec.departures(values),
           "per_1000": {k: round(1000 * v, 1) for k, v in r["rate"].items()},
           "deviance": round(r["deviance_per_1000"], 1), "deviance_se": round(r["deviance_se"], 1)}
    (OUT / "reference.json").write_text(json.dumps(out, indent=1))
    return out


def machine() -> dict:
    return {"cpus": os.cpu_count(), "load": [round(x, 1) for x in os.getloadavg()], "python": platform.python_version()}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--trials", type=int, default=TRIALS)
    ap.add_argument("--write-only", action="store_true", help="write the doc and the profile from logs/reproduction/")
    ap.add_argument("--reference-only", action="store_true", help="confirm only the previous profile, then write")
    args = ap.parse_args()
    if args.reference_only:
        reference()
    elif not args.write_only:
        OUT.mkdir(parents=True, exist_ok=True)
        start = machine()
        two = run_search(2, args.trials)
        one = run_search(1, args.trials)
        rows = [(OUT / f"jobs{j}" / "study.db.trials.csv").read_text() for j in (1, 2)]  # each storage's CSV
        same = rows[0] == rows[1] and all(one[k] == two[k] for k in ("front", "best", "profile"))
        print(f"same front, best and profile for --jobs 1 and 2: {same}", flush=True)
        t0 = time.time()
        neighbours(two)
        reference()
        print(f"knock-outs and the previous profile confirmed in {time.time() - t0:.0f} s", flush=True)
        (OUT / "run.json").write_text(json.dumps({"machine_at_start": start, "machine_at_end": machine(),
                                                  "same_for_jobs_1_and_2": same, "trials": args.trials}, indent=1))
    sys.path.insert(0, str(Path(__file__).parent))
    from reproduction_doc import write_all

    write_all(OUT)


if __name__ == "__main__":
    main()
