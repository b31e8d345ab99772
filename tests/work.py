"""What a command did before it answered, told by what ran and never by the clock (a loaded machine makes any
quick refusal slow): ``with no_work(): main(argv)`` fails if any function that runs an episode, a study, a
physics robot, an agent or a worker pool was entered meanwhile, in this process or one of its threads;
``lines_run(call)`` counts the lines of fggrl's code that a call runs, a measure of its work that a loaded
machine does not change."""

from __future__ import annotations

import sys
import threading
from contextlib import contextmanager
from pathlib import Path

PACKAGE = str(Path(__file__).resolve().parents[1] / "fggrl") + "/"
INSTALLED = "/fggrl/"  # (a plain install runs the package from site-packages)

# The work a refusal must come before: (file under fggrl/, function). Importing a module, defining its classes,
# loading and validating specs are not work; running an episode, a study or a pool is.
WORK = (
    ("kernel/learner.py", "_choose"), ("kernel/learner.py", "end_of_iteration"),  # the runtime's episode steps
    ("kernel/run.py", "run"),                                                    # the compiled interpreter
    ("runtime/runner.py", "run_episode"),                                        # the event-driven runtime
    ("batch/runner.py", "_local"), ("batch/runner.py", "_dask"), ("batch/runner.py", "worker_pool"),
    ("batch/runner.py", "run_chunk"),                                            # a study's chunks and its pool
    ("physics/robot.py", "__init__"),                                            # a MuJoCo robot built
    ("physics/study.py", "run_study"), ("physics/compare.py", "_map"),
    ("agents/benchmark.py", "run_one"), ("optimum.py", "best_cycle"),           # an agent, the exact optimum
    ("search/optimize.py", "run_search"),
)


def _relative(filename: str) -> str | None:
    if filename.startswith(PACKAGE):
        return filename[len(PACKAGE):]
    at = filename.rfind(INSTALLED)
    return filename[at + len(INSTALLED):] if at >= 0 else None


def is_work(filename: str, function: str) -> bool:
    where = _relative(filename)
    return where is not None and (where, function) in WORK


@contextmanager
def no_work():
    """Record every function of fggrl entered inside the block; fail if one of WORK was."""
    entered: set[tuple[str, str]] = set()

    def profile(frame, event, arg):
        if event == "call":
            code = frame.f_code
            if is_work(code.co_filename, code.co_name):
                entered.add((_relative(code.co_filename), code.co_name))

    old = sys.getprofile()
    sys.setprofile(profile)
    threading.setprofile(profile)
    try:
        yield entered
    finally:
        sys.setprofile(old)
        threading.setprofile(None)
    assert not entered, f"work ran before the refusal: {sorted(entered)}"


def lines_run(call, limit: int | None = None) -> int:
    """How many lines of fggrl's own code ``call()`` runs (each pass of a loop counts); past ``limit`` lines
    it is stopped with an AssertionError (work without end fails there, not by a timeout)."""
    count = 0

    def local(frame, event, arg):
        nonlocal count
        if event == "line":
            count += 1
            if limit is not None and count > limit:
                raise AssertionError(f"more than {limit:,} lines of fggrl run")
        return local

    def calls(frame, event, arg):
        return local if _relative(frame.f_code.co_filename) is not None else None

    old = sys.gettrace()
    sys.settrace(calls)
    try:
        call()
    finally:
        sys.settrace(old)
    return count
