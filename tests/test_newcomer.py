"""What a newcomer trips on: python -m fggrl, --machines for `machines show`, one default seed,
where the plots went, --jobs capped at the CPUs, the virtual robot's fault flags, the run figure."""

import subprocess
import sys

import pytest

from fggrl.batch import runner
from fggrl.cli import build_parser, main
from fggrl.episode import Setup
from fggrl.commands import DEFAULT_SEED
from fggrl.specs.paths import MACHINES_DIR


def test_python_dash_m_fggrl_is_the_command_line():
    done = subprocess.run([sys.executable, "-m", "fggrl", "state", "3-0-3-0-3-3"], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 0 and done.stdout.startswith("state [3 0 3 0 3 3]")


def test_machines_show_reads_the_folder_given_like_run(tmp_path, capsys):
    folder = tmp_path / "mine"
    folder.mkdir()
    for name in ("leg", "supervisor"):
        text = (MACHINES_DIR / f"{name}.toml").read_text()
        (folder / f"{name}.toml").write_text(text.replace('doc = "', 'doc = "MINE ', 1))
    assert main(["machines", "show", "--machines", str(folder)]) == 0
    out = capsys.readouterr().out
    assert out.count("MINE ") == 2 and str(folder / "supervisor.toml") in out
    assert main(["machines", "show", "--machines", str(folder / "leg.toml")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not a folder" in err


def test_run_and_montecarlo_share_one_default_seed():
    parser = build_parser()
    assert parser.parse_args(["run"]).seed == parser.parse_args(["montecarlo"]).seed == DEFAULT_SEED


def test_montecarlo_says_where_it_wrote_the_plots(tmp_path, capsys):
    out = tmp_path / "plots"
    assert main(["montecarlo", "--episodes", "2", "--jobs", "1", "--plots", str(out)]) == 0
    text = capsys.readouterr().out
    assert f"plots: {out / 'success.png'} and {out / 'cycle-steps.png'}" in text
    assert main(["montecarlo", "--episodes", "2", "--jobs", "1", "--plots", str(out / "success.png")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--plots" in err and "not a folder" in err


class NoPool:
    def __init__(self, *a, **k):
        raise AssertionError("a process pool was started")


def test_jobs_are_capped_at_the_usable_cpus(monkeypatch, capsys):
    monkeypatch.setattr(runner, "usable_cpus", lambda: 1)
    monkeypatch.setattr("concurrent.futures.ProcessPoolExecutor", NoPool)
    assert main(["montecarlo", "--episodes", "3", "--jobs", "1000", "--json"]) == 0
    captured = capsys.readouterr()
    assert '"jobs": 1' in captured.out
    assert captured.err == "fggrl: --jobs 1000 capped at 1, the number of CPUs this process may use\n"
    tallies = runner.run([Setup.load()], 2, 0, jobs=1000)  # the runner caps too, for library use
    assert tallies[0].episodes == 2


def test_sweep_caps_its_jobs_too(monkeypatch, capsys, tmp_path):
    monkeypatch.setattr(runner, "usable_cpus", lambda: 1)
    monkeypatch.setattr("concurrent.futures.ProcessPoolExecutor", NoPool)
    sweep = tmp_path / "s.toml"
    sweep.write_text('name = "s"\n[[vary]]\nkey = "learning.readings.p_u"\nvalues = ["max"]\n')
    code = main(["sweep", str(sweep), "--episodes", "2", "--jobs", "64", "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 0, err
    assert "--jobs 64 capped at 1" in err


@pytest.mark.parametrize("flags, words", [
    (["--switches", "closed"], "switches stuck closed"),
    (["--silent-after", "40", "--garbage-after", "7"], "silent after 40 commands, garbage after 7 commands"),
    (["--disconnect-after", "3", "--disable-leg", "6"], "leg 6 disabled, disconnect after 3 commands"),
])
def test_virtual_robot_flags_set_its_faults(flags, words):
    from fggrl.hardware.cli import faults_of

    args = build_parser().parse_args(["virtual-robot", *flags])
    faults = faults_of(args)
    described = ", ".join(([f"leg {', '.join(map(str, args.disable_leg))} disabled"] if args.disable_leg else [])
                          + faults.describe())
    assert described == words


def test_virtual_robot_refuses_a_negative_count(capsys):
    assert main(["virtual-robot", "--silent-after", "-1"]) == 2
    err = capsys.readouterr().err
    assert "--silent-after" in err and "'-1'" in err and err.count("\n") == 1


def test_the_run_figure_shows_the_margins_that_matter_falls_and_only_the_steps_run():
    from fggrl.plots import fig4_figure
    from fggrl.runtime.runner import run_episode

    setup = Setup.load()
    records = [r for r in run_episode(setup, 0, steps=440) if r.step >= 380]  # D into E: leg 6 fails at 401
    fig = fig4_figure(records, setup.experiment.epochs, min_margin_cm=setup.robot.min_margin_cm)
    margin = fig.axes[2]
    assert fig.axes[-1].get_xlim() == (379.5, 440.5)
    assert any(list(ln.get_ydata()) == [2.0, 2.0] for ln in margin.get_lines())  # the robot's minimum
    fell = [r for r in records if r.falls and r.source != "reset"]
    resets = [r for r in records if r.source == "reset"]
    assert fell and resets
    marked = sorted(len(c.get_offsets()) for c in margin.collections if c.get_offsets().shape[1:] == (2,))
    assert marked == sorted([len(fell), len(resets)])
    texts = {t.get_text() for t in fig.axes[0].texts}
    assert texts == {"D", "E"}  # only the epochs the steps cover are named

    early = [r for r in run_episode(setup, 0, steps=30)]
    fig = fig4_figure(early, setup.experiment.epochs, min_margin_cm=2.0)
    sixes = [c for c in fig.axes[2].collections if c.get_label().startswith("success 6 cm")]
    assert len(sixes) == 1 and [tuple(p) for p in sixes[0].get_segments()[0]] == [(0.5, 6.0), (30.5, 6.0)]


def test_citation_names_this_version_and_the_paper():
    import re
    from pathlib import Path

    import fggrl

    root = Path(__file__).resolve().parents[1]
    cff = (root / "CITATION.cff").read_text()
    assert re.search(r"(?m)^version: (\S+)$", cff).group(1) == fggrl.__version__
    assert "Free gait generation with reinforcement learning for a six-legged robot" in cff
    assert "Robotics and Autonomous Systems" in cff and "start: 199" in cff and "end: 212" in cff
    assert (root / "LICENSE").read_text().startswith("MIT License")


def test_the_switches_flag_offers_every_stuck_level():
    from fggrl.commands.virtual_robot import SWITCHES
    from fggrl.hardware.virtual import Stuck

    assert set(SWITCHES) == {s.value for s in Stuck}


def test_building_the_command_line_imports_no_numpy():
    code = "import sys, fggrl.cli; fggrl.cli.build_parser(); print('numpy' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.stdout.strip() == "False", done.stderr
