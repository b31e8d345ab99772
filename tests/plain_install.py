"""A plain (non-editable) install of the checkout, for the tests that run fggrl as a user who installed it
(tests/test_install.py, tests/test_doc_commands.py; the session fixture ``installed`` is in conftest.py).

The package is built with setuptools' build_py from pyproject.toml -- the step that lays out a wheel's
files, package-dir mapping and package data included -- into a temporary folder, and run from another
one with ``python -S``, so that the editable install of the checkout cannot lend it anything.
"""

import hashlib
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def stable_folder() -> Path:
    """A folder of the temporary directory named after this checkout, the same from one session to the next:
    the episode kernel compiled for the install's path stays in the numba cache (files keep their mtimes).
    Each pytest-xdist worker has its own (gw0, gw1, ...): one worker's build never empties another's install."""
    checkout = hashlib.sha1(str(ROOT).encode()).hexdigest()[:12]
    worker = os.environ.get("PYTEST_XDIST_WORKER", "")
    return Path(tempfile.gettempdir()) / "fggrl-plain-install" / (f"{checkout}-{worker}" if worker else checkout)


def build(lib: Path, build_base: Path) -> Path:
    """Lay out the package into ``lib`` (emptied first), as a wheel would install it."""
    shutil.rmtree(lib, ignore_errors=True)
    lib.mkdir(parents=True)
    subprocess.run([sys.executable, "-c", "from setuptools import setup; setup()", "-q", "build",
                    "--build-base", str(build_base), "build_py", "--build-lib", str(lib)],
                   cwd=ROOT, check=True, capture_output=True, timeout=120)
    return lib


def python(lib: Path, cwd: Path, code: str, *argv: str, timeout: float = 120) -> subprocess.CompletedProcess:
    """Run ``code`` on the built package alone (plus the venv's dependencies), in ``cwd``."""
    head = (f"import sys; sys.path[:0] = [{str(lib)!r}, {sysconfig.get_paths()['purelib']!r}]; import fggrl; "
            f"assert fggrl.__file__.startswith({str(lib)!r}), fggrl.__file__; ")
    return subprocess.run([sys.executable, "-S", "-c", head + code, *argv], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout)


def fggrl(lib: Path, cwd: Path, *argv: str) -> subprocess.CompletedProcess:
    return python(lib, cwd, "from fggrl.cli import main; sys.exit(main(sys.argv[1:]))", *argv)
