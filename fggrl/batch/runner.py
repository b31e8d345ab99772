"""Running many episodes: in this process, in a pool of local processes, or on a Dask cluster.

Episode i of a run with seed S always uses ``fggrl.rng.episode_seeds(S, N)[i]``, so the results
are the same whatever the number of processes and whatever the executor. Episodes travel in
chunks; a worker builds the tables of a setup once and keeps them for the chunks that follow.

An episode runs its machines (the shipped ones when ``machines=None``) on one of two engines: the
compiled interpreter (fggrl.kernel, the default) or the event-driven runtime (fggrl.runtime, without a
log; the reference, two to three orders of magnitude slower). Both give the same summaries.

Every pool of local processes in fggrl is a ``worker_pool``: its workers leave stop signals to the
command (fggrl.signals), and when the command stops (a signal, an error) they are ended with it, never
left behind.
"""

from __future__ import annotations

import gc
import hashlib
import itertools
import math
import os
import pickle
import signal
import sys
import threading
import time
from collections import deque
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Callable, Iterator

from fggrl.batch import ENGINES
from fggrl.batch.summary import Tally
from fggrl.episode import Setup
from fggrl.errors import UsageError
from fggrl.progress import Bar
from fggrl.rng import episode_seed
from fggrl.signals import STOP_SIGNALS, Terminated, note_arrival

EXECUTORS = ("local", "dask")

CONNECT_TIMEOUT = "5s"  # how long to try to reach a Dask scheduler
IN_FLIGHT = 4  # chunks submitted ahead per worker
END_WAIT = 2.0  # seconds a stopped pool's worker has to end on SIGTERM before it is killed
POLL = 0.2  # seconds between two looks, by a command waiting on its pool, at whether a stop signal came
PR_SET_PDEATHSIG = 1  # prctl(2): the signal a process gets when its parent dies (Linux)


def _start_worker(parent: int, initializer, initargs) -> None:
    """In each pool worker, first: Ctrl-C (which a terminal sends to every process of the command) and
    the command's own handlers are the command's, not the worker's; SIGTERM ends the worker at once; on
    Linux the worker also ends if the command dies without stopping it (kill -9)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGHUP, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)  # blocked by _Pool._spawn_process across the fork
    if sys.platform.startswith("linux"):
        import ctypes

        try:
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
        except (OSError, AttributeError):  # no prctl in this libc: the pool still stops its workers itself
            pass
        if os.getppid() != parent:  # the command died before prctl took effect
            os._exit(128 + signal.SIGTERM)
    if initializer is not None:
        initializer(*initargs)


def stop_workers(pool) -> None:
    """End ``pool``'s workers now (SIGTERM, then SIGKILL after END_WAIT), dropping the work not yet done."""
    from concurrent.futures import Future

    processes = list((pool._processes or {}).values())  # the pool's own table; gone after shutdown

    # when its workers end, the pool marks each pending item broken; on a cancelled one (pool.map cancels
    # what it has not read) Python 3.11 fails with InvalidStateError: such an item gets a stand-in future
    for item in list(pool._pending_work_items.values()):  # (a copy: the pool's thread changes the table)
        if item.future.cancelled():
            item.future = Future()
    for p in processes:
        if p.exitcode is None:
            p.terminate()
    deadline = time.monotonic() + END_WAIT
    for p in processes:
        p.join(max(0.0, deadline - time.monotonic()))
        if p.exitcode is None:
            p.kill()
            p.join()
    # a worker ended while it sent a result leaves part of a message in the result pipe, and the pool's thread
    # waits in its read for the rest for ever (the workers dead, this process holds the pipe's other end):
    # with that end closed too, the read ends (EOF), the thread marks the pool broken, and shutdown returns
    writer = getattr(getattr(pool, "_result_queue", None), "_writer", None)
    if writer is not None:
        writer.close()
    pool.shutdown(wait=True)  # the pool marks the work not done as broken (cancelling it here races with that)


