"""A plain (non-editable) install works from any folder (issue 11, item 9; issue 21): the shipped specs and
machines are package data found with importlib.resources, user paths are relative to the current folder (a
missing relative spec path is the shipped one, said in one line), and runs write their logs into ./logs of the
current folder, never into the package or the checkout. The install is built by tests/plain_install.py.
"""

from plain_install import ROOT, fggrl, python


def files_under(folder):
    return {str(p.relative_to(folder)) for p in folder.rglob("*") if "__pycache__" not in p.parts}


def test_the_shipped_specs_and_machines_are_package_data(installed):
    shipped = files_under(installed / "fggrl")
    for name in ("shipped_specs/ea308.toml", "shipped_specs/learning.toml", "shipped_specs/ea308-hardware.toml",
                 "shipped_specs/experiments/paper-table1.toml", "shipped_specs/sweeps/paper-readings.toml",
                 "shipped_machines/leg.toml", "shipped_machines/supervisor.toml"):
        assert name in shipped, name
    every = {str(p.relative_to(ROOT)) for d in ("specs", "machines") for p in (ROOT / d).rglob("*.toml")}
    assert {"shipped_" + n for n in every} <= shipped  # nothing shipped is left behind
    assert not (installed / "specs").exists() and not (installed / "machines").exists()


def test_every_package_is_listed_in_pyproject(installed):
    """pyproject.toml lists the packages by hand (the mapping needs it): a new subpackage must be added there."""
    source = {str(p.parent.relative_to(ROOT)) for p in (ROOT / "fggrl").rglob("__init__.py")}
    built = {str(p.parent.relative_to(installed)) for p in (installed / "fggrl").rglob("__init__.py")}
    assert source <= built


def test_a_plain_install_runs_from_another_folder(installed, tmp_path):
    before = files_under(installed), files_under(ROOT / "logs")
    run = fggrl(installed, tmp_path, "run", "--steps", "3", "--no-plot")
    assert run.returncode == 0, run.stderr
    logs = list((tmp_path / "logs").glob("*.mcap"))
    assert len(logs) == 1 and logs[0].stat().st_size > 0
    assert (files_under(installed), files_under(ROOT / "logs")) == before  # nothing written beside the code

    shown = fggrl(installed, tmp_path, "machines", "show", "supervisor")
    assert shown.returncode == 0 and "shipped_machines" not in shown.stderr


def test_user_paths_are_relative_to_the_current_folder(installed, tmp_path):
    """An experiment copied into the current folder names its robot and learning specs relatively; missing
    beside it, they resolve to the shipped ones inside the package."""
    (tmp_path / "mine.toml").write_text((ROOT / "specs" / "experiments" / "paper-table1.toml").read_text())
    run = fggrl(installed, tmp_path, "run", "--experiment", "mine.toml", "--steps", "2", "--no-plot",
                "--out", "out.mcap")
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "out.mcap").stat().st_size > 0
    missing = fggrl(installed, tmp_path, "run", "--experiment", "specs/nothing.toml", "--steps", "2")
    assert missing.returncode == 2 and missing.stderr == "fggrl run: specs/nothing.toml: no such file\n"


def test_a_relative_spec_path_missing_here_is_the_shipped_one_said_in_one_line(installed, tmp_path):
    shipped = installed / "fggrl" / "shipped_specs"
    run = fggrl(installed, tmp_path, "run", "--learning", "specs/learning-section6.toml", "--steps", "2",
                "--no-plot", "--machines", "machines", "--out", "a.mcap")
    assert run.returncode == 0, run.stderr
    assert run.stderr.splitlines() == [
        f"fggrl run: specs/learning-section6.toml is not in this folder; using the shipped "
        f"{shipped / 'learning-section6.toml'} (fggrl init copies it here)",
        f"fggrl run: machines is not in this folder; using the shipped {installed / 'fggrl' / 'shipped_machines'} "
        f"(fggrl init copies it here)"]
    code = ("from fggrl.episode import Setup; "
            "print(Setup.load(learning='specs/learning-section6.toml').paths['learning'])")
    used = python(installed, tmp_path, code)
    assert used.stdout.strip() == str(shipped / "learning-section6.toml"), used.stderr


def test_init_copies_the_shipped_files_and_the_copies_are_used(installed, tmp_path):
    done = fggrl(installed, tmp_path, "init", "mine")
    assert done.returncode == 0, done.stderr
    assert "fggrl run --experiment specs/experiments/paper-table1.toml" in done.stdout
    every = {str(p.relative_to(ROOT)) for d in ("specs", "machines") for p in (ROOT / d).rglob("*.toml")}
    assert files_under(tmp_path / "mine") >= every | {"specs", "machines"}
    learning = tmp_path / "mine" / "specs" / "learning.toml"
    learning.write_text(learning.read_text().replace("[readings]", "[readings]\nbogus = 1", 1))
    run = fggrl(installed, tmp_path / "mine", "run", "--experiment", "specs/experiments/paper-table1.toml",
                "--steps", "2", "--no-plot")
    assert run.returncode == 2 and "specs/learning.toml" in run.stderr and "bogus" in run.stderr  # the copy
    again = fggrl(installed, tmp_path, "init", "mine")
    assert again.returncode == 2 and again.stderr.count("\n") == 1 and "--force" in again.stderr
    assert "bogus" in learning.read_text()  # nothing overwritten


def test_shipped_specs_that_name_other_specs_resolve_inside_the_package(installed, tmp_path):
    code = ("from fggrl.batch.sweep import load_sweep; from fggrl.episode import Setup; "
            "from fggrl.specs.paths import SPECS_DIR; "
            "sweep = load_sweep(SPECS_DIR / 'sweeps' / 'paper-readings.toml'); "
            "print(*sorted({p for pt in sweep.points for p in pt.setup.paths.values()}), sep=chr(10)); "
            "print(*Setup.load(SPECS_DIR / 'experiments' / 'other-speeds-left-rear.toml').paths.values(), sep=chr(10))")
    run = python(installed, tmp_path, code)
    assert run.returncode == 0, run.stderr
    paths = run.stdout.split()
    assert len(paths) >= 4 and all(p.startswith(str(installed / "fggrl" / "shipped_specs")) for p in paths), paths
