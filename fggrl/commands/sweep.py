"""``fggrl sweep``: Monte Carlo runs over a grid of spec values (specs/sweeps/*.toml)."""

from __future__ import annotations

from fggrl import arguments as A
from fggrl.batch import ENGINES


def add_parsers(sub) -> None:
    p = sub.add_parser("sweep", help="run a grid of spec values, N episodes per point; table, CSV and plot")
    p.add_argument("sweep", metavar="SWEEP.toml", help="sweep file, e.g. specs/sweeps/paper-readings.toml")
    p.add_argument("--episodes", type=A.episodes,
                   help=f"episodes per point (default: the sweep file's; at most {A.MAX_EPISODES:,})")
    p.add_argument("--seed", type=A.seed, help="run seed (default: the sweep file's)")
    p.add_argument("--jobs", "-j", type=A.jobs, default=None, help="worker processes (default and most: the CPUs this process may use)")
    p.add_argument("--out", metavar="DIR", help="where sweep.csv and sweep.png go (default: logs/sweeps/NAME)")
    p.add_argument("--machines", metavar="DIR",
                   help="folder with leg.toml and supervisor.toml (default: the shipped machines/); any machine "
                        "that loads runs compiled")
    p.add_argument("--engine", choices=ENGINES, default="compiled",
                   help="compiled: the machine interpreter (default); runtime: the event-driven machines of "
                        "`fggrl run`, the reference, about 1000x slower; both give the same figures")
    p.add_argument("--executor", choices=("local", "dask"), default="local",
                   help="local processes, or a Dask cluster (pip install 'fggrl[cluster]'; default: local)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler address (with --executor dask)")
    p.set_defaults(func=run)


def run(args) -> int:
    from fggrl.batch import plots
    from fggrl.batch.sweep import RowFile, format_table, load_sweep, rows, run_sweep, write_csv
    from fggrl.commands.montecarlo import given_machines, job_count
    from fggrl.specs.paths import LOGS_DIR, output_folder

    sweep = load_sweep(args.sweep)
    machines = given_machines(args)
    out = output_folder(args.out if args.out else LOGS_DIR / "sweeps" / sweep.name, "--out")  # before the run
    jobs = job_count(args.jobs, args.executor)
    results = run_sweep(sweep, args.episodes, jobs, args.executor, args.scheduler, args.seed,
                        machines=machines, row_done=RowFile(out / "rows.jsonl"), engine=args.engine)
    table = rows(sweep, results)
    names = results[0].names
    write_csv(table, out / "sweep.csv")
    plots.sweep_plot(table, names, results[0].paper_rates(), out / "sweep.png",
                     f"sweep {sweep.name}: success per point, {results[0].episodes} episodes each")
    print(format_table(sweep, table, names))
    print(f"\nwrote {out / 'sweep.csv'}, {out / 'sweep.png'} and {out / 'rows.jsonl'} (each point's row as it "
          f"finished; {results[0].seconds:.1f} s)")
    return 0
