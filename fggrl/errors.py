"""User-facing errors: each carries one line that the command line prints instead of a traceback, and the
exit code of the one rule every command follows (the README's "Exit codes"):

- 0 (OK): the command did what it was asked;
- 1 (VERDICT): it ran, and its answer is a failure: violations (check, verify), a replay that differs, a
  robot fault that stopped a run;
- 2 (USAGE): it could not run on what it was given: a bad or missing value, a file that is missing or is
  not what the option names, a port in use, a missing extra (``require``);
- 128 + the signal's number (130 Ctrl-C, 143 SIGTERM, 129 SIGHUP): a stop signal (fggrl.signals).

Each line starts with the subcommand that prints it (``fggrl run: ...``, ``fggrl dips: stopped by Ctrl-C``).

Every error of the project survives a process boundary (a worker of a process pool pickles what it
raises, the parent unpickles it): ``Portable`` rebuilds the exception from its message and attributes,
whatever its ``__init__`` takes, instead of calling ``__init__`` again with the message alone.
"""


def one_line(text) -> str:
    """``text`` with every unprintable character (a newline, a terminal escape) written as its escape."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(text))


def _rebuilt(cls, args: tuple, state: dict):
    error = cls.__new__(cls)
    BaseException.__init__(error, *args)
    error.__dict__.update(state)
    return error


class Portable:
    """Mixin for an exception class: pickles as its message and attributes, never through ``__init__``."""

    def __reduce__(self):
        return _rebuilt, (type(self), self.args, dict(self.__dict__))


OK, VERDICT, USAGE = 0, 1, 2  # the exit codes above; a signal's is fggrl.signals.Terminated.exit_code


class FggrlError(Portable, Exception):
    """An error a user can act on: what was given cannot be used. ``exit_code`` is what the command line exits
    with (USAGE; a Verdict's is VERDICT)."""

    exit_code = USAGE


class Verdict(FggrlError):
    """The command ran and its answer is a failure (a robot fault that stopped the run, a log that cannot be
    replayed for what it holds)."""

    exit_code = VERDICT


class SpecError(FggrlError):
    """A malformed or inconsistent spec: names the file and the key."""

    def __init__(self, file, key: str, problem: str):
        self.file, self.key, self.problem = str(file), key, problem
        where = f"{self.file}: {key}: " if key else f"{self.file}: "
        super().__init__(one_line(where + problem))


class UsageError(FggrlError):
    """A bad argument on the command line (unknown speed, malformed state string...)."""


def require(module: str, extra: str, what: str):
    """``module`` imported, or a UsageError naming the extra that installs it: ``pip install 'fggrl[extra]'``."""
    import importlib

    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name != module.partition(".")[0]:
            raise  # the module is there but something it needs is not: a real fault, shown as such
        raise UsageError(f"{what} needs {module}: pip install 'fggrl[{extra}]'") from None


class MachineStuck(Verdict):
    """No transition of the supervisor fits: the machine definition misses a case."""

    @classmethod
    def at(cls, path: str, trigger: str, state: str, step: int) -> "MachineStuck":
        """What both engines (the runtime, the compiled interpreter) say."""
        return cls(one_line(f"{path}: no {trigger!r} transition from {state!r} fits (step {step})"))


class MachineLivelock(Verdict):
    """The supervisor fired more events in one step than its machine allows without waiting again."""

    @classmethod
    def at(cls, path: str, step: int, bound: int, state: str, trigger: str) -> "MachineLivelock":
        return cls(one_line(f"{path}: step {step} fired {bound} events without the machine waiting again "
                            f"(machine.max_events_per_step): stopped in state {state!r} before trigger {trigger!r}"))


class MoveRefused(Verdict):
    """A commanded leg move that the leg machine's guards refuse: a bug in whoever commanded it."""

    @classmethod
    def at(cls, leg: int, move: str, state, target, v) -> "MoveRefused":
        return cls(f"leg {leg}: {move} {state} -> {target} at v={v} is not a legal move")