def _pool_class():
    from concurrent.futures import ProcessPoolExecutor

    class _Pool(ProcessPoolExecutor):
        """Starts each worker with the stop signals blocked (they wait, and are taken after the fork, never
        inside its hooks or in the new worker before it has set its own handlers); none after a stop."""

        stopped: int | None = None  # the stop signal that ended the workers

        def submit(self, fn, /, *args, **kwargs):
            """As ProcessPoolExecutor.submit, refused once a stop signal ended the workers: the pool's thread,
            failing the pending work as it finds them gone, must not see the table of work grow meanwhile
            (Python 3.11: "dictionary changed size during iteration", printed by that thread)."""
            if self.stopped is not None:
                raise Terminated(self.stopped)
            return super().submit(fn, *args, **kwargs)

        def map(self, fn, *iterables, timeout=None, chunksize=1):
            """The results in order, as ProcessPoolExecutor.map, without cancelling the rest on an error: a
            cancel racing with the pool marking its work broken makes Python 3.11 print InvalidStateError."""
            if timeout is not None or chunksize != 1:
                return super().map(fn, *iterables, timeout=timeout, chunksize=chunksize)
            futures = [self.submit(fn, *args) for args in zip(*iterables)]
            return (self.result(f) for f in futures)

        def result(self, future):
            """``future.result()``, looking every POLL seconds whether a stop signal ended the workers: the
            command then stops, whether or not the pool's own thread has noticed (it may be stuck: stop_workers)."""
            from concurrent.futures import TimeoutError

            while True:
                if self.stopped is not None:
                    raise Terminated(self.stopped)
                try:
                    return future.result(POLL)
                except TimeoutError:
                    continue

        def first_done(self, futures) -> set:
            """The futures of ``futures`` that are done, once one is, looking for a stop signal as ``result``."""
            from concurrent.futures import FIRST_COMPLETED, wait

            while True:
                if self.stopped is not None:
                    raise Terminated(self.stopped)
                finished, _ = wait(futures, POLL, return_when=FIRST_COMPLETED)
                if finished:
                    return finished

        def _spawn_process(self):
            if self.stopped is not None:
                raise Terminated(self.stopped)
            blocked = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
            try:
                super()._spawn_process()
            finally:
                signal.pthread_sigmask(signal.SIG_SETMASK, blocked)

    return _Pool


def _end_workers(pool, signum: int, frame) -> None:
    """The pool's stop-signal handler: end every worker (SIGTERM) and raise nothing here; whoever waits on
    the pool then finds it broken, and the pool's block raises Terminated."""
    if pool.stopped is not None or not note_arrival(signum):
        return
    pool.stopped = signum
    for p in list((pool._processes or {}).values()):
        try:
            os.kill(p.pid, signal.SIGTERM)
        except (ProcessLookupError, TypeError):  # gone already, or not started
            pass


@contextmanager
def worker_pool(jobs: int, initializer=None, initargs: tuple = (), method: str | None = None):
    """A ProcessPoolExecutor of ``jobs`` workers (``method``: fork, spawn or the platform's default) that
    never outlives the block: a stop signal ends every worker at once and the block raises Terminated;
    leaving it on an error ends them too."""
    import functools
    import multiprocessing

    context = multiprocessing.get_context(method)
    pool = _pool_class()(jobs, mp_context=context, initializer=_start_worker,
                         initargs=(os.getpid(), initializer, initargs))
    main = threading.current_thread() is threading.main_thread()
    handler = functools.partial(_end_workers, pool)
    previous = {s: signal.signal(s, handler) for s in STOP_SIGNALS
                if main and signal.getsignal(s) != signal.SIG_IGN}
    try:
        try:
            yield pool
        except BaseException:
            stop_workers(pool)
            if pool.stopped is not None:
                raise Terminated(pool.stopped) from None  # (the pool's own error on the way: a broken pool)
            raise
        if pool.stopped is not None:
            stop_workers(pool)
            raise Terminated(pool.stopped)
        pool.shutdown(wait=True)
    finally:
        for s, old in previous.items():
            signal.signal(s, old)  # (the program's, which ignores the signals after a first: fggrl.signals)


@dataclass(frozen=True)
class Task:
    """Episodes ``start .. start + count - 1`` of one setup."""

    point: int  # which setup (a sweep has several; a Monte Carlo run one)
    start: int
    count: int
    run_seed: int

    @property
    def seeds(self) -> tuple:
        """Their seeds: ``episode_seeds(run_seed, N)[i]``, made without spawning the other N - count."""
        return tuple(episode_seed(self.run_seed, i) for i in range(self.start, self.start + self.count))


