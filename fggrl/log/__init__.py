"""The MCAP log of a run: topics and schemas, the writer, the robust reader, info and CSV export.

See docs/log-topics.md for the topics; fggrl.log.topics is where they are defined. The names below
are imported when first used, so that a command that writes no log (``fggrl montecarlo``) does not
load the MCAP library.
"""

from importlib import import_module

_WHERE = {"LogContents": "fggrl.log.reader", "read_log": "fggrl.log.reader", "LogError": "fggrl.log.errors",
          "LogWriter": "fggrl.log.writer"}
__all__ = sorted(_WHERE)


def __getattr__(name: str):
    if name in _WHERE:
        return getattr(import_module(_WHERE[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
