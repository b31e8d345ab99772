"""``fggrl montecarlo``: many episodes of an experiment in parallel, against the paper's section 6."""

from __future__ import annotations

from fggrl import arguments as A
from fggrl.batch import ENGINES
from fggrl.commands import DEFAULT_SEED


def add_parsers(sub) -> None:
    p = sub.add_parser("montecarlo", help="run N episodes (Table 1 by default) and compare success with section 6")
    p.add_argument("--episodes", type=A.episodes, default=1000,
                   help=f"number of episodes (default 1000, as the paper; at most {A.MAX_EPISODES:,})")
    p.add_argument("--seed", type=A.seed, default=DEFAULT_SEED,
                   help=f"run seed; episode i uses SeedSequence(seed).spawn(N)[i] (default: {DEFAULT_SEED})")
    p.add_argument("--jobs", "-j", type=A.jobs, default=None,
                   help="worker processes (default and most: the CPUs this process may use)")
    p.add_argument("--experiment", help="experiment spec (default: specs/experiments/paper-table1.toml)")
    p.add_argument("--robot", help="robot spec (default: the experiment's)")
    p.add_argument("--learning", help="learning spec (default: the experiment's)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a spec value by dotted key, e.g. learning.readings.p_u=max (repeatable)")
    p.add_argument("--machines", metavar="DIR",
                   help="folder with leg.toml and supervisor.toml (default: the shipped machines/); any machine "
                        "that loads runs compiled")
    p.add_argument("--engine", choices=ENGINES, default="compiled",
                   help="compiled: the machine interpreter (default); runtime: the event-driven machines of "
                        "`fggrl run`, the reference, about 1000x slower; both give the same figures")
    p.add_argument("--executor", choices=("local", "dask"), default="local",
                   help="local processes, or a Dask cluster (pip install 'fggrl[cluster]'; default: local)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler address (with --executor dask)")
    p.add_argument("--plots", metavar="DIR", help="also write success.png and cycle-steps.png into DIR (default: no plots)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a report")
    p.set_defaults(func=run)


def parse_sets(items: list[str]) -> dict:
    """``KEY=VALUE`` pairs; VALUE is read as TOML (``max`` and ``"max"`` both give a string)."""
    import tomllib

    from fggrl.errors import UsageError

    out = {}
    for item in items:
        key, eq, text = item.partition("=")
        if not eq or not key.strip():
            raise UsageError(f"--set expects KEY=VALUE, got {item!r}")
        try:
            value = tomllib.loads(f"v = {text}")["v"]
        except (tomllib.TOMLDecodeError, ValueError, RecursionError):  # not TOML (or a 5000-digit number)
            value = text
        out[key.strip()] = value
    return out


def load_setup(args):
    from fggrl.batch.overrides import SpecBase, UnknownKey
    from fggrl.errors import UsageError

    try:
        return SpecBase(args.experiment, args.robot, args.learning).setup(parse_sets(args.set))
    except UnknownKey as exc:
        raise UsageError(f"--set: {exc}") from None


def given_machines(args):
    """The machines of ``--machines DIR``, or None (the shipped ones)."""
    if not args.machines:
        return None
    from fggrl.runtime.models import load_machine_folder

    return load_machine_folder(args.machines)


def job_count(requested: int | None, executor: str) -> int:
    """--jobs for a local pool: every usable CPU by default, never more (said in one line on stderr).

    A Dask cluster's workers are its own; there --jobs only sizes the chunks and is taken as given.
    """
    import sys

    from fggrl.batch.runner import cap_jobs, usable_cpus

    if requested is None:
        return usable_cpus()
    if executor != "local" or requested < 1:
        return requested  # the runner refuses a count below 1 in its own words
    jobs = cap_jobs(requested)
    if jobs < requested:
        from fggrl.signals import command

        print(f"{command()}: --jobs {requested} capped at {jobs}, the number of CPUs this process may use",
              file=sys.stderr)
    return jobs


def run(args) -> int:
    import json

    from fggrl.outputs import no_negative_zero
    import sys

    from fggrl.batch.montecarlo import format_report, run_montecarlo
    from fggrl.specs.paths import output_folder

    setup = load_setup(args)
    out = output_folder(args.plots, "--plots") if args.plots else None  # before the run, not after
    jobs = job_count(args.jobs, args.executor)
    mc = run_montecarlo(setup, args.episodes, args.seed, jobs, args.executor, args.scheduler,
                        machines=given_machines(args), engine=args.engine)
    print(json.dumps(no_negative_zero(mc.to_json()), indent=2) if args.json else format_report(mc))
    if out is not None:
        from fggrl.batch import plots

        written = [out / "success.png", out / "cycle-steps.png"]
        plots.success_plot(mc, written[0])
        plots.cycle_step_plot(mc, written[1])
        print(f"plots: {written[0]} and {written[1]}", file=sys.stderr if args.json else sys.stdout)
    return 0
