"""fggrl montecarlo: seeds that do not depend on the number of processes or the executor, the
public JSON shape, and one-line errors (section 6's 1000-episode experiment, in small)."""

from __future__ import annotations

import json
import sys

import pytest

from fggrl.batch import runner
from fggrl.batch.montecarlo import run_montecarlo
from fggrl.batch.summary import Tally
from fggrl.cli import main
from fggrl.episode import Setup
from fggrl.errors import UsageError
from fggrl.rng import episode_seeds


@pytest.fixture(scope="module")
def setup():
    return Setup.load()


@pytest.fixture(scope="module")
def local_run(setup):
    return run_montecarlo(setup, 24, 11, jobs=1, progress=False)


def test_results_do_not_depend_on_the_number_of_processes(setup, local_run):
    two = run_montecarlo(setup, 24, 11, jobs=2, progress=False)
    assert two.tally == local_run.tally and two.tally.episodes == 24
    assert two.to_json()["failures"] == local_run.to_json()["failures"]


def test_an_episode_depends_only_on_its_own_seed(setup, local_run):
    # whatever the chunking and the order the chunks run in, episode i is the same; and a shorter
    # run is a prefix of a longer one (SeedSequence.spawn keys children by index)
    p = runner.payload(setup)
    key = runner.payload_key(p)
    whole = runner.run_chunk(key, p, 0, episode_seeds(11, 24))
    tasks = list(runner.tasks_for(1, 24, 11, jobs=7))
    assert len(tasks) > 1 and sum(t.count for t in tasks) == 24
    again = [s for t in reversed(tasks) for s in runner.run_chunk(key, p, t.start, t.seeds)]
    assert sorted(again, key=lambda s: s.episode) == whole
    tally = Tally.of(setup)
    for s in whole:
        tally.add(s)
    assert tally == local_run.tally
    first8 = Tally.of(setup)
    for s in whole[:8]:
        first8.add(s)
    assert run_montecarlo(setup, 8, 11, progress=False).tally == first8


def test_chunks_that_finish_out_of_order_are_folded_in_episode_order(setup, monkeypatch, local_run):
    real = runner._local

    def reversed_local(setups, tasks, jobs, done, machines, engine):
        finished = []
        real(setups, tasks, jobs, lambda t, s: finished.append((t, s)), machines, engine)
        for t, s in reversed(finished):
            done(t, s)

    monkeypatch.setattr(runner, "_local", reversed_local)
    assert run_montecarlo(setup, 24, 11, jobs=1, progress=False).tally == local_run.tally


def test_dask_gives_the_same_results_as_the_local_run(setup, local_run):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, protocol="tcp",
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        mc = run_montecarlo(setup, 24, 11, jobs=2, executor="dask", scheduler=cluster.scheduler_address,
                            progress=False)
    assert mc.tally == local_run.tally


def test_dask_errors_are_one_line(setup, monkeypatch):
    monkeypatch.setattr(runner, "CONNECT_TIMEOUT", "1s")
    with pytest.raises(UsageError, match="cannot reach the Dask scheduler at tcp://127.0.0.1:9") as exc:
        run_montecarlo(setup, 2, 0, executor="dask", scheduler="tcp://127.0.0.1:9", progress=False)
    assert "\n" not in str(exc.value)
    with pytest.raises(UsageError, match="missing port number"):
        run_montecarlo(setup, 2, 0, executor="dask", scheduler="localhost", progress=False)
    monkeypatch.setitem(sys.modules, "distributed", None)  # as if the cluster extra were not installed
    with pytest.raises(UsageError, match=r"pip install 'fggrl\[cluster\]'"):
        run_montecarlo(setup, 2, 0, executor="dask", scheduler="tcp://127.0.0.1:9", progress=False)


def test_json_has_the_public_shape(capsys):
    assert main(["montecarlo", "--episodes", "50", "--seed", "3", "--jobs", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["episodes"] == 50 and out["seed"] == 3
    assert set(out["success"]) == {"A", "C", "E", "all"}
    assert all(isinstance(n, int) and 0 <= n <= 50 for n in out["success"].values())
    assert out["success"]["all"] <= min(out["success"][k] for k in "ACE")
    assert out["paper"] == {"episodes": 1000, "success": {"A": 891, "C": 996, "E": 685, "all": 604}}
    assert out["seconds"] > 0
    for k, (lo, hi) in out["ci95"].items():
        assert lo <= out["rate"][k] <= hi
    assert out["failures"]["E"]["falls_per_episode"] > 0  # leg 6 fails in epoch E: the robot falls


def test_report_and_overrides_on_the_command_line(capsys):
    assert main(["montecarlo", "--episodes", "4", "--jobs", "1", "--set", "learning.readings.p_u=max"]) == 0
    out = capsys.readouterr().out
    assert "paper" in out and "891/1000" in out
    assert main(["montecarlo", "--episodes", "4", "--set", "learning.readings.nope=1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("fggrl montecarlo:") and "learning.readings.nope" in err and "\n" not in err


def test_plots_are_written(tmp_path, capsys):
    assert main(["montecarlo", "--episodes", "6", "--jobs", "1", "--plots", str(tmp_path)]) == 0
    for name in ("success.png", "cycle-steps.png"):
        assert (tmp_path / name).stat().st_size > 1000
