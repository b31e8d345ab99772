"""One module per group of subcommands; each defines ``add_parsers(subparsers)``.

Keep imports here light: heavy modules are imported inside the handlers, so that start-up stays fast.
"""

DEFAULT_SEED = 0  # the seed of `fggrl run` and `fggrl montecarlo` when none is given (docs/reproduction.md uses it)


invocation: list[str] = []  # the arguments of the running command line (fggrl.cli.main sets them; plots cite them)


def command_line() -> str:
    """The running command as a user would type it, e.g. ``fggrl sweep specs/sweeps/x.toml`` ('' if none)."""
    import shlex

    return shlex.join(["fggrl", *invocation]) if invocation else ""
