"""fggrl search stopped by a signal: one line, its exit code, no worker left, the storage consistent."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import optuna
import pytest

from fggrl.specs.paths import SPECS_DIR

TABLE1 = SPECS_DIR / "experiments" / "paper-table1.toml"


def _children(pid: int) -> list[int]:
    try:
        return [int(p) for p in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    except OSError:
        return []


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("signum, to_group, code", [(signal.SIGINT, True, 130), (signal.SIGTERM, False, 143)])
def test_a_signal_stops_the_search_and_its_workers(tmp_path, signum, to_group, code):
    spec = tmp_path / "sig.toml"
    spec.write_text(f'name = "sig"\nexperiment = "{TABLE1}"\n[screening]\nepisodes = [300, 600]\n'
                    '[confirmation]\ntop = 1\nreplicates = 1\nepisodes = 10\nseed = 50\n'
                    '[sampler]\nstartup_trials = 4\nbatch = 4\n[space]\n'
                    '"learning.readings.p_u" = ["mean", "sum-capped", "max"]\n'
                    '"learning.readings.draw" = ["proportional", "greedy"]\n'
                    '"learning.readings.history_at_reset" = ["clear", "keep"]\n')
    db = tmp_path / "s.db"
    proc = subprocess.Popen([sys.executable, "-m", "fggrl", "search", str(spec), "--trials", "40", "--jobs", "2",
                             "--storage", f"sqlite:///{db}"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    try:
        deadline = time.time() + 60
        while len(_children(proc.pid)) < 2 and time.time() < deadline and proc.poll() is None:
            time.sleep(0.05)
        workers = _children(proc.pid)
        assert len(workers) >= 2, "the search started no workers"
        time.sleep(1.0)  # inside a batch
        if to_group:
            os.killpg(proc.pid, signum)  # Ctrl-C in a terminal reaches the whole group
        else:
            os.kill(proc.pid, signum)
        _, err = proc.communicate(timeout=120)  # (a search that ignored the signal runs 40 trials: longer)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == code, err
    lines = err.strip().splitlines()
    assert lines[-1].startswith("fggrl search: stopped by") and "resume" in lines[-1], err
    assert all("Traceback" not in line for line in lines), err
    assert lines == lines[-1:], err  # (no progress bar: stderr is not a terminal)
    deadline = time.time() + 5
    while any(_alive(w) for w in workers) and time.time() < deadline:
        time.sleep(0.05)
    assert not any(_alive(w) for w in workers), "a worker outlived the search"
    states = [t.state.name for t in optuna.load_study(study_name="sig", storage=f"sqlite:///{db}").trials]
    assert "RUNNING" not in states
