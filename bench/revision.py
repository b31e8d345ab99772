"""An older revision of fggrl, exported beside this one, for benchmarks that measure both in one run."""

from __future__ import annotations

import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def export(rev: str, into: Path, *paths: str) -> Path:
    """``git archive`` of ``rev`` (only ``paths`` when given) unpacked into ``into``; returns ``into``."""
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", rev, *paths], check=True, capture_output=True)
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive.stdout, check=True)
    return into
