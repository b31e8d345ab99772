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


def _marker(where: Path, part: str) -> Path:
    # numba keys its cache by each source's modification time and size, so do we
    key = "-".join(f"{int(st.st_mtime)}-{st.st_size}" for st in (p.stat() for p in SOURCES))
    return where / f"fggrl-{part}-{key}.ok"


def is_warm(where: Path, part: str = "kernel") -> bool:
    """Whether this part's compiled code (the interpreter's "kernel", the runtime's "rules") is in the cache."""
    return _marker(where, part).exists()


def mark_warm(where: Path, part: str = "kernel") -> None:
    try:
        where.mkdir(parents=True, exist_ok=True)
        _marker(where, part).write_text("compiled\n")
    except OSError:  # a read-only cache only costs a compile per run
        pass
