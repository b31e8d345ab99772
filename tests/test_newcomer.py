"""What a newcomer trips on: python -m fggrl, --machines for `machines show`, one default seed,
where the plots went, --jobs capped at the CPUs, the virtual robot's fault flags, the run figure."""

import re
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
    assert captured.err == "fggrl montecarlo: --jobs 1000 capped at 1, the number of CPUs this process may use\n"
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
    five = {r.legs for r in records if r.epoch == "E"} == {"five"}
    assert texts == {"D: Eq. 1", "E: Eq. 5" if five else "E: Eq. 1, then Eq. 5"}  # the epochs covered, their reward
    # the legend counts as the summary table does: every fall was retried or ended its step in a reset
    legend = fig.legends[0]
    falls, retries = sum(r.falls for r in records), sum(r.attempts - 1 for r in records)
    assert legend.get_title().get_text().endswith(f"{falls} falls = {retries} retries + {len(resets)} resets")
    assert falls == retries + len(resets)
    labels = [t.get_text() for t in legend.get_texts()]
    assert f"walked at a retry: {len(fell)} steps ({sum(r.falls for r in fell)} falls before them)" in labels

    early = [r for r in run_episode(setup, 0, steps=30)]
    fig = fig4_figure(early, setup.experiment.epochs, min_margin_cm=2.0)
    sixes = [c for c in fig.axes[2].collections if c.get_label().startswith("success 6 cm")]
    assert len(sixes) == 1 and [tuple(p) for p in sixes[0].get_segments()[0]] == [(0.5, 6.0), (30.5, 6.0)]
    assert {r.v_used for r in early} == {1} and fig.axes[-1].get_ylim() == (0.0, 2.0)  # not 0.96 to 1.04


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


# --- issue 21: a newcomer's fggrl ----------------------------------------------------------------------------

def _error_types():
    import importlib
    import inspect
    import pkgutil

    import fggrl

    found = {}
    for info in pkgutil.walk_packages(fggrl.__path__, "fggrl."):
        module = importlib.import_module(info.name)
        for obj in vars(module).values():
            if inspect.isclass(obj) and issubclass(obj, BaseException) and obj.__module__.startswith("fggrl"):
                found[f"{obj.__module__}.{obj.__qualname__}"] = obj
    return found


# Constructor arguments of the error types whose __init__ takes more than a message (the others get one).
ERROR_ARGS = {
    "fggrl.errors.SpecError": ("specs/x.toml", "readings.p_u", "expected one of ..."),
    "fggrl.commands.run.RunStopped": ("stopped by SIGTERM", 143),
    "fggrl.hardware.cli.ServerStopped": ("stopped by SIGHUP", 129),
    "fggrl.hardware.kinematics.ReachError": (3, (1.0, 2.0, -3.0), "too far"),
    "fggrl.log.reader._Stop": ("truncated", 1234, "the file ends inside a chunk"),
    "fggrl.signals.Terminated": (15,),
    "fggrl.view.live.LiveError": ("port 8765 in use", True),
}


def test_every_error_type_survives_a_process_boundary():
    """A worker pickles what it raises and the parent unpickles it: each error comes back whole."""
    import inspect
    import pickle

    types = _error_types()
    assert "fggrl.errors.SpecError" in types and len(types) >= 15
    for name, cls in types.items():
        takes_more = [p for p in list(inspect.signature(cls.__init__).parameters.values())[1:]
                      if p.kind is p.POSITIONAL_OR_KEYWORD and p.default is p.empty]
        assert name in ERROR_ARGS or len(takes_more) <= 1, f"{name}: add its arguments to ERROR_ARGS"
        error = cls(*ERROR_ARGS.get(name, ("a problem",)))
        back = pickle.loads(pickle.dumps(error))
        assert type(back) is cls and str(back) == str(error) and back.args == error.args, name
        assert vars(back) == vars(error), name


def _raise_spec_error(path):
    from fggrl.specs.learning import load_learning

    load_learning(path)


