"""Where the shipped specs and machines live: beside the package in the project tree."""

from __future__ import annotations

import os
from pathlib import Path

PROJECT_ROOT = Path(os.environ.get("FGGRL_HOME", Path(__file__).resolve().parents[2]))
SPECS_DIR = PROJECT_ROOT / "specs"
MACHINES_DIR = PROJECT_ROOT / "machines"
LOGS_DIR = PROJECT_ROOT / "logs"


def spec_path(path, default_name: str) -> Path:
    """``path`` as given, or the shipped spec ``default_name`` under specs/."""
    return Path(path) if path is not None else SPECS_DIR / default_name
