"""The search's worker processes: episodes of many setups at once, stopped with the search on any signal.

Episode i of a run with seed S uses ``fggrl.rng.episode_seed(S, i)`` and the chunks are folded in
episode order, so a count depends on the setup, the episodes and the seed only, never on ``jobs``.

The workers are a ``fggrl.batch.runner.worker_pool``, as every pool of fggrl: they leave Ctrl-C and SIGHUP
to the search (a terminal sends them to the whole process group: the search decides, in one place, how to
stop), a stop signal to the search alone ends them and the search stops at its next wait on them, and if
the search is killed outright (SIGKILL) the kernel ends them too (Linux ``PR_SET_PDEATHSIG``), so no worker
is ever left running trials on its own.
"""

from __future__ import annotations

import os
import threading
from contextlib import ExitStack

from fggrl.batch import runner
from fggrl.batch.summary import Tally
from fggrl.episode import Setup


class EpisodePool:
    """``jobs`` worker processes (none for one job: the episodes run here)."""

    def __init__(self, jobs: int, setup: Setup | None = None):
        self.jobs = runner.cap_jobs(jobs)
        self._pool = None
        self._stack = ExitStack()
        if self.jobs > 1:
            from fggrl.kernel.run import load_compiled
            from fggrl.runtime.models import compiled

            if setup is not None:
                load_compiled(setup, compiled())  # compile (or load) the kernel once, here: the workers find it
            method = "fork" if hasattr(os, "fork") and threading.active_count() == 1 else "spawn"
            self._pool = self._stack.enter_context(runner.worker_pool(self.jobs, method=method))

    def tallies(self, setups: list[Setup], episodes: int, seed: int) -> list[Tally]:
        """``episodes`` episodes of run seed ``seed`` of each setup, one Tally per setup."""
        payloads = [runner.payload(s) for s in setups]
        keys = [runner.payload_key(p) for p in payloads]
        tasks = list(runner.tasks_for(len(setups), episodes, seed, self.jobs))
        args = [(keys[t.point], payloads[t.point], t.start, t.seeds) for t in tasks]
        if self._pool is None:
            results = [runner.run_chunk(*a) for a in args]
        else:
            results = list(self._pool.map(runner.run_chunk, *zip(*args)))  # a stop signal is seen at once
        out = [Tally.of(s) for s in setups]
        for t, summaries in zip(tasks, results):  # tasks come in episode order within each setup
            for s in summaries:
                out[t.point].add(s)
        return out

    def close(self) -> None:
        """Let the workers finish and end (a stop signal that came meanwhile raises Terminated here)."""
        self._pool = None
        self._stack.close()

    def __enter__(self) -> "EpisodePool":
        return self

    def __exit__(self, kind, exc, tb) -> None:
        self._pool = None
        self._stack.__exit__(kind, exc, tb)
