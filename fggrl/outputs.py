"""Outputs that may replace a file: written beside it under a temporary name, then renamed into place.

A rename within one folder is atomic, so an error, a Ctrl-C or a kill part-way through an export, a
plot or a result table never leaves a half-written file where a good one was: the old file stays
until the new one is whole. A kill -9 may leave the temporary file (``.NAME-XXXX.SUFFIX``) behind,
never a damaged target. A target that is not a regular file (``/dev/null``, a FIFO) is written
directly, since renaming over it would replace the device itself.

``refuse_input_as_output`` stops a command before it writes over the file it reads (the same file,
also through a symbolic or a hard link).
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from pathlib import Path
from typing import IO, Callable, Iterator

from fggrl.errors import UsageError

_UMASK = os.umask(0)
os.umask(_UMASK)  # read once: a new output gets the permissions an ordinary open() would give it


def _is_special(path: Path) -> bool:
    try:
        return not stat.S_ISREG(os.stat(path).st_mode)
    except OSError:  # absent (or unreadable): an ordinary new file
        return False


def _temporary_beside(path: Path) -> tuple[int, Path]:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}-", suffix=path.suffix, dir=path.parent)
    try:
        mode = stat.S_IMODE(os.stat(path).st_mode) if path.exists() else 0o666 & ~_UMASK
        os.fchmod(fd, mode)
    except OSError:
        pass  # permissions are a courtesy; the data is what matters
    return fd, Path(tmp)


def _target(path) -> Path:
    """The file a write to ``path`` ends in: through a symbolic link, its target (the link stays)."""
    return Path(os.path.realpath(path))


@contextlib.contextmanager
def replacing(path, mode: str = "w", **open_kwargs) -> Iterator[IO]:
    """``with replacing(path) as f:`` an open file whose contents become ``path`` when the block ends
    normally; on any exception ``path`` is left as it was."""
    target = _target(path)
    if _is_special(target):
        with open(target, mode, **open_kwargs) as f:
            yield f
        return
    fd, tmp = _temporary_beside(target)
    try:
        with os.fdopen(fd, mode, **open_kwargs) as f:
            yield f
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_replacing(path, write: Callable[[Path], object]):
    """``write(p)`` writes a whole file at ``p`` (matplotlib's savefig, pyarrow): it is given a temporary
    path beside ``path`` with the same suffix, renamed to ``path`` once ``write`` returns. Returns
    what ``write`` returns."""
    target = _target(path)
    if _is_special(target):
        return write(target)
    fd, tmp = _temporary_beside(target)
    os.close(fd)
    try:
        result = write(tmp)
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return result


def same_file(a, b) -> bool:
    """Whether ``a`` and ``b`` name one file (through links too); False if either does not exist."""
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def refuse_input_as_output(output, *inputs) -> None:
    """A UsageError when ``output`` is one of ``inputs``: writing it would destroy what is being read."""
    for source in inputs:
        if same_file(output, source):
            how = "" if os.path.abspath(output) == os.path.abspath(source) else " (through a link)"
            raise UsageError(f"the output {output} is the input {source}{how}: writing it would destroy "
                             "the input; choose another file")


def no_negative_zero(value):
    """``value`` (JSON-like: dicts, lists, numbers) with every -0.0 made 0.0: a rounded -0.004 is no sign a reader
    should see (``json.dumps`` writes it as ``-0.0``)."""
    if isinstance(value, float):
        return value + 0.0  # -0.0 + 0.0 == 0.0; every other float unchanged
    if isinstance(value, dict):
        return {k: no_negative_zero(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [no_negative_zero(v) for v in value]
    return value
