"""Ctrl-C, SIGTERM and SIGHUP stop a command the same way: safely, and never in the middle of a write.

Inside ``stop_on_signals()`` each of the three raises ``Terminated`` (a KeyboardInterrupt) in the
main thread, so every ``except KeyboardInterrupt`` and ``finally`` on the way out runs: the
supervisor's halt, the robot's safe stop, the end of the log. Two things make that clean-up whole:

- ``critical()`` marks a write that must not be cut (one log record, one command line to a servo
  controller): a signal arriving inside waits until the write is done;
- once one signal has arrived, further ones are ignored, so a second cannot cut the clean-up short
  (SIGKILL still can);
- a signal that arrives inside an import is taken a moment later, once the import is done (an
  exception raised inside an extension's start-up can come out as an ImportError).

Commands with something to undo use it: ``fggrl run`` and ``virtual-robot`` (the robot, the log).
A worker pool (fggrl.batch.runner.worker_pool) raises nothing from its handler: raised inside the
pool's own locks or fork hooks, an exception can hold a lock for ever or be ignored; its handler
ends the workers, and the command stops when it next waits on them.

A command stopped this way exits with 128 + the signal's number, as a shell reports it (130 for
Ctrl-C, 143 for SIGTERM, 129 for SIGHUP).

The program installs ``exit_at_once`` as its first line (``fggrl/__main__.py``, ``fggrl.cli.console``):
before the command line is read and after the command has returned, nothing is under way, so a stop
signal ends the program at once with its code and one line. A signal the program was started with
ignored (``nohup`` ignores SIGHUP, a shell's background job SIGINT) stays ignored. Before the
program's first line the interpreter is starting: a signal there is Python's (SIGTERM and SIGHUP end
the process, which a shell reports as 143 and 129).
"""

from __future__ import annotations

