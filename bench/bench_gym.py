"""Speed of the environments, the exact optimum and the agent benchmark.

    .venv/bin/python bench/bench_gym.py [--agents] [--vector-only]

- check_env on each environment plus 10,000 steps with random masked actions (target: < 2 s);
- vector environments (gymnasium.make_vec, sync and async) of 1, 4 and 8 copies: environment steps
  per second against one environment stepped by hand, the same random masked choices, in this run;
- the exact optimum for each speed and objective (target: < 10 s each);
- with --agents, the default agent benchmark (`fggrl benchmark agents`, target: < 30 min on 2 cores).
Medians of repeats; the baseline, measured in the same process, is 10,000 random draws among 80
legal actions alone (what the simplest agent loop pays), so the ratio says what the environment adds.
"""

from __future__ import annotations

import statistics
import sys
import time
import warnings


def timed(fn, repeat: int = 3) -> float:
    out = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return statistics.median(out)


def env_run(env_id: str, steps: int = 10_000) -> None:
    import gymnasium
    import numpy as np
    from gymnasium.utils.env_checker import check_env

    import fggrl.gym  # noqa: F401

    env = gymnasium.make(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env.unwrapped)
    rng = np.random.default_rng(0)
    _, info = env.reset(seed=0)
    for _ in range(steps):
        legal = np.flatnonzero(info["action_mask"])
        _, _, term, trunc, info = env.step(int(legal[rng.integers(len(legal))]))
        if term or trunc:
            _, info = env.reset()


def one_env_rate(env_id: str, steps: int) -> float:
    """Environment steps per second of one environment, random masked actions (no checker)."""
    import gymnasium
    import numpy as np

    import fggrl.gym  # noqa: F401

    env = gymnasium.make(env_id)
    rng = np.random.default_rng(0)
    _, info = env.reset(seed=0)
    t = time.perf_counter()
    for _ in range(steps):
        legal = np.flatnonzero(info["action_mask"])
        _, _, term, trunc, info = env.step(int(legal[rng.integers(len(legal))]))
        if term or trunc:
            _, info = env.reset()
    rate = steps / (time.perf_counter() - t)
    env.close()
    return rate


def vector_rate(env_id: str, copies: int, mode: str, steps: int) -> float:
    """Environment steps per second of a vector of ``copies`` (steps: environment steps in all)."""
    import gymnasium
    import numpy as np

    import fggrl.gym  # noqa: F401

    envs = gymnasium.make_vec(env_id, num_envs=copies, vectorization_mode=mode)
    rng = np.random.default_rng(0)
    _, info = envs.reset(seed=0)
    t = time.perf_counter()
    for _ in range(max(1, steps // copies)):
        actions = [int(rng.choice(np.flatnonzero(m))) for m in info["action_mask"]]
        _, _, _, _, info = envs.step(np.array(actions))
    rate = copies * max(1, steps // copies) / (time.perf_counter() - t)
    envs.close()
    return rate


def vectors(steps: int = 8000, repeat: int = 3) -> None:
    """Each round measures one environment and every vector in turn, so that a change of load between
    rounds touches them alike; medians over the rounds."""
    configs = [(mode, copies) for mode in ("sync", "async") for copies in (1, 4, 8)]
    for env_id in ("fggrl/FreeGait-v0", "fggrl/FiveLegged-v0"):
        rates: dict = {}
        for _ in range(repeat):
            rates.setdefault("one", []).append(one_env_rate(env_id, steps))
            for c in configs:
                rates.setdefault(c, []).append(vector_rate(env_id, c[1], c[0], steps))
        one = statistics.median(rates["one"])
        print(f"{env_id}: one environment {one:,.0f} steps/s (median of {repeat} rounds, {steps:,} steps each)")
        for mode, copies in configs:
            r = statistics.median(rates[(mode, copies)])
            print(f"  {mode:<5} x{copies}: {r:>8,.0f} steps/s ({r / one:.2f}x one environment)")


def baseline(steps: int = 10_000) -> None:
    import numpy as np

    rng = np.random.default_rng(0)
    legal = np.arange(80)  # a state's legal actions (80: the median at v = 1)
    for _ in range(steps):
        int(legal[rng.integers(len(legal))])


def main() -> None:
    from fggrl.episode import Setup
    from fggrl.optimum import OBJECTIVES, best_cycle, gait_graph

    tables = Setup.load().tables
    env_run("fggrl/FreeGait-v0", 100)  # warm up imports and caches
    vectors()
    if "--vector-only" in sys.argv:
        return
    base = timed(baseline)
    print(f"baseline: 10,000 random draws among 80 legal actions  {base:.3f} s")
    for env_id in ("fggrl/FreeGait-v0", "fggrl/FiveLegged-v0"):
        t = timed(lambda: env_run(env_id))
        print(f"{env_id}: check_env + 10,000 steps  {t:.3f} s (median of 3; {t / base:.1f}x baseline; target < 2 s)")
    for v in (1, 2, 3, 4):
        for obj in OBJECTIVES:
            t = timed(lambda: best_cycle(gait_graph(tables, v), obj))
            print(f"optimum v={v} {obj:<11} {t:.3f} s (median of 3; target < 10 s)")
    for leg in (6, 2):
        t = timed(lambda: best_cycle(gait_graph(tables, 1, leg, space="model"), "min-margin"))
        print(f"optimum v=1 leg {leg} lifted min-margin {t:.3f} s")
    if "--agents" in sys.argv:
        from fggrl.agents.benchmark import DEFAULT_AGENTS, run_benchmark

        t = time.perf_counter()
        run_benchmark(DEFAULT_AGENTS, 10, 20000, 0, 2)  # both action sets, evaluation and learning curves
        print(f"fggrl benchmark agents (defaults, 2 jobs): {time.perf_counter() - t:.1f} s (target < 1800 s; "
              "each agent's steps per second: bench/bench_agents.py)")


if __name__ == "__main__":
    main()