def payload(setup: Setup, machines: tuple | None = None, engine: str = "compiled") -> tuple:
    """What a worker needs to rebuild ``setup`` (its tables are rebuilt there, never shipped), its machines
    as (where, text) pairs (None: the shipped ones) and the engine that runs them."""
    texts = None if machines is None else tuple((m.path, m.text) for m in machines)
    return setup.robot, setup.learning, setup.experiment, dict(setup.paths), texts, engine


def payload_key(p: tuple) -> str:
    return hashlib.sha256(pickle.dumps(p)).hexdigest()[:20]


_SETUPS: dict[str, Callable] = {}  # per worker process: an episode function per setup, tables built once
KEPT_SETUPS = 4  # how many a worker keeps (a sweep's points come in order, so a few suffice)


def _machines_of(p: tuple) -> tuple | None:
    if p[4] is None:
        return None
    from fggrl.runtime.models import machine_from_text

    return tuple(machine_from_text(text, where) for where, text in p[4])


def _episode_function(p: tuple) -> Callable:
    """``episode(seed, index) -> EpisodeSummary`` for the payload ``p``, on its engine."""
    setup, machines = Setup(*p[:4]), _machines_of(p)
    if p[5] == "compiled":
        from fggrl.kernel.run import KernelSetup
        from fggrl.runtime.models import compiled

        return KernelSetup(setup, None, compiled(machines)).summary
    from fggrl.batch.summary import summarize
    from fggrl.runtime.models import load_machines
    from fggrl.runtime.runner import run_episode

    machines = machines or load_machines()
    return lambda seed, i: summarize(run_episode(setup, seed, episode=i, machines=machines), setup, i)


def _prepared(key: str, p: tuple) -> Callable:
    """The episode function of the setup ``p``, built once per process."""
    episode = _SETUPS.get(key)
    if episode is None:
        if len(_SETUPS) >= KEPT_SETUPS:
            _SETUPS.pop(next(iter(_SETUPS)))
        episode = _SETUPS[key] = _episode_function(p)
    return episode


def run_chunk(key: str, p: tuple, start: int, seeds) -> list:
    """Worker side: run and summarise episodes ``start ..`` of the setup ``p``."""
    episode = _prepared(key, p)
    # episodes allocate many small objects and create no reference cycles: the cyclic collector would
    # only rescan the growing caches (about 10% of the time), so it rests while a chunk runs
    enabled = gc.isenabled()
    gc.disable()
    try:
        return [episode(seed, start + i) for i, seed in enumerate(seeds)]
    finally:
        if enabled:
            gc.enable()


