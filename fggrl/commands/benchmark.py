"""``fggrl benchmark agents`` and ``fggrl benchmark faults``: learners and leg failures against the optimum."""

from __future__ import annotations

from fggrl import arguments as A


def add_parsers(sub) -> None:
    p = sub.add_parser("benchmark", help="agents against the exact optimum; fault tolerance of every leg")
    bsub = p.add_subparsers(dest="what", metavar="WHAT")
    bsub.required = True
    a = bsub.add_parser("agents", help="FGGRL (literal and section-6 profile), Q-learning, SARSA, random (and masked "
                                       "PPO) over seeds and action sets: regret to the optimum, final policies "
                                       "evaluated apart, paired differences")
    a.add_argument("--agents", type=A.names, default="fggrl,fggrl-section6,q-learning,sarsa,random",
                   help="comma-separated: fggrl, fggrl-section6, q-learning, sarsa, random, ppo (ppo needs pip "
                        "install 'fggrl[agents]')")
    a.add_argument("--action-sets", type=A.names, default="legal,good",
                   help="comma-separated: legal (every legal move), good (states good at the speed, section 3.2); "
                        "every agent runs under each (default both)")
    a.add_argument("--seeds", type=A.bounded(1, A.MAX_SEEDS), default=10,
                   help=f"runs per agent and task (default 10, at most {A.MAX_SEEDS:,})")
    a.add_argument("--steps", type=A.bounded(20, A.MAX_STEPS), default=20000,
                   help=f"robot steps per run (default 20000, at least 20, at most {A.MAX_STEPS:,})")
    a.add_argument("--tail", type=A.steps, default=None,
                   help="steps judged at the end of a run, at most --steps (default steps/10, 10..100)")
    a.add_argument("--seed", type=A.seed, default=0, help="run seed (default 0)")
    a.add_argument("--jobs", "-j", type=A.jobs, default=None, help="worker processes (default and most: every CPU)")
    a.add_argument("--learning", help="learning spec for FGGRL and the environments (default: specs/learning.toml)")
    a.add_argument("--eval-episodes", type=A.bounded(1, 1000), default=10,
                   help="held-out episodes per run for the final policy, learning frozen (default 10, at most 1,000)")
    a.add_argument("--eval-steps", type=A.bounded(10, 10_000), default=None,
                   help="robot steps per evaluation episode (default 100, or --steps if fewer; 10..10,000)")
    a.add_argument("--ppo-steps", type=A.bounded(2048, 10_000_000), default=200_000,
                   help="PPO's budget: environment steps over its copies (default 200000, 2048..10,000,000)")
    a.add_argument("--ppo-head", default="auto",
                   help="PPO's action head: auto (per-leg under legal, flat under good), per-leg (legal only), flat")
    a.add_argument("--plot", metavar="PATH",
                   help="write the learning curves: evaluation against environment steps (PNG; default: no plot)")
    a.add_argument("--json", action="store_true")
    a.set_defaults(func=run_agents)
    f = bsub.add_parser("faults", help="each leg lifted or locked: stable five-legged cycles, FGGRL, classic gaits")
    f.add_argument("--episodes", type=A.episodes, default=1000,
                   help=f"FGGRL episodes of Table 1 per lifted leg (default 1000, at most {A.MAX_EPISODES:,})")
    f.add_argument("--locked-episodes", type=A.episodes_or_none, default=None,
                   help="FGGRL episodes per locked leg and position (default: --episodes; 0: none, the locked "
                        "legs' exact optima only)")
    f.add_argument("--seed", type=A.seed, default=0, help="run seed (default 0)")
    f.add_argument("--jobs", "-j", type=A.jobs, default=None, help="worker processes (default and most: every CPU)")
    f.add_argument("--experiment", help="experiment spec (default: specs/experiments/paper-table1.toml)")
    f.add_argument("--robot", help="robot spec (default: the experiment's)")
    f.add_argument("--learning", help="learning spec (default: the experiment's), e.g. a profile of readings")
    f.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a spec value by dotted key, as in fggrl montecarlo (repeatable)")
    f.add_argument("--json", action="store_true")
    f.set_defaults(func=run_faults)


def _jobs(n):
    from fggrl.commands.montecarlo import job_count

    return job_count(n, "local")


NEGATIVE_REGRET = ("\nA regret below 0: the judged steps beat the optimum, which is the best cycle; steps that do "
                   "not close into one\n(the walk not yet settled) may have a higher mean or minimum margin than "
                   "any cycle has (docs/optimum.md).")


def run_agents(args) -> int:
    import json

    from fggrl.agents.benchmark import format_report, plot, run_benchmark

    from fggrl.errors import UsageError
    from fggrl.outputs import no_negative_zero
    from fggrl.specs.learning import load_learning
    from fggrl.specs.paths import output_file, user_path

    if args.tail is not None and args.tail > args.steps:
        raise UsageError(f"--tail {args.tail}: a run of --steps {args.steps} has only {args.steps} steps to judge")
    out = output_file(args.plot, "--plot") if args.plot else None  # before the benchmark, not after
    learning = str(user_path(args.learning)) if args.learning else None
    if learning:
        load_learning(learning)  # a missing or malformed spec stops here, before any worker starts
    from fggrl.agents.evaluation import Protocol
    from fggrl.agents.ppo import HEADS

    if args.ppo_head not in HEADS:
        raise UsageError(f"--ppo-head {args.ppo_head!r}: expected one of {', '.join(HEADS)}")
    b = run_benchmark(args.agents, args.seeds, args.steps, args.seed, _jobs(args.jobs), args.tail, learning,
                      args.action_sets, Protocol(args.eval_episodes, args.eval_steps or max(10, min(100, args.steps))),
                      True, args.ppo_steps,
                      args.ppo_head)
    if out is not None:
        plot(b, out)
    result = b.to_json()
    negative = any(r[k]["mean"] < 0 or r[k]["ci95"][0] < 0
                   for r in result["results"] for k in ("regret_mean", "regret_min"))
    print(json.dumps(no_negative_zero(result), indent=2) if args.json
          else format_report(b) + (NEGATIVE_REGRET if negative else ""))  # the sentence where a regret below 0 shows
    if out is not None:
        import sys

        print(f"plot: {out}", file=sys.stderr if args.json else sys.stdout)  # (stdout holds the JSON alone)
    return 0


def run_faults(args) -> int:
    import json

    from fggrl.agents.faults import format_report, run_faults as run
    from fggrl.commands.montecarlo import load_setup
    from fggrl.outputs import no_negative_zero

    result = run(load_setup(args), args.episodes, args.seed, _jobs(args.jobs), args.locked_episodes)
    result["set"] = list(args.set)
    print(json.dumps(no_negative_zero(result), indent=2) if args.json else format_report(result))
    return 0
