"""Where the compiled kernel is kept: the user's cache directory, set before numba is imported."""

from __future__ import annotations

import os
import sys
from pathlib import Path

SOURCES = tuple(Path(__file__).with_name(n) for n in ("rules.py", "interpreter.py", "judge.py"))  # numba recompiles when they change


def cache_dir() -> Path:
    """``NUMBA_CACHE_DIR`` when the user set it, else fggrl's directory in the user cache (platformdirs)."""
    given = os.environ.get("NUMBA_CACHE_DIR")
    if given:
        return Path(given)
    from platformdirs import user_cache_dir

    return Path(user_cache_dir("fggrl")) / "numba"


def prepare() -> Path:
    """Point numba at the cache directory (before the kernel's functions are defined) and return it."""
    where = cache_dir()
    if not os.environ.get("NUMBA_CACHE_DIR"):  # unset or empty (numba would then write beside the sources)
        os.environ["NUMBA_CACHE_DIR"] = str(where)
    numba = sys.modules.get("numba")
    if numba is not None:  # imported by someone else first: its config has read the environment already
        numba.config.CACHE_DIR = str(where)
    return where


def _marker(where: Path) -> Path:
    # numba keys its cache by each source's modification time and size, so do we
    key = "-".join(f"{int(st.st_mtime)}-{st.st_size}" for st in (p.stat() for p in SOURCES))
    return where / f"fggrl-kernel-{key}.ok"


def is_warm(where: Path) -> bool:
    """Whether this kernel's compiled code is already in the cache (so nothing will be compiled)."""
    return _marker(where).exists()


def mark_warm(where: Path) -> None:
    try:
        where.mkdir(parents=True, exist_ok=True)
        _marker(where).write_text("compiled\n")
    except OSError:  # a read-only cache only costs a compile per run
        pass
