"""Where the compiled kernel is kept: the user's cache directory, set before numba is imported.

numba keys a cached function by its own source file only, not by the functions it inlines from other
files, nor by the module constants it freezes in: after an edit of rules.py alone, the interpreter's
cached code would still run the old rules. So the cache folder is named by a hash of every source the
compiled code is made of, and a changed source compiles afresh, in a folder of its own.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
import time
from functools import lru_cache
from pathlib import Path

# the compiled code is made of these (codes.py: the constants the interpreter freezes in)
SOURCES = tuple(Path(__file__).with_name(n) for n in ("rules.py", "interpreter.py", "judge.py", "codes.py"))
PREFIX = "kernel-"
STALE_DAYS = 7  # another version's folder unused this long is removed (a live one may be another checkout's)


@lru_cache(maxsize=1)
def _base() -> Path:
    """``NUMBA_CACHE_DIR`` as the user set it (unset or empty: fggrl's directory in the user cache), read once:
    prepare() points the variable at the folder inside it."""
    given = os.environ.get("NUMBA_CACHE_DIR")
    if given:
        return Path(given)
    from platformdirs import user_cache_dir

    return Path(user_cache_dir("fggrl")) / "numba"


@lru_cache(maxsize=1)
def digest() -> str:
    h = hashlib.sha256()
    for p in SOURCES:
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def cache_dir() -> Path:
    """The folder of this version of the kernel's compiled code."""
    return _base() / f"{PREFIX}{digest()}"


def prepare() -> Path:
    """Point numba at the cache directory (before the kernel's functions are defined) and return it."""
    where = cache_dir()
    os.environ["NUMBA_CACHE_DIR"] = str(where)  # (worker processes inherit it)
    numba = sys.modules.get("numba")
    if numba is not None:  # imported by someone else first: its config has read the environment already
        numba.config.CACHE_DIR = str(where)
    return where


def _marker(where: Path, part: str) -> Path:
    return where / f"fggrl-{part}.ok"


def is_warm(where: Path, part: str = "kernel") -> bool:
    """Whether this part's compiled code (the interpreter's "kernel", the runtime's "rules") is in the cache."""
    return _marker(where, part).exists()


def mark_warm(where: Path, part: str = "kernel") -> None:
    """Note that ``part`` is compiled; remove the folders of other versions of the kernel left unused."""
    try:
        where.mkdir(parents=True, exist_ok=True)
        _marker(where, part).write_text("compiled\n")
        for old in where.parent.glob(f"{PREFIX}*"):
            if old != where and old.is_dir() and time.time() - old.stat().st_mtime > STALE_DAYS * 86400:
                shutil.rmtree(old, ignore_errors=True)
    except OSError:  # a read-only cache only costs a compile per run
        pass
