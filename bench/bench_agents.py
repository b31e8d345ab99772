"""Speed of the benchmark's agents, and PPO's small tuning (docs/optimum.md).

    .venv/bin/python bench/bench_agents.py [--steps N] [--ppo-steps N] [--ppo-tuning] [--default]
    .venv/bin/python bench/bench_agents.py --plot-from MAIN.json PPO.json:ppo --out PNG
    .venv/bin/python bench/bench_agents.py --memory [--steps N] [--seeds N]

- each agent's environment steps per second of training (CPU seconds of the training run alone, no
  evaluation): one run per agent, action set and task, in this process, one after another; the
  baseline in the same process is random under ``legal`` (the cheapest agent of the environments),
  so each ratio says what an agent's learning costs on top of the environment;
- ``--ppo-tuning``: PPO's small tuning. Each candidate of ``TUNING`` (n_steps, entropy coefficient,
  learning rate) trains for ``--ppo-steps`` environment steps on six-v1 and five-leg6 under ``legal``
  with a tuning seed (``TUNING_SEED``: never a seed of the table, whose runs use ``SeedSequence(0)``)
  and is judged by its evaluation (fggrl.agents.evaluation, 10 episodes): the return it is paid for,
  beside the margins and falls;
- ``--default``: the default ``fggrl benchmark agents`` as a whole (target: < 30 minutes on 2 cores);
- ``--memory``: why the literal learner's curve is flat: FGGRL's memorized states and the sources of
  its steps over the last 1,000 steps of six-v1 under ``good`` (fggrl.agents.fggrl_agent.memory_profile),
  for the literal readings and the section-6 profile, ``--seeds`` seeds (default 10) of ``--steps``;
- ``--plot-from``: one learning-curve figure from the ``--json`` outputs of several benchmarks (the
  documented table's and PPO's, docs/optimum.md).
"""

from __future__ import annotations

import sys
import time
from dataclasses import replace

import numpy as np

TUNING_SEED = 2027
TUNING = ({"n_steps": 64, "ent_coef": 0.01, "learning_rate": 3e-4},
          {"n_steps": 64, "ent_coef": 0.0, "learning_rate": 3e-4},  # the shipped one (32 copies; docs/optimum.md)
          {"n_steps": 32, "ent_coef": 0.01, "learning_rate": 3e-4},
          {"n_steps": 64, "ent_coef": 0.01, "learning_rate": 1e-3})


def arg(name: str, default: int) -> int:
    return int(sys.argv[sys.argv.index(name) + 1]) if name in sys.argv else default


def rates(steps: int, ppo_steps: int) -> None:
    from fggrl.agents.benchmark import AGENTS, run_one, tasks
    from fggrl.episode import Setup

    try:
        import sb3_contrib  # noqa: F401
        agents = AGENTS
    except ImportError:
        agents = tuple(a for a in AGENTS if a != "ppo")
    seed = np.random.SeedSequence(0).spawn(1)[0]
    out = {}
    for t in tasks(Setup.load()):
        for a in agents:
            for s in ("legal", "good"):
                r = run_one(a, t, steps, seed, action_set=s, ppo_steps=ppo_steps)
                n = len(r.run) + sum(x.falls for x in r.run) - sum(x.reset for x in r.run)
                if a == "ppo":
                    n = ppo_steps
                out[(a, s, t.name)] = n / r.train_cpu
                print(f"{t.name:<10} {a:<15} {s:<5} {n:>8,} environment steps in {r.train_cpu:6.1f} s of CPU: "
                      f"{out[(a, s, t.name)]:>7,.0f} steps/s", flush=True)
        base = out[("random", "legal", t.name)]
        for (a, s, name), v in out.items():
            if name == t.name:
                print(f"  {name} {a} ({s}): {v / base:.2f}x random (legal)")


def ppo_tuning(budget: int) -> None:
    from fggrl.agents.benchmark import run_one, tasks
    from fggrl.agents.evaluation import Protocol, run_metrics
    from fggrl.agents.ppo import PPO
    from fggrl.episode import Setup

    seed = np.random.SeedSequence(TUNING_SEED)
    for cand in TUNING:
        params = replace(PPO, **cand)
        cells = []
        for t in tasks(Setup.load()):
            t0 = time.perf_counter()
            r = run_one("ppo", t, 100, seed, action_set="legal", protocol=Protocol(), ppo_steps=budget,
                        ppo_params=params)
            m = run_metrics(r.evaluation)
            cells.append(f"{t.name}: eval return {m['return']:.3f}/step, mean margin {m['mean_margin']:.2f} cm, "
                         f"share >= 7 cm {m['share_at_least_7cm']:.2f}, falls/100 {m['falls_per_100']:.1f} "
                         f"({time.perf_counter() - t0:.0f} s)")
        print(f"{cand}: " + "; ".join(cells), flush=True)


def main() -> None:
    if "--plot-from" in sys.argv:
        import json

        from fggrl.agents.benchmark import plot_curves

        i, j = sys.argv.index("--plot-from"), sys.argv.index("--out")
        outputs = []
        for arg_ in sys.argv[i + 1:j]:  # FILE or FILE:AGENT,AGENT (only those agents' curves of that file)
            name, _, only = arg_.partition(":")
            out = json.loads(open(name).read())
            if only:
                keep = set(only.split(","))
                out["curves"] = [c for c in out["curves"] if c["agent"] in keep]
            outputs.append(out)
        plot_curves(outputs, sys.argv[j + 1])
        return
    steps, ppo_steps = arg("--steps", 20_000), arg("--ppo-steps", 200_000)
    if "--memory" in sys.argv:
        from fggrl.agents.fggrl_agent import memory_profile, task_setup
        from fggrl.episode import Setup
        from fggrl.specs.paths import SPECS_DIR

        seeds = np.random.SeedSequence(0).spawn(arg("--seeds", 10))
        for name, spec in (("fggrl (literal)", None), ("fggrl-section6", SPECS_DIR / "learning-section6.toml")):
            m = memory_profile(task_setup(Setup.load(learning=spec), 1, steps), seeds)
            src = ", ".join(f"{k} {v:.1%}" for k, v in m["sources"].items())
            print(f"{name}: over the last 1,000 of {steps:,} steps x {len(seeds)} seeds: "
                  f"{m['memorized_states']:.1f} memorized states, {m['memorized_transitions']:.1f} transitions; "
                  f"sources: {src}")
        return
    if "--ppo-tuning" in sys.argv:
        ppo_tuning(ppo_steps)
        return
    if "--default" in sys.argv:
        from fggrl.agents.benchmark import DEFAULT_AGENTS, run_benchmark

        t = time.perf_counter()
        run_benchmark(DEFAULT_AGENTS, 10, 20000, 0, 2)
        print(f"fggrl benchmark agents (defaults, 2 jobs): {time.perf_counter() - t:.0f} s (target < 1800 s)")
        return
    rates(steps, ppo_steps)


if __name__ == "__main__":
    main()
