"""fggrl sweep: the sweep file is checked (file and key named in one line), the shipped sweep
covers every reading of docs/design.md section 4, and a small sweep runs end to end."""

from __future__ import annotations

import csv

import pytest

from fggrl.batch.sweep import load_sweep
from fggrl.cli import main
from fggrl.errors import SpecError
from fggrl.specs.learning import READING_SHORTHANDS, READING_TYPES
from fggrl.specs.paths import SPECS_DIR
from fggrl.specs.schema import read_toml

SHIPPED = SPECS_DIR / "sweeps" / "paper-readings.toml"


def write(tmp_path, text):
    p = tmp_path / "s.toml"
    p.write_text('name = "t"\n' + text)
    return p


@pytest.mark.parametrize("text, key, problem", [
    ('episodes = "many"\n', "episodes", "expected an integer"),
    ('[[vary]]\nkey = "learning.readings.p_u"\nvalues = ["max"]\ncolour = 1\n', "vary[0].colour", "unknown key"),
    ('[[vary]]\nkey = "learning.readings.nope"\nvalues = [1]\n', "vary[0].key", "learning.readings.nope"),
    ('[[vary]]\nkey = "learning.utilities"\nvalues = [1]\n', "vary[0].key", "is a table"),
    ('[[vary]]\nkey = "experiment.epochs.Z.speed"\nvalues = [1]\n', "vary[0].key", "no entry 'Z'"),
    ('[[vary]]\nkey = "learning.readings.p_u"\nvalues = ["max", "median"]\n', "vary[0].values[1]",
     "expected one of"),
    ('[[vary]]\nkey = "experiment.epochs.A.speed"\nvalues = [7]\n', "vary[0].values[0]", "<= 4"),
    ('[[grid]]\nkeys = { "learning.readings.draw" = "greedy" }\n', "grid[0].keys.learning.readings.draw",
     "non-empty list"),
    ('[[points]]\nname = "defaults"\nset = {}\n', "points[0].set", "already defined"),
    ('baseline = false\n', "", "no points"),
])
def test_sweep_file_errors_name_the_file_and_the_key(tmp_path, text, key, problem):
    path = write(tmp_path, text)
    with pytest.raises(SpecError) as exc:
        load_sweep(path)
    assert exc.value.file == str(path) and exc.value.key == key
    assert problem in str(exc.value) and "\n" not in str(exc.value)


@pytest.mark.parametrize("name", ["../../outside", "/tmp/x", "a b", ""])
def test_a_sweep_name_is_a_folder_name_never_a_path(tmp_path, name):
    path = tmp_path / "s.toml"
    path.write_text(f"name = {name!r}\n".replace("'", '"'))
    with pytest.raises(SpecError) as exc:
        load_sweep(path)
    assert exc.value.key == "name" and "logs/sweeps/NAME" in str(exc.value)


def test_the_command_line_prints_one_line_for_a_bad_sweep(tmp_path, capsys):
    path = write(tmp_path, '[[vary]]\nkey = "robot.legs.9.x_cm"\nvalues = [1.0]\n')
    assert main(["sweep", str(path), "--episodes", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and str(path) in err and "robot.legs" in err


def test_the_shipped_sweep_varies_every_reading_from_its_default():
    sweep = load_sweep(SHIPPED)
    seen = {}
    for point in sweep.points:
        for key, value in point.overrides.items():
            seen.setdefault(key, set()).add(repr(value))
    raw = read_toml(SPECS_DIR / "learning.toml")["readings"]
    split = {name for pair in READING_SHORTHANDS.values() for name in pair}
    future_work = {"five_legged_reward"}  # section 8's proposal, not a reading of sections 4-6
    keys = {name: READING_TYPES[name] for name in READING_TYPES if name not in split | future_work}
    keys.update({short: READING_TYPES[pair[0]] for short, pair in READING_SHORTHANDS.items()})
    for name, kind in keys.items():
        choices = (True, False) if kind is bool else [m.value for m in kind]
        others = {repr(c) for c in choices if c != raw[name]}
        assert others <= seen.get(f"learning.readings.{name}", set()), name
    assert "robot.landing_rule" in seen and "experiment.epochs.E.deficient_legs" in seen
    assert "learning.selection.memorized_state_probability" in seen
    assert sweep.points[0].name == "defaults" and sweep.points[0].overrides == {}


def test_a_small_sweep_writes_its_table_csv_and_plot(tmp_path, capsys):
    path = write(tmp_path, '[[vary]]\nkey = "learning.readings.p_u"\nvalues = ["max"]\n'
                           '[[grid]]\nkeys = { "learning.utilities.evaporation" = [0.8, 0.95] }\n')
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--episodes", "3", "--jobs", "1", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "defaults" in text and "readings.p_u=max" in text and "closest to the paper" in text
    with open(out / "sweep.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["point"] for r in rows] == ["defaults", "readings.p_u=max", "utilities.evaporation=0.8",
                                          "utilities.evaporation=0.95"]
    assert all(int(r["episodes"]) == 3 and 0 <= int(r["all_n"]) <= 3 for r in rows)
    assert (out / "sweep.png").stat().st_size > 1000


def test_the_sweep_plot_draws_a_rate_of_1_whole(tmp_path, monkeypatch):
    from fggrl.batch import plots

    kept = []
    monkeypatch.setattr(plots, "save_png", lambda fig, path, title, dpi: kept.append(fig))
    row = {"point": "all succeed", **{f"A_{k}": v for k, v in (("rate", 1.0), ("lo", 0.8), ("hi", 1.0))}}
    plots.sweep_plot([row, {**row, "point": "none", "A_rate": 0.0, "A_lo": 0.0, "A_hi": 0.2}], ["A"], {"A": 0.891},
                     tmp_path / "s.png")
    lo, hi = kept[0].axes[0].get_xlim()
    assert lo < 0 and hi > 1  # the markers at 0 and 1 are not cut in half by the axes' edge


def test_unknown_keys_in_grids_and_points_are_named_where_they_are(tmp_path):
    path = write(tmp_path, '[[points]]\nname = "x"\nset = { "learning.readings.p_u" = "max", "robot.wheels" = 4 }\n')
    with pytest.raises(SpecError) as exc:
        load_sweep(path)
    assert exc.value.key == "points[0].set.robot.wheels" and "no such key robot.wheels" in str(exc.value)


def test_each_point_s_row_is_written_when_it_is_done_and_kept_when_interrupted(tmp_path, capsys, monkeypatch):
    import json

    from fggrl.batch import runner

    path = write(tmp_path, '[[vary]]\nkey = "learning.readings.p_u"\nvalues = ["max", "sum-capped"]\n')
    out = tmp_path / "out"
    real = runner.run_chunk

    def interrupted_at_the_third_point(key, p, start, seeds):
        if p[1].readings.p_u == "sum-capped":
            raise KeyboardInterrupt
        return real(key, p, start, seeds)

    monkeypatch.setattr(runner, "run_chunk", interrupted_at_the_third_point)
    assert main(["sweep", str(path), "--episodes", "2", "--jobs", "1", "--out", str(out)]) == 130
    rows = [json.loads(line) for line in (out / "rows.jsonl").read_text().splitlines()]
    assert [r["point"] for r in rows] == ["defaults", "readings.p_u=max"]
    assert all(r["episodes"] == 2 and 0 <= r["all_n"] <= 2 for r in rows)
