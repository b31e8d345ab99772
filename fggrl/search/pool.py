"""The search's worker processes: episodes of many setups at once, stopped with the search on any signal.

Episode i of a run with seed S uses ``fggrl.rng.episode_seed(S, i)`` and the chunks are folded in
episode order, so a count depends on the setup, the episodes and the seed only, never on ``jobs``.

The workers ignore Ctrl-C and SIGHUP (the terminal sends them to the whole process group: the search
decides, in one place, how to stop) and die with the search: on SIGTERM it terminates them, and if it
is killed outright (SIGKILL) the kernel kills them too (Linux ``PR_SET_PDEATHSIG``), so no worker is
ever left running trials on its own.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import sys
import threading

from fggrl.batch import runner
from fggrl.batch.summary import Tally
from fggrl.episode import Setup

_PR_SET_PDEATHSIG = 1
_BLOCKED = {signal.SIGINT, signal.SIGTERM, signal.SIGHUP}


def _worker_init() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGHUP, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
        except (OSError, AttributeError):
            pass
    signal.pthread_sigmask(signal.SIG_UNBLOCK, _BLOCKED)  # blocked by the parent across the fork


class EpisodePool:
    """``jobs`` worker processes (none for one job: the episodes run here)."""

    def __init__(self, jobs: int, setup: Setup | None = None):
        self.jobs = runner.cap_jobs(jobs)
        self._pool = None
        if self.jobs > 1:
            from fggrl.kernel.run import load_compiled
            from fggrl.runtime.models import compiled

            if setup is not None:
                load_compiled(setup, compiled())  # compile (or load) the kernel once, here: the workers find it
            method = "fork" if hasattr(os, "fork") and threading.active_count() == 1 else "spawn"
            old = signal.pthread_sigmask(signal.SIG_BLOCK, _BLOCKED)  # no signal inside a half-made worker
            try:
                self._pool = multiprocessing.get_context(method).Pool(self.jobs, initializer=_worker_init)
            finally:
                signal.pthread_sigmask(signal.SIG_SETMASK, old)

    def tallies(self, setups: list[Setup], episodes: int, seed: int) -> list[Tally]:
        """``episodes`` episodes of run seed ``seed`` of each setup, one Tally per setup."""
        payloads = [runner.payload(s) for s in setups]
        keys = [runner.payload_key(p) for p in payloads]
        tasks = list(runner.tasks_for(len(setups), episodes, seed, self.jobs))
        args = [(keys[t.point], payloads[t.point], t.start, t.seeds) for t in tasks]
        if self._pool is None:
            results = [runner.run_chunk(*a) for a in args]
        else:
            pending = self._pool.starmap_async(runner.run_chunk, args, chunksize=1)
            while not pending.ready():  # a short wait at a time: a signal is handled at once
                pending.wait(0.2)
            results = pending.get()
        out = [Tally.of(s) for s in setups]
        for t, summaries in zip(tasks, results):  # tasks come in episode order within each setup
            for s in summaries:
                out[t.point].add(s)
        return out

    def close(self) -> None:
        if self._pool is not None:
            self._pool.close()
            self._pool.join()
            self._pool = None

    def terminate(self) -> None:
        """Stop the workers now (SIGTERM each), and wait until they are gone."""
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool = None

    def __enter__(self) -> "EpisodePool":
        return self

    def __exit__(self, kind, exc, tb) -> None:
        if kind is None:
            self.close()
        else:
            self.terminate()
