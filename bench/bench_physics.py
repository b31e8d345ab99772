"""Benchmark of the physics robot (issue 12: one iteration under 20 ms of CPU; issue 22: ``fggrl physics compare``
at its default size, 46,656 states and 500 transitions, under 3 minutes wall on a quiet 2-core machine with
--jobs 2; the robot study of 30 episodes under 5 minutes).

Prints medians, in CPU time of this process (``time.process_time``) where one process does the work, and wall
time for the commands that use two processes, each next to a fixed pure-Python baseline timed in this same
process, so that a loaded machine shows up as a slower baseline rather than as a slower robot:
  - one physics iteration, all phases (swing, touchdown, lift, retraction, settle), on the tripod at v = 4 and
    on the five-legged cycle of Fig. 4 at v = 1 (leg 6 deficient), against one iteration of the model's robot;
  - the stand-and-settle probe of ``physics compare``, per state, and what it makes for all 46,656 states;
  - with ``--compare``: the whole default ``fggrl physics compare --jobs 2`` in a fresh interpreter: wall time,
    CPU time of all its processes, and CPU per sample (states + transitions);
  - with ``--study``: the whole ``fggrl robot-study --jobs 2`` (30 episodes) in a fresh interpreter;
  - with ``--gaits``: the whole default ``fggrl physics gaits --jobs 2`` (issue 26: under 3 minutes), and a
    10-second clip, ``fggrl physics render --gait fig7 --steps 8 --seconds 10`` (under 1 minute; software GL);
  - with ``--against REV``: each of those commands also with the fggrl of git revision REV (``git archive``),
    in the same bench run, and the ratios (e.g. ``--against 5038695``, the revision before issue 22).

Usage: ``python bench/bench_physics.py [--iterations 200] [--states 400] [--compare] [--study] [--against REV]``.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from revision import export  # noqa: E402


SPEC_FILES = {"--robot": "ea308.toml", "--hardware": "ea308-hardware.toml", "--study": "robot-study.toml"}


def baseline() -> float:
    """CPU seconds for a fixed pure-Python workload."""
    t = time.process_time()
    d: dict[int, float] = {}
    for i in range(200_000):
        d[i & 63] = d.get(i & 63, 0.5) * 0.9 + 0.01
    return time.process_time() - t


def cpu_each(fn, n: int) -> list[float]:
    times = []
    for k in range(n):
        t = time.process_time()
        fn(k)
        times.append(time.process_time() - t)
    return times


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--iterations", type=int, default=200)
    ap.add_argument("--states", type=int, default=400)
    ap.add_argument("--compare", action="store_true", help="also time the full physics compare (minutes)")
    ap.add_argument("--study", action="store_true", help="also time the 30-episode robot study (minutes)")
    ap.add_argument("--gaits", action="store_true", help="also time the default physics gaits and a 10 s clip")
    ap.add_argument("--against", metavar="REV", help="also run the commands with the fggrl of git revision REV")
    ap.add_argument("--keep", metavar="DIR", help="write each command's JSON (this revision's) into DIR")
    args = ap.parse_args()

    import numpy as np

    from fggrl.backends.base import Iteration
    from fggrl.backends.sim import SimBackend
    from fggrl.model.state import N_STATES, decode
    from fggrl.model.tables import build_tables
    from fggrl.physics.robot import PhysicsRobot
    from fggrl.hardware.spec import load_physics
    from fggrl.specs.robot import load_robot

    robot = load_robot()
    hw, phys = load_physics()
    pr = PhysicsRobot(robot, hw, phys, seed=1)
    rule = robot.landing_rule
    base = [baseline() for _ in range(5)]

    tripod = [(0, 5, 0, 5, 0, 5), (5, 0, 5, 0, 5, 0)]
    pr.stand(tripod[0])
    t4 = cpu_each(lambda k: pr.play(Iteration(k + 1, 1, tripod[k % 2], tripod[(k + 1) % 2], 4, rule)), args.iterations)
    five = [(4, 3, 0, 4, 0, 0), (5, 4, 0, 5, 2, 0), (0, 5, 3, 0, 3, 0), (2, 0, 4, 2, 4, 0), (3, 2, 5, 3, 5, 0)]

    def five_step(k):
        a, b = five[k % 5], five[(k + 1) % 5]
        if k % 5 == 0:
            pr.stand(a, (6,))
        poses = pr.play(Iteration(k + 1, 1, a, b, 1, rule))
        if poses[list(poses)[-1]].fell:  # a fallen robot's next moves would end at once: stand it up where the move
            pr.stand(b, (6,))  # was going, as physics gaits does (the stand is timed with the iteration)

    t1 = cpu_each(five_step, args.iterations)
    sim = SimBackend(build_tables(robot))
    sim.start(tripod[0])

    def sim_step(k):
        sim.execute(Iteration(k + 1, 1, tripod[k % 2], tripod[(k + 1) % 2], 4, rule))

    ts = cpu_each(sim_step, args.iterations * 10)
    codes = np.random.default_rng(1).choice(N_STATES, args.states, replace=False)
    tp = cpu_each(lambda k: pr.stands(decode(int(codes[k]))), args.states)
    base += [baseline() for _ in range(5)]
    b = statistics.median(base)

    ms = lambda xs: 1000 * statistics.median(xs)  # noqa: E731
    print(f"baseline (pure-Python workload): {1000 * b:.1f} ms CPU (median of {len(base)})")
    print(f"physics iteration, tripod v=4:          {ms(t4):6.2f} ms CPU median ({len(t4)} iterations; target < 20 ms)"
          f"  = {ms(t4) / (1000 * b):.2f} baselines")
    print(f"physics iteration, five legs v=1:       {ms(t1):6.2f} ms CPU median ({len(t1)} iterations, Fig. 4's cycle; "
          "a fall ends its iteration early)"
          f"  = {ms(t1) / (1000 * b):.2f} baselines")
    print(f"model robot iteration (sim backend):    {1000 * ms(ts):6.2f} us CPU median; physics / model = "
          f"{ms(t4) / ms(ts):,.0f}x")
    per_state = 1000 * statistics.mean(tp)  # the settle ends at rest: falls and border states cost more, so the mean
    print(f"stand-and-settle probe:                 {ms(tp):6.2f} ms CPU median, {per_state:.2f} ms mean per state "
          f"({len(tp)} states); 46,656 states on 2 processes ~ {per_state * N_STATES / 2 / 1000:.0f} s")

    scratch = tempfile.TemporaryDirectory()
    old = export(args.against, Path(scratch.name)) if args.against else None

    def timed(argv: list[str], root: Path | None) -> tuple[float, float]:
        """(wall s, CPU s of the command and every process it waited for) of ``fggrl ARGV``."""
        env = dict(os.environ, PYTHONPATH=str(root)) if root else None
        keep = Path(args.keep) / f"{argv[0]}.json" if args.keep and root is None else None
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t = time.perf_counter()
        with open(keep, "w") if keep else open(os.devnull, "w") as out:
            subprocess.run([sys.executable, "-m", "fggrl.cli", *argv], check=True, stdout=out, env=env, cwd=root)
        wall = time.perf_counter() - t
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)

    def command(argv: list[str], what: str, samples: int | None = None, specs: tuple[str, ...] = ()) -> None:
        """``specs``: options naming the shipped specs the older revision must read from its own tree (an
        editable install maps the shipped specs to this checkout's)."""
        wall, cpu = timed(argv, None)
        per = f", {1000 * cpu / samples:.2f} ms CPU per sample" if samples else ""
        print(f"{what}: {wall:.1f} s wall, {cpu:.1f} s CPU{per}; baseline after it {1000 * baseline():.1f} ms")
        if old is not None:
            own = [x for option in specs for x in (option, str(old / "specs" / SPEC_FILES[option]))]
            owall, ocpu = timed(argv + own, old)
            per = f", {1000 * ocpu / samples:.2f} ms CPU per sample" if samples else ""
            print(f"  the same at {args.against}: {owall:.1f} s wall, {ocpu:.1f} s CPU{per}; now / then: wall "
                  f"{wall / owall:.2f}, CPU {cpu / ocpu:.2f}; baseline after it {1000 * baseline():.1f} ms")

    if args.compare:
        command(["physics", "compare", "--jobs", "2", "--json"],
                "fggrl physics compare --jobs 2 (default: 46,656 states, 500 transitions)", N_STATES + 500,
                ("--robot", "--hardware"))
    if args.study:
        command(["robot-study", "--jobs", "2", "--json"], "fggrl robot-study --jobs 2 (30 episodes)",
                specs=("--study", "--hardware"))
    if args.gaits:  # new in issue 26: nothing to run them against at an older revision
        old = None
        command(["physics", "gaits", "--jobs", "2", "--json"], "fggrl physics gaits --jobs 2 (default: 9 gaits, "
                "5 robots, 30 iterations)")
        clip = Path(scratch.name) / "clip.gif"
        command(["physics", "render", "--gait", "fig7", "--steps", "8", "--seconds", "10", "--out", str(clip)],
                "fggrl physics render --gait fig7 --steps 8 --seconds 10 (a 10 s GIF, 480 x 320)")


if __name__ == "__main__":
    main()
