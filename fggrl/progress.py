"""Progress bars on stderr: one rule for every command that can run past a few seconds.

A bar is drawn by tqdm and shows the count done against the total, the rate and the time left. It is drawn
only where a person watches: when stderr is a terminal, and not for ``--json``, whose reader wants the one
object and nothing else (``fggrl run --progress`` asks for it anywhere). ``fggrl.cli`` sets the rule of the
running command (``configure``); a caller of the library that sets nothing gets a bar on a terminal only.
Nothing is printed, and tqdm is not imported, when no bar is drawn.
"""

from __future__ import annotations

import sys
import threading
from typing import Callable, Iterable, Iterator, TypeVar

T = TypeVar("T")

_RULE = {"json": False, "forced": False}
MININTERVAL = 0.5  # seconds between two redraws of a bar


def configure(*, json: bool = False, forced: bool = False) -> None:
    """The rule of the running command: no bar with ``json``; a bar even off a terminal when ``forced``."""
    _RULE.update(json=bool(json), forced=bool(forced))


def shown() -> bool:
    """Whether a bar is drawn now, by the rule above."""
    if _RULE["forced"]:
        return True
    if _RULE["json"]:
        return False
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):  # no stderr, or a closed one
        return False


def _tqdm(**kw):
    from tqdm import tqdm

    # no monitor thread (a pool forks only a process that runs no other thread: fggrl.batch.runner), and a
    # thread lock instead of tqdm's default multiprocessing one (no semaphore made for a bar)
    tqdm.monitor_interval = 0
    if not isinstance(getattr(tqdm, "_lock", None), type(threading.RLock())):
        tqdm.set_lock(threading.RLock())
    return tqdm(file=sys.stderr, dynamic_ncols=True, mininterval=MININTERVAL, smoothing=0.1, **kw)


class Bar:
    """A bar of ``total`` ``unit``s (``desc`` before it); ``update(n)`` as they are done, ``close()`` at the end,
    or use it in a ``with`` block. ``show`` overrides the rule (None: ``shown()``)."""

    def __init__(self, total: int, unit: str, desc: str | None = None, *, initial: int = 0,
                 show: bool | None = None):
        self.total, self.done = total, initial
        self._bar = None
        if (shown() if show is None else show) and total > 0:
            self._bar = _tqdm(total=total, unit=unit, desc=desc, initial=initial)

    @property
    def drawn(self) -> bool:
        return self._bar is not None

    def update(self, n: int = 1) -> None:
        self.done += n
        if self._bar is not None:
            self._bar.update(n)

    def reach(self, done: int) -> None:
        """Move the bar to ``done`` units (a count the caller keeps itself)."""
        if done > self.done:
            self.update(done - self.done)

    def close(self) -> None:
        if self._bar is not None:
            bar, self._bar = self._bar, None
            bar.close()

    def __enter__(self) -> Bar:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def track(items: Iterable[T], total: int, unit: str, desc: str | None = None,
          size: Callable[[T], int] | None = None) -> Iterator[T]:
    """``items`` as they come, a bar of ``total`` ``unit``s moving by ``size(item)`` (1 if not given) for each."""
    with Bar(total, unit, desc) as bar:
        for item in items:
            bar.update(1 if size is None else size(item))
            yield item