import os
import signal
import sys
import threading
from contextlib import contextmanager

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class Terminated(KeyboardInterrupt):
    """A stop signal arrived (``signum``)."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum

    @property
    def name(self) -> str:
        return "Ctrl-C" if self.signum == signal.SIGINT else signal.Signals(self.signum).name

    @property
    def exit_code(self) -> int:
        return 128 + self.signum


def describe(exc: KeyboardInterrupt) -> tuple[str, int]:
    """How a stop reads in one line and its exit code: ("SIGTERM", 143), ("Ctrl-C", 130)."""
    if isinstance(exc, Terminated):
        return exc.name, exc.exit_code
    return "Ctrl-C", 128 + signal.SIGINT


class StopSignals:
    """The installed handler: raises ``Terminated`` at once, or when the last ``hold`` is released."""

    def __init__(self):
        self.pending: int | None = None
        self._holds = 0

    def _handler(self, signum, frame):
        global _arrived
        if _importing(frame):  # raised inside an import, the stop could come out as an ImportError (numpy's
            _again_soon(signum)  # C start-up turns it into one): it waits until the import is done
            return
        _arrived = signum
        for s in STOP_SIGNALS:
            signal.signal(s, signal.SIG_IGN)  # the clean-up runs once, uninterrupted
        if self._holds:
            self.pending = signum
            return
        raise Terminated(signum)

    def hold(self) -> None:
        """From now on a stop signal waits for the matching ``release``."""
        self._holds += 1

    def whole(self, write, *args) -> None:
        """``write(*args)`` with stop signals held: a signal never cuts it in two."""
        self._holds += 1
        try:
            write(*args)
        finally:
            self.release()

    def release(self) -> None:
        """End a ``hold``; the last one raises the stop signal that arrived meanwhile, if one did."""
        self._holds -= 1
        if not self._holds and self.pending is not None:
            signum, self.pending = self.pending, None
            raise Terminated(signum)


_active: StopSignals | None = None
_command = "fggrl"  # what the at-once exit's line names: the subcommand, once the command line is read
_arrived: int | None = None  # the stop signal a handler of this module took, if one did
_MAIN = threading.main_thread().ident


IMPORT_RETRY = 0.01  # seconds after which a stop signal that arrived inside an import is taken again


def _importing(frame) -> bool:
    """Whether ``frame`` runs inside an import (Python's import machinery is on the stack)."""
    while frame is not None:
        if frame.f_code.co_filename.startswith("<frozen importlib"):
            return True
        frame = frame.f_back
    return False


def _again_soon(signum: int) -> None:
    """Deliver ``signum`` to the main thread's handler again in IMPORT_RETRY seconds."""
    import _thread

    timer = threading.Timer(IMPORT_RETRY, _thread.interrupt_main, (signum,))
    timer.daemon = True
    timer.start()


def _ignored(signum: int) -> bool:
    """Whether the program was started with ``signum`` ignored (``nohup``, a background job): it stays so."""
    return signal.getsignal(signum) == signal.SIG_IGN


def note_arrival(signum: int) -> bool:
    """Record that ``signum`` arrived (for a handler of its own, such as a worker pool's): the program's
    at-once exit then ignores the ones after it. False when one had arrived before."""
    global _arrived
    first, _arrived = _arrived is None, signum if _arrived is None else _arrived
    return first


def name_command(name: str) -> None:
    """The subcommand that runs (``fggrl dips``): the line of a stop signal names it."""
    global _command
    _command = name


def command() -> str:
    """The subcommand that runs (``fggrl`` before the command line is read): how a notice starts its line."""
    return _command


def _exit_now(signum, frame) -> None:
    if _arrived is not None:  # a command is already stopping (or has stopped) on an earlier signal
        return
    name = "Ctrl-C" if signum == signal.SIGINT else signal.Signals(signum).name
    try:
        sys.stdout.flush()  # what the command printed before the signal
    except Exception:  # noqa: BLE001 - a closed or broken stdout: the code and the line still go out
        pass
    os.write(2, f"{_command}: stopped by {name}\n".encode())
    os._exit(128 + signum)


def exit_at_once() -> None:
    """The program's first line: a stop signal while no command runs ends it at once, with its code.

    Only for the program (not for a library that imports fggrl); ``stop_on_signals`` takes over while
    a command runs and hands back to it after.
    """
    if threading.current_thread() is not threading.main_thread():
        return
    for s in STOP_SIGNALS:
        if not _ignored(s):
            signal.signal(s, _exit_now)


@contextmanager
def stop_on_signals():
    """Turn Ctrl-C, SIGTERM and SIGHUP into ``Terminated`` while the block runs; restore the handlers after.

    Outside the main thread (where Python cannot handle signals) nothing is installed.
    """
    global _active, _arrived
    stops = StopSignals()
    if threading.current_thread() is not threading.main_thread():
        yield stops
        return
    if _active is None:
        _arrived = None
    previous = {s: signal.signal(s, stops._handler) for s in STOP_SIGNALS if not _ignored(s)}
    outer, _active = _active, stops
    try:
        yield stops
    finally:
        _active = outer
        for s, old in previous.items():
            signal.signal(s, old)


class _Critical:
    """The context of ``critical()``: holds the active handler's signals (the main thread only)."""

    __slots__ = ("stops",)

    def __enter__(self):
        stops = _active
        if stops is not None and threading.get_ident() == _MAIN:
            stops.hold()
            self.stops = stops
        else:
            self.stops = None

    def __exit__(self, *exc):
        if self.stops is not None:
            self.stops.release()


def raise_if_stopped() -> None:
    """Raise the stop signal that arrived inside ``stop_on_signals()`` if its ``Terminated`` was swallowed on
    the way (``transitions`` catches BaseException around its finalize callbacks): the handler has set the
    stop signals to be ignored by then, so without this the robot would walk on, deaf to every later signal.
    A signal held by a ``hold`` waits for its release, as ever."""
    stops = _active
    if _arrived is not None and stops is not None and not stops._holds and stops.pending is None \
            and threading.get_ident() == _MAIN:
        raise Terminated(_arrived)


def critical() -> _Critical:
    """A write that a stop signal must not cut: the signal waits until the block is done."""
    return _Critical()
