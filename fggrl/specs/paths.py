"""Where fggrl finds its files: the shipped specs and machines, the user's files, the logs.

The repository keeps ``specs/`` and ``machines/`` at its top; pyproject.toml maps them into the
package as ``fggrl.shipped_specs`` and ``fggrl.shipped_machines``, so an editable install (which reads
the checkout) and a regular one (which copies them into site-packages) find them the same way, with
importlib.resources. A path a user gives is relative to the current folder; a relative one that is not
there but names a shipped file (``specs/learning-section6.toml``, ``machines``) is the shipped one, and one
line on stderr says which file was used. ``fggrl init`` copies the shipped files into a folder for editing.
Runs write their logs into ``./logs`` of the current folder.
"""

from __future__ import annotations

import multiprocessing
import sys
from importlib.resources import files
from pathlib import Path

from fggrl.errors import UsageError



def _shipped(package: str, folder: str) -> Path:
    try:
        return Path(str(files(package)))
    except ModuleNotFoundError:  # an editable install made before pyproject.toml mapped the folder: reinstall
        return Path(__file__).resolve().parents[2] / folder


SPECS_DIR = _shipped("fggrl.shipped_specs", "specs")
MACHINES_DIR = _shipped("fggrl.shipped_machines", "machines")
LOGS_DIR = Path("logs")  # relative: the current folder's, wherever fggrl is installed
SHIPPED = {"specs": SPECS_DIR, "machines": MACHINES_DIR}  # the folder name a user writes -> the shipped folder
_said: set[str] = set()


def user_path(path) -> Path:
    """``path`` relative to the current folder; if it is relative, missing here, and names a shipped file or
    folder (``specs/...``, ``machines/...``), the shipped one, said once on stderr."""
    p = Path(path)
    if p.is_absolute() or p.exists() or not p.parts or p.parts[0] not in SHIPPED:
        return p
    shipped = SHIPPED[p.parts[0]].joinpath(*p.parts[1:])
    if not shipped.exists():
        return p  # the loader names the missing file as the user wrote it
    if str(p) not in _said and multiprocessing.parent_process() is None:  # workers stay quiet
        _said.add(str(p))
        from fggrl.signals import command

        print(f"{command()}: {p} is not in this folder; using the shipped {shipped} (fggrl init copies it here)",
              file=sys.stderr)
    return shipped


def named_by(source, name) -> Path:
    """A spec that the spec file ``source`` names: beside it, else in the folder above it (the specs/ that holds
    experiments/, sweeps/ and searches/, as ``fggrl init`` copies it), else the shipped one."""
    p = Path(name)
    if p.is_absolute():
        return p
    if source:
        for folder in (Path(source).parent, Path(source).parent.parent):
            if (folder / p).exists():
                return folder / p
    return SPECS_DIR / p


def spec_path(path, default_name: str) -> Path:
    """``path`` (see user_path), or the shipped spec ``default_name`` under specs/."""
    return user_path(path) if path is not None else SPECS_DIR / default_name


def machine_files(folder) -> tuple[Path, Path]:
    """``leg.toml`` and ``supervisor.toml`` of the folder given as ``--machines``."""
    folder = user_path(folder)
    if not folder.is_dir():
        what = "no such folder" if not folder.exists() else "not a folder"
        raise UsageError(f"--machines {folder}: {what} (expected a folder holding leg.toml and supervisor.toml)")
    return folder / "leg.toml", folder / "supervisor.toml"


def output_folder(path, option: str) -> Path:
    """The folder ``path`` (created if missing), checked writable before any work is done for it."""
    import os

    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise UsageError(f"{option} {folder}: not a folder (a file of that name exists)")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"{option} {folder}: cannot create the folder ({exc.strerror or exc})") from None
    if not os.access(folder, os.W_OK | os.X_OK):
        raise UsageError(f"{option} {folder}: the folder is not writable")
    return folder


def output_file(path, option: str) -> Path:
    """The file ``path``, its folder created if missing, checked writable before any work is done for it."""
    import os

    file = Path(path)
    if file.is_dir():
        raise UsageError(f"{option} {file}: is a folder (expected a file name)")
    output_folder(file.parent, option)
    if file.exists() and not os.access(file, os.W_OK):
        raise UsageError(f"{option} {file}: the file is not writable")
    return file