def usable_cpus() -> int:
    """The CPUs this process may run on: its affinity where the system has one, else os.cpu_count()."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0)) or 1
    return os.cpu_count() or 1


def cap_jobs(jobs: int) -> int:
    """At most one local worker per usable CPU: more would only share the CPUs, each with its own memory."""
    return max(1, min(jobs, usable_cpus()))


def tasks_for(n_points: int, episodes: int, seed: int, jobs: int) -> Iterator[Task]:
    """Chunks of every point's episodes, made as they are needed: small enough to balance ``jobs``
    workers and show progress, big enough that a chunk costs more than shipping it."""
    size = max(1, min(200, math.ceil(episodes * n_points / (max(1, jobs) * 16))))
    return (Task(pt, s, min(size, episodes - s), seed) for pt in range(n_points) for s in range(0, episodes, size))


class Progress(Bar):
    """The bar of a study's episodes (fggrl.progress): ``enabled`` None follows the command's rule."""

    def __init__(self, total: int, label: str = "episodes", enabled: bool | None = None):
        super().__init__(total, label, show=enabled)


def _local(setups: list[Setup], tasks: Iterator[Task], jobs: int, done: Callable, machines, engine: str) -> None:
    payloads = [payload(s, machines, engine) for s in setups]
    keys = [payload_key(p) for p in payloads]
    if jobs <= 1:
        for t in tasks:
            done(t, run_chunk(keys[t.point], payloads[t.point], t.start, t.seeds))
        return
    # fork is fastest (the workers inherit the imports); never fork a process that runs threads
    method = "fork" if hasattr(os, "fork") and threading.active_count() == 1 else "spawn"
    if engine == "compiled":  # compile (or load) the kernel once here: forked workers inherit it, spawned ones
        from fggrl.kernel.run import load_compiled  # find it in the cache
        from fggrl.runtime.models import compiled

        load_compiled(setups[0], compiled(machines))
        if method == "fork":  # and the first setups' episode functions, tables built, ready to run
            for key, p in list(zip(keys, payloads))[:KEPT_SETUPS]:
                _prepared(key, p)
    with worker_pool(jobs, method=method) as pool:
        running: dict = {}
        for t in itertools.chain(tasks, [None]):  # a few chunks in flight: memory flat in the episodes
            if t is not None:
                running[pool.submit(run_chunk, keys[t.point], payloads[t.point], t.start, t.seeds)] = t
            while running and (t is None or len(running) >= IN_FLIGHT * jobs):
                for f in pool.first_done(running):
                    done(running.pop(f), f.result())


def _dask(setups: list[Setup], tasks: Iterator[Task], scheduler: str | None, done: Callable, machines,
          engine: str) -> None:
    try:
        from distributed import Client
    except ImportError:
        raise UsageError("--executor dask needs Dask: pip install 'fggrl[cluster]'") from None
    if not scheduler:
        raise UsageError("--executor dask needs --scheduler ADDRESS (e.g. tcp://10.0.0.5:8786)")
    try:  # a malformed address is refused before a Client exists (a half-made Client is noisy at exit)
        from distributed.comm import get_address_host_port, parse_address
        from distributed.comm.registry import get_backend

        scheme = parse_address(scheduler)[0]
        get_backend(scheme)
        if scheme != "inproc":
            get_address_host_port(scheduler)
    except ValueError as exc:
        raise UsageError(f"cannot reach the Dask scheduler at {scheduler}: {exc}") from None
    try:
        client = Client(scheduler, timeout=CONNECT_TIMEOUT, set_as_default=False)
    except Exception as exc:  # noqa: BLE001 - any failure to connect is the user's to fix
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise UsageError(f"cannot reach the Dask scheduler at {scheduler}: {reason}") from None
    try:
        plain = [payload(s, machines, engine) for s in setups]
        keys = [payload_key(p) for p in plain]
        payloads = [client.scatter(p, broadcast=True) for p in plain]
        queue: deque = deque()
        for t in itertools.chain(tasks, [None]):  # in submission order, a window of chunks in flight
            if t is not None:
                queue.append((client.submit(run_chunk, keys[t.point], payloads[t.point], t.start, t.seeds,
                                            pure=False), t))
            while queue and (t is None or len(queue) >= IN_FLIGHT * max(1, len(client.nthreads()))):
                f, task = queue.popleft()
                done(task, f.result())
    finally:
        client.close()


def run(setups: list[Setup], episodes: int, seed: int, jobs: int = 1, executor: str = "local",
        scheduler: str | None = None, progress: Progress | None = None, machines: tuple | None = None,
        point_done: Callable[[int, Tally], None] | None = None, engine: str = "compiled") -> list[Tally]:
    """``episodes`` episodes of each setup, each summarised and folded into the setup's Tally in
    episode order (whatever order the chunks finish in): one Tally per setup.

    ``machines`` (leg, supervisor; None: the shipped ones) run on ``engine`` (ENGINES);
    ``point_done(i, tally)`` is called as soon as every episode of setup i is in."""
    if executor not in EXECUTORS:
        raise UsageError(f"unknown executor {executor!r} (expected one of: {', '.join(EXECUTORS)})")
    if episodes < 1:
        raise UsageError(f"--episodes must be at least 1, got {episodes}")
    if jobs < 1:
        raise UsageError(f"--jobs must be at least 1, got {jobs}")
    if engine not in ENGINES:
        raise UsageError(f"unknown engine {engine!r} (expected one of: {', '.join(ENGINES)})")
    if executor == "local":
        jobs = cap_jobs(jobs)
    tallies = [Tally.of(s) for s in setups]
    waiting: list[dict[int, list]] = [{} for _ in setups]  # chunks that finished before an earlier one

    def done(task: Task, summaries: list) -> None:
        pending, tally = waiting[task.point], tallies[task.point]
        pending[task.start] = summaries
        while tally.episodes in pending:
            for s in pending.pop(tally.episodes):
                tally.add(s)
        if progress is not None:
            progress.update(task.count)
        if tally.episodes == episodes and point_done is not None:
            point_done(task.point, tally)

    tasks = tasks_for(len(setups), episodes, seed, jobs)
    try:
        if executor == "local":
            _local(setups, tasks, jobs, done, machines, engine)
        else:
            _dask(setups, tasks, scheduler, done, machines, engine)
    finally:
        if progress is not None:
            progress.close()
    return tallies