def test_a_spec_error_raised_in_a_worker_comes_back_as_itself(tmp_path):
    from concurrent.futures import ProcessPoolExecutor

    from fggrl.errors import SpecError

    bad = tmp_path / "bad.toml"
    bad.write_text("[readings\n")
    with ProcessPoolExecutor(max_workers=1) as pool:
        with pytest.raises(SpecError) as caught:
            pool.submit(_raise_spec_error, str(bad)).result(timeout=60)
    assert caught.value.file == str(bad)


@pytest.mark.parametrize("content", [None, "[readings\n", "[readings]\nbogus = 1\n"])
def test_benchmark_agents_checks_its_learning_spec_before_any_worker_starts(monkeypatch, capsys, tmp_path, content):
    import fggrl.agents.benchmark as benchmark

    spec = tmp_path / "learning.toml"
    if content is not None:
        spec.write_text(content)
    monkeypatch.setattr(benchmark, "run_benchmark", lambda *a, **k: pytest.fail("the benchmark started"))
    assert main(["benchmark", "agents", "--learning", str(spec), "--jobs", "2"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(spec) in err and "Traceback" not in err


def test_benchmark_agents_makes_the_plot_folder_and_checks_it_before_the_work(monkeypatch, capsys, tmp_path):
    import fggrl.agents.benchmark as benchmark

    (tmp_path / "file").write_text("")
    monkeypatch.setattr(benchmark, "run_benchmark", lambda *a, **k: pytest.fail("the benchmark started"))
    assert main(["benchmark", "agents", "--plot", str(tmp_path / "file" / "agents.png")]) == 2
    assert "--plot" in capsys.readouterr().err
    assert main(["benchmark", "agents", "--plot", str(tmp_path)]) == 2
    assert "is a folder" in capsys.readouterr().err
    monkeypatch.undo()
    out = tmp_path / "logs" / "bench" / "agents.png"
    assert main(["benchmark", "agents", "--seeds", "1", "--steps", "30", "--jobs", "1", "--json", "--plot",
                 str(out)]) == 0
    text = capsys.readouterr()
    assert out.stat().st_size > 0 and '"seeds": 1' in text.out and f"plot: {out}" in text.err  # where it went


def test_a_legend_below_keeps_every_entry_inside_the_figure():
    """fggrl.figures.legend_below: ten entries of a wide figure in rows, none cut off, the axes above them."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from fggrl.figures import legend_below

    fig, axes = plt.subplots(1, 2, figsize=(12, 4))
    for i in range(10):
        axes[0].plot([0, 1], [i, i], label=f"agent number {i} (legal action set)")
    handles, labels = axes[0].get_legend_handles_labels()
    bottom = legend_below(fig, handles, labels)
    fig.tight_layout(rect=(0, bottom, 1, 0.94))
    fig.canvas.draw()
    box = fig.legends[0].get_window_extent()
    assert len(fig.legends[0].get_texts()) == 10
    assert 0 <= box.x0 and box.x1 <= fig.bbox.width and 0 <= box.y0
    assert box.y1 <= min(ax.get_tightbbox().y0 for ax in axes) + 1  # the axes, their labels too, stay above it
    plt.close(fig)


@pytest.mark.parametrize("argv", [["run", "--backend", "mujoco", "--steps", "2", "--no-plot"],
                                  ["physics", "compare", "--samples", "3"],
                                  ["robot-study", "--episodes", "1"]])
def test_a_missing_mujoco_names_the_extra_in_one_line(monkeypatch, capsys, argv):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco raises ModuleNotFoundError
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "pip install 'fggrl[physics]'" in err


def test_each_extra_is_named_in_the_readme():
    import tomllib
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    extras = tomllib.loads((root / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    readme = (root / "README.md").read_text()
    assert {e for e in extras if f"fggrl[{e}]" not in readme} == set()


def test_a_relative_path_missing_here_is_the_shipped_one_said_once(monkeypatch, tmp_path, capsys):
    from fggrl.specs import paths

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(paths, "_said", set())
    assert paths.user_path("specs/learning.toml") == paths.SPECS_DIR / "learning.toml"
    assert paths.user_path("specs/learning.toml") == paths.SPECS_DIR / "learning.toml"
    assert paths.user_path("machines") == paths.MACHINES_DIR
    err = capsys.readouterr().err.splitlines()
    assert err == [f"fggrl: specs/learning.toml is not in this folder; using the shipped "
                   f"{paths.SPECS_DIR / 'learning.toml'} (fggrl init copies it here)",
                   f"fggrl: machines is not in this folder; using the shipped {paths.MACHINES_DIR} "
                   f"(fggrl init copies it here)"]
    assert paths.user_path("specs/none.toml") == paths.Path("specs/none.toml")  # the loader names it as given
    (tmp_path / "specs").mkdir()
    (tmp_path / "specs" / "learning.toml").write_text("")
    assert paths.user_path("specs/learning.toml") == paths.Path("specs/learning.toml")  # here first
    assert capsys.readouterr().err == ""


def test_init_refuses_to_overwrite_and_force_does(tmp_path, capsys):
    assert main(["init", str(tmp_path)]) == 0
    assert "fggrl run --experiment specs/experiments/paper-table1.toml" in capsys.readouterr().out
    edited = tmp_path / "specs" / "ea308.toml"
    edited.write_text("edited")
    assert main(["init", str(tmp_path)]) == 2 and edited.read_text() == "edited"
    assert main(["init", str(tmp_path), "--force"]) == 0 and edited.read_text() != "edited"


def test_dips_counts_every_last_ten_step_once():
    from fggrl.batch.dips import WINDOW, count_dips

    setup = Setup.load()
    d = count_dips(setup, 3, 1000)
    for k in "AC":
        assert sum(d.sources[k].values()) == 3 * WINDOW
        assert sum(d.dips[k].values()) == sum(d.dip_sources[k].values()) <= 3 * WINDOW
        assert all(m is None or m <= 6 for m in d.dips[k])
    assert sum(d.cycles.values()) <= 3 and sum(d.e_failed.values()) <= 3
    # the report reads as a table and sentences, not as Python dicts, and shows the tallies
    from fggrl.batch.dips import SOURCES, format_report

    text = format_report(d)
    assert not re.search(r"[{}]|'[\w.-]+': ", text), text
    for k in "AC":
        row = next(line.split() for line in text.splitlines() if line.startswith(f"{k} ") and "dips" not in line)
        assert [int(x) for x in row[1:]] == [3 * WINDOW] + [d.sources[k][s] for s, _ in SOURCES], row
    assert f"{sum(d.e_failed.values())} of 3 episodes failed" in text


def test_a_cycle_is_the_same_whichever_state_it_is_listed_from():
    from hypothesis import given, settings, strategies as st

    from fggrl.batch.dips import canonical

    @settings(max_examples=60, deadline=None)
    @given(st.lists(st.tuples(st.integers(0, 5), st.integers(0, 5)), min_size=1, max_size=6), st.integers(0, 5))
    def check(cycle, k):
        k %= len(cycle)
        assert canonical(cycle[k:] + cycle[:k]) == canonical(cycle)

    check()


def test_every_png_says_what_it_shows_and_the_command_that_made_it(monkeypatch, tmp_path):
    """Each figure a command writes: a title, every panel's axes labelled (units in the labels), a legend,
    and the command in a footnote and in the PNG's metadata."""
    from PIL import Image

    import fggrl.figures as figures

    saved = []
    real = figures.save_png

    def keep(fig, path, title, dpi=100, command=None):
        saved.append((fig, real(fig, path, title, dpi, command)))
        return saved[-1][1]

    monkeypatch.setattr(figures, "save_png", keep)
    monkeypatch.setattr("fggrl.batch.plots.save_png", keep)
    monkeypatch.chdir(tmp_path)
    sweep = tmp_path / "s.toml"
    sweep.write_text('name = "s"\nepisodes = 2\n[[vary]]\nkey = "learning.readings.p_u"\nvalues = ["max"]\n')
    runs = [["run", "--steps", "30", "--out", "run.mcap"],
            ["montecarlo", "--episodes", "3", "--jobs", "1", "--plots", "mc"],
            ["sweep", str(sweep), "--jobs", "1", "--out", "sweep"],
            ["benchmark", "agents", "--seeds", "1", "--steps", "30", "--jobs", "1", "--plot", "agents.png"]]
    for argv in runs:
        assert main(argv) == 0, argv
    assert sorted(p.name for _, p in saved) == ["agents.png", "cycle-steps.png", "run.png", "success.png",
                                                "sweep.png"]
    for fig, path in saved:
        meta = Image.open(path).text
        assert meta["Title"] == fig.get_suptitle() != "", path
        assert meta["Command"].startswith("fggrl ") and any(meta["Command"] == "fggrl " + " ".join(a)
                                                              for a in runs), path
        assert any(t.get_text() == meta["Command"] for t in fig.texts), path  # the footnote
        panels = [ax for ax in fig.axes if ax.get_visible()]
        assert all(ax.get_ylabel() for ax in panels if ax.get_subplotspec().is_first_col()), path
        bottom = [ax for ax in panels if ax.get_subplotspec().is_last_row()]
        assert bottom and all(ax.get_xlabel() for ax in bottom), path
        assert fig.legends or any(ax.get_legend() for ax in panels), path


def test_the_readmes_seed_0_figures_are_what_fggrl_run_gives():
    """README.md, "Why the default run says success ... no": each figure it quotes, from the run itself."""
    import re
    from pathlib import Path

    from fggrl.episode import epoch_records
    from fggrl.runtime.runner import run_episode

    text = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    section = text[text.index("## Why the default run"):text.index("## Section 6")]
    setup = Setup.load()
    records = run_episode(setup, DEFAULT_SEED)
    epochs = {e.name: e for e in setup.experiment.epochs}
    tail = {k: epoch_records(records, epochs[k])[-10:] for k in "ACE"}
    mean = {k: sum(r.margin for r in tail[k]) / 10 for k in "AC"}
    assert f"A's last ten margins average {mean['A']:.2f} cm, C's {mean['C']:.2f} cm" in section
    dips = {r.step: r.margin for r in tail["A"] if r.margin <= 6}
    assert dips == {int(a): 5.5 for a in re.search(r"steps (\d+)\s+and (\d+) of A are at 5.5 cm", section).groups()} \
        | {int(re.search(r"step (\d+) at 4.5", section).group(1)): 4.5}
    assert {r.margin for r in tail["C"] if r.margin <= 6} == {4.5, 5.5}
    resets = [r.step for r in tail["E"] if r.source == "reset"]
    assert f"ends in a reset at steps {resets[0]} and {resets[-1]}" in section and len(resets) == 2
    assert "`fggrl run` judges" in section and DEFAULT_SEED == 0


def test_run_and_log_export_make_their_output_folders(tmp_path, capsys):
    log = tmp_path / "new" / "dir" / "x.mcap"
    assert main(["run", "--steps", "2", "--no-plot", "--out", str(log)]) == 0 and log.stat().st_size > 0
    csv = tmp_path / "new2" / "x.csv"
    assert main(["log", "export", str(log), "--topic", "/fggrl/step", "--csv", "-o", str(csv)]) == 0
    assert csv.read_text().count("\n") == 3  # a header and the two steps
    capsys.readouterr()
    (tmp_path / "file").write_text("")
    assert main(["run", "--steps", "2", "--no-plot", "--out", str(tmp_path / "file" / "x.mcap")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--out" in err


@pytest.mark.parametrize("low", [-0.25, 0.5])
def test_a_negative_regret_is_explained_where_it_shows(monkeypatch, capsys, low):
    import fggrl.agents.benchmark as benchmark

    regret = {"mean": low, "ci95": [low, 1.0]}
    fake = type("B", (), {"to_json": lambda self: {"results": [{"regret_mean": regret, "regret_min": regret}]}})()
    monkeypatch.setattr(benchmark, "run_benchmark", lambda *a, **k: fake)
    monkeypatch.setattr(benchmark, "format_report", lambda b: "the report")
    assert main(["benchmark", "agents", "--jobs", "1"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("the report") and ("A regret below 0" in out) == (low < 0)
    assert main(["benchmark", "agents", "--jobs", "1", "--json"]) == 0
    assert "regret below" not in capsys.readouterr().out
