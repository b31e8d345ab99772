"""Many tries of "SIGINT to a pool command's main process alone" (``kill -INT PID``, as ``timeout`` sends it),
cheaply: ``python tests/signal_tries.py TRIES SEED ARGV...`` imports fggrl once, then for each try forks a
child that runs ``fggrl ARGV`` as the program does (fggrl.cli.console, at-once exit first), waits until the
child's workers run, waits a random moment more, sends SIGINT to the child alone and waits for it.

One JSON line per try on stdout: the exit code (null: it hung and was killed), the last line on stderr, the
workers seen, and those alive after the command ended (orphans) or left as zombies while it ran.
Used by tests/test_hostile_commands.py; a fork of a warm process saves each try the imports and the kernel.
"""

from __future__ import annotations

import importlib
import json
import os
import random
import signal
import sys
import tempfile
import time

HANG = 30.0  # seconds after the signal within which the command must have ended
START = 60.0  # seconds within which its workers must have started
WORKERS = 2


def children(pid: int) -> list[int]:
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as f:
            return [int(x) for x in f.read().split()]
    except OSError:
        return []


def state(pid: int) -> str | None:
    """The process state letter of ``pid`` (``Z`` a zombie), None if it is gone."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0]
    except OSError:
        return None


def run_command(argv: list[str], err_path: str) -> None:
    """In the forked child: ``fggrl ARGV`` as the program runs it, stderr to ``err_path``; never returns."""
    fd = os.open(err_path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
    os.dup2(fd, 2)
    null = os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, 1)
    code = 1
    try:
        from fggrl import cli

        sys.argv = ["fggrl", *argv]
        cli.console()
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else 0
    finally:
        import atexit
        import threading

        threading._shutdown()  # what the interpreter does at exit: join the pools' threads...
        atexit._run_exitfuncs()  # ... and run the exit functions; a hang there is a hang of the command
        sys.stderr.flush()
        os._exit(code)


def one_try(argv: list[str], delay: float) -> dict:
    with tempfile.NamedTemporaryFile(prefix="fggrl-signal-", delete=False) as f:
        err_path = f.name
    t0 = time.monotonic()
    pid = os.fork()
    if pid == 0:
        run_command(argv, err_path)
    seen: set[int] = set()
    deadline = time.monotonic() + START
    while len(children(pid)) < WORKERS and time.monotonic() < deadline and state(pid) not in (None, "Z"):
        time.sleep(0.005)
    seen.update(children(pid))
    started = time.monotonic() - t0
    time.sleep(delay)
    seen.update(children(pid))
    os.kill(pid, signal.SIGINT)
    t1 = time.monotonic()
    zombies: set[int] = set()
    code, deadline = None, time.monotonic() + HANG
    while time.monotonic() < deadline:
        got, status = os.waitpid(pid, os.WNOHANG)
        if got:
            code = os.waitstatus_to_exitcode(status)
            break
        zombies.update(w for w in children(pid) if state(w) == "Z" and w in seen)
        time.sleep(0.01)
    stopped = time.monotonic() - t1
    if code is None:  # hung: end it and its workers, and say so
        for w in children(pid):
            os.kill(w, signal.SIGKILL)
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
    time.sleep(0.05)
    orphans = [w for w in seen if state(w) not in (None, "Z")]
    with open(err_path) as f:
        err = f.read()
    os.unlink(err_path)
    lines = err.strip().splitlines()
    return {"code": code, "last": lines[-1] if lines else "", "traceback": err if "Traceback" in err else "",
            "workers": len(seen), "orphans": orphans, "zombies_while_stopping": len(zombies), "delay": round(delay, 3),
            "started_s": round(started, 2), "stopped_s": round(stopped, 2)}


def warm(argv: list[str]) -> None:
    """Import what the command imports, here, once (each forked try inherits it)."""
    import fggrl.cli
    from fggrl.episode import Setup
    from fggrl.kernel.run import load_compiled
    from fggrl.runtime.models import compiled

    fggrl.cli.build_parser().parse_args(argv)  # every command module imported, the arguments good
    setup = Setup.load()
    load_compiled(setup, compiled())  # the compiled kernel, loaded from its cache
    setup.tables  # the tables of the shipped robot (fggrl.model.tables.build_tables keeps them)
    for module in HEAVY.get(argv[0], ()):
        importlib.import_module(module)


HEAVY = {"search": ("fggrl.search.optimize", "fggrl.search.confirm", "fggrl.search.effects"),
         "benchmark": ("fggrl.agents.benchmark", "fggrl.agents.faults"),
         "physics": ("fggrl.physics.compare",), "robot-study": ("fggrl.physics.study",)}


def main() -> None:
    tries, seed, argv = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3:]
    signal.signal(signal.SIGINT, signal.default_int_handler)  # as a terminal leaves it, even if started in the
    warm(argv)  # background (a shell's background job ignores SIGINT, and fggrl keeps an ignored signal so)
    rng = random.Random(seed)
    for _ in range(tries):
        print(json.dumps(one_try(argv, rng.uniform(0.0, 0.3))), flush=True)


if __name__ == "__main__":
    main()
