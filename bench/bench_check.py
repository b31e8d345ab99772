"""Speed and memory of the evidence tools, `fggrl check`, `fggrl replay` and `fggrl log export`, on a 500-step Table 1 log
and on a long run's log (--steps, default 35,000: about 10 MB).

    .venv/bin/python bench/bench_check.py [--steps 35000] [--repeat 3] [--against REV]

Every command runs in a fresh interpreter that reports its own wall time and peak RSS
(resource.getrusage); figures are medians of --repeat runs (one run on the long log). Baselines
measured in the same run: `fggrl --version` (start-up), and holding the whole log in memory with
read_log, which is what check and replay did before they streamed. With --against REV the same
commands also run with the fggrl package of git revision REV (exported by `git archive`), and the
ratios now/REV are printed; REV must read today's specs and topics (a figure marked "exit N!" is of a
command that failed, and is not comparable). Memory that stays flat in the log's size shows as a
long/short RSS ratio near 1.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from revision import ROOT, export

# Run in a child: argv = source folder, then a command line for fggrl (or --hold LOG).
PROBE = """\
import resource, sys, time
sys.path.insert(0, sys.argv[1])
t = time.perf_counter()
if sys.argv[2] == "--hold":
    from fggrl.log.reader import read_log
    held = read_log(sys.argv[3])
    code = 0
else:
    from fggrl.cli import main
    try:
        code = main(sys.argv[2:])
    except SystemExit as e:  # --version
        code = e.code
print("@@", resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, time.perf_counter() - t, code, file=sys.stderr)
"""


EXPORT = ["log", "export", "--topic", "/fggrl/step", "--format", "csv", "-o", "/dev/null"]  # then the log


def measure(src: Path, argv: list[str], repeat: int) -> tuple[float, float, str]:
    """Median wall time (s, start-up included), median peak RSS (MB) of ``fggrl argv`` run from ``src``, and
    the exit codes other than 0 (a figure of a command that failed is not comparable)."""
    walls, rss, codes = [], [], set()
    for _ in range(repeat):
        t = time.perf_counter()
        done = subprocess.run([sys.executable, "-c", PROBE, str(src), *argv], stdout=subprocess.DEVNULL,
                              stderr=subprocess.PIPE, text=True, check=False)
        walls.append(time.perf_counter() - t)
        line = [x for x in done.stderr.splitlines() if x.startswith("@@ ")]
        if not line:
            raise SystemExit(f"{' '.join(argv)} with {src} failed:\n{done.stderr}")
        rss.append(int(line[-1].split()[1]) / 1024)
        codes.add(line[-1].split()[3])
    failed = ",".join(sorted(codes - {"0", "None"}))
    return statistics.median(walls), statistics.median(rss), f"  (exit {failed}!)" if failed else ""


def in_process(log: Path) -> str:
    from fggrl.audit.check import check_contents
    from fggrl.log.reader import read_log, stream_log

    reads, checks = [], []
    for _ in range(5):
        t = time.perf_counter()
        contents = read_log(log)
        reads.append(time.perf_counter() - t)
        t = time.perf_counter()
        report = check_contents(stream_log(log))
        checks.append(time.perf_counter() - t)
    assert report.ok, report.violations[:3]
    r, c = statistics.median(reads), statistics.median(checks)
    n = len(contents.messages)
    return (f"in process, 500 steps: read {r * 1000:.0f} ms ({n / r:,.0f} events/s), "
            f"read and check {c * 1000:.0f} ms ({n / c:,.0f} events/s)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=35_000, help="steps of the long run (default 35000, ~10 MB)")
    ap.add_argument("--repeat", type=int, default=3, help="runs per figure on the 500-step log (default 3)")
    ap.add_argument("--against", metavar="REV", help="also measure the fggrl of this git revision")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        logs = {"500 steps": d / "table1.mcap", f"{args.steps} steps": d / "long.mcap"}
        for (name, log), steps in zip(logs.items(), (500, args.steps)):
            subprocess.run([sys.executable, "-m", "fggrl.cli", "run", "--seed", "3", "--steps", str(steps),
                            "--out", str(log), "--no-plot"], check=True, stdout=subprocess.DEVNULL, cwd=ROOT)
            print(f"log {name}: {log.stat().st_size:,} bytes")
        sources = {"now": ROOT}
        if args.against:
            sources[args.against] = export(args.against, Path(tempfile.mkdtemp(dir=d)), "fggrl")
        rows = {}
        for label, src in sources.items():
            for what, argv in (("read_log (whole log held)", ["--hold"]), ("fggrl check", ["check"]),
                               ("fggrl replay", ["replay"]), ("fggrl log export (step, csv)", EXPORT)):
                rows[label, what] = [measure(src, [*argv, str(log)], args.repeat if i == 0 else 1)
                                     for i, log in enumerate(logs.values())]
        base = measure(ROOT, ["--version"], args.repeat)
        print(f"{'':34}{'500 steps':>20}{f'{args.steps} steps':>22}   long/short")
        print(f"{'':34}{'wall':>9}{'peak RSS':>11}{'wall':>11}{'peak RSS':>11}   RSS")
        print(f"{'fggrl --version (start-up)':34}{base[0]:8.2f}s{base[1]:8.0f} MB")
        for (label, what), ((w1, r1, e1), (w2, r2, e2)) in rows.items():
            print(f"{label + ': ' + what:34}{w1:8.2f}s{r1:8.0f} MB{w2:10.2f}s{r2:8.0f} MB   x{r2 / r1:.2f}{e1 or e2}")
        if args.against:
            print(f"now / {args.against} on the {args.steps}-step log:")
            for what in ("fggrl check", "fggrl replay", "fggrl log export (step, csv)"):
                (wn, rn, en), (wo, ro, eo) = rows["now", what][1], rows[args.against, what][1]
                print(f"  {what:14} peak RSS x{rn / ro:.3f} ({rn:.0f} / {ro:.0f} MB), wall x{wn / wo:.2f} "
                      f"({wn:.1f} / {wo:.1f} s){en or eo}")
        print(in_process(logs["500 steps"]))


if __name__ == "__main__":
    main()
