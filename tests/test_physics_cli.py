"""The physics commands end to end: bad specs in one line, a logged episode that passes ``fggrl check``,
a diverging run stopped safely with its log kept, the JSON of ``physics compare`` and ``robot-study``."""

import json
import re

import pytest

from fggrl.cli import main
from fggrl.episode import StepRecord
from fggrl.log import read_log
from fggrl.log import topics as T
from fggrl.physics.study import categorise, load_study
from fggrl.specs.paths import SPECS_DIR

HARDWARE = (SPECS_DIR / "ea308-hardware.toml").read_text()


def _hardware(tmp_path, old: str, new: str):
    assert old in HARDWARE
    path = tmp_path / "hw.toml"
    path.write_text(HARDWARE.replace(old, new, 1))
    return path


@pytest.mark.parametrize("old,new,key", [
    ("mass_kg = 1.2", "mass_kg = 0", "physics.body.mass_kg"),
    ("friction = 0.8", "friction = -0.1", "physics.foot.friction"),
    ("size_cm = [9.0, 40.0, 3.0]", "size_cm = [9.0, 40.0, 15.0]", "physics.body.size_cm[2]"),
    ("timestep_ms = 2.0", "timestep_ms = nan", "physics.timestep_ms"),
    ("tibia_kg = 0.020", "tibia_kg = inf", "physics.links.tibia_kg"),
    ("link_cm = 0.1 ", "link_cm = -0.1 ", "physics.tolerances.link_cm"),
    ("backlash_deg = 1.0", "backlash_deg = -1.0", "physics.tolerances.backlash_deg"),
    ("link_cm = 0.1 ", "link_cm = 1.6 ", "physics.tolerances.link_cm"),  # the coxa is 1.5 cm long
    ("friction = 0.2 ", "friction = 0.9 ", "physics.tolerances.friction"),  # the feet's friction is 0.8
    ("operating_force_n = 0.5", "operating_force_n = 0.0", "physics.switches.operating_force_n"),
    ("position_cm = [[-3.5, -15.0], [3.5, -15.0], [-3.5, 15.0], [3.5, 15.0]]", "position_cm = [[-3.5, -15.0]]",
     "physics.switches.position_cm"),
    ("reach_cm = 4.8", "reach_cm = 6.5", "physics.switches.reach_cm"),  # the rollers in the floor
    ("reach_cm = 4.8", "reach_cm = 0.2", "physics.switches.reach_cm"),  # shorter than the roller
    ('fall_rule = "switch"', 'fall_rule = "tilt"', "physics.fall_rule"),
    ("battery_v = [4.8, 6.0]", "battery_v = [6.0, 4.8]", "physics.tolerances.battery_v"),
    ("battery_v = [4.8, 6.0]", "battery_v = [4.8, 7.2]", "physics.tolerances.battery_v[1]"),
    ("gain_pct = 20.0", "gain_pct = 95.0", "physics.tolerances.gain_pct"),
    ("deadband_deg = 0.7", "deadband_deg = -0.7", "physics.tolerances.deadband_deg"),
    ("latency_ms = 20.0", "latency_ms = 5000.0", "physics.tolerances.latency_ms"),
    ("contact_softness_pct = 50.0", "contact_softness_pct = 85.0", "physics.tolerances.contact_softness_pct"),
    ("switch_force_pct = 50.0", "switch_force_pct = 100.0", "physics.tolerances.switch_force_pct"),
    ("com_offset_cm = 0.5", "com_offset_cm = 9.0", "physics.tolerances.com_offset_cm"),
    ("floor_slope_deg = 2.0", "floor_slope_deg = 12.0", "physics.tolerances.floor_slope_deg"),
    ("timeconst_ms = 20.0", "timeconst_ms = 3.0", "physics.tolerances.contact_softness_pct"),
    ("impedance = [0.9, 0.95]", "impedance = [0.9, 1.5]", "physics.contact.impedance[1]"),
    ("stall_torque_6v_nm = 0.941", "stall_torque_6v_nm = 0.0", "physics.servo.stall_torque_6v_nm"),
])
def test_a_spec_physics_cannot_use_is_one_line_naming_file_and_key(tmp_path, capsys, old, new, key):
    path = _hardware(tmp_path, old, new)
    assert main(["physics", "compare", "--hardware", str(path), "--samples", "3", "--transitions", "0"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and str(path) in err and f": {key}:" in err
    assert main(["physics", "mjcf", "--hardware", str(path)]) == 2  # the same spec, the same line
    assert capsys.readouterr().err.strip() == err.replace("fggrl physics compare: ", "fggrl physics mjcf: ", 1)


@pytest.mark.parametrize("argv,named", [(["--robots", "0"], "--robots"),
                                        (["--plot", "{tmp}/a-file/fall-rate.png"], "--plot")])
def test_bad_compare_arguments_are_one_line_and_exit_2(tmp_path, capsys, argv, named):
    (tmp_path / "a-file").write_text("a file where the plot's folder would be")
    argv = [a.format(tmp=tmp_path) for a in argv]
    assert main(["physics", "compare", "--samples", "3", "--transitions", "0", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and named in err


def test_a_physics_episode_is_logged_passes_check_and_replays_on_the_model(tmp_path, capsys):
    out = tmp_path / "m.mcap"
    assert main(["run", "--backend", "mujoco", "--experiment", str(SPECS_DIR / "experiments/robot-study.toml"),
                 "--steps", "25", "--seed", "3", "--no-plot", "--out", str(out)]) == 0
    log = read_log(out)
    assert log.metadata["backend"] == "mujoco" and log.complete and log.metadata["clock"] == "simulated"
    stamped = [(ns, m) for t, ns, m in log.messages if t == T.PHYSICS]
    # each phase at its own simulated time (a few ns later when events before it share that time: a phase with
    # no move, such as a touchdown without landing legs, takes none)
    assert all(0 <= ns - round(m["time_s"] * 1e9) < 1000 for ns, m in stamped)
    times = [m["time_s"] for _, m in stamped]
    assert times == sorted(times)
    by_iteration: dict = {}
    for _, m in stamped:
        by_iteration.setdefault((m["step"], m["attempt"]), []).append(m)
    whole = [b[-1]["time_s"] - b[0]["time_s"] for b in by_iteration.values() if len(b) == 3 and not b[-1]["fell"]]
    assert whole and min(whole) > 0.5  # lift and retraction with the settle take simulated time (a fall ends it)
    every = [ns for _, ns, _ in log.messages]
    assert every == sorted(every)
    poses = list(log.of(T.PHYSICS))
    falls = list(log.of(T.FALL))
    assert poses and {p["phase"] for p in poses} <= {"touchdown", "lift", "retract"}
    assert sum(p["fell"] for p in poses) == len(falls) > 0  # every physics fall is a logged fall, and back
    assert all(("fell_by" in p) == p["fell"] for p in poses)  # logged only where a criterion decided a fall
    assert all(p["body_down"] == bool(p["switches"]) for p in poses)
    settled = [p for p in poses if p["phase"] == "retract" and not p["fell"]]
    assert settled and all(6 not in p["feet_down"] for p in settled)  # the deficient leg never supports
    capsys.readouterr()
    assert main(["check", str(out)]) == 0
    assert "all rules hold" in capsys.readouterr().out
    assert main(["replay", str(out)]) == 0  # (the default: on the simulated robot, with the MuJoCo robot's falls)
    text = capsys.readouterr().out
    assert "replay identical" in text and "real robot" not in text


def test_a_diverging_run_stops_in_one_line_with_its_log_kept(tmp_path, capsys):
    wild = _hardware(tmp_path, "stall_torque_nm = 0.755", "stall_torque_nm = 50.0")
    wild.write_text(wild.read_text().replace("armature_kgm2 = 0.0005", "armature_kgm2 = 0.0")
                    .replace("saturation_deg = 3.0", "saturation_deg = 0.05")
                    .replace("no_load_speed_deg_s = 250.0", "no_load_speed_deg_s = 60000.0").replace("timestep_ms = 2.0",
                                                                                     "timestep_ms = 20.0")
                    .replace("timeconst_ms = 20.0", "timeconst_ms = 100.0"))  # a contact the 20 ms step can follow
    out = tmp_path / "wild.mcap"
    code = main(["run", "--backend", "mujoco", "--hardware", str(wild), "--steps", "5", "--no-plot", "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 1 and "\n" not in err and "diverged" in err and str(out) in err
    log = read_log(out)
    assert log.complete
    assert [m["event"] for m in log.of(T.RUN)] == ["start", "fault"]


def test_physics_compare_json_has_one_row_per_margin_and_the_unsupported_row(capsys):
    assert main(["physics", "compare", "--samples", "90", "--transitions", "6", "--jobs", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    rows = out["by_margin"]
    assert out["samples"] == sum(r["states"] for r in rows) >= 45
    margins = [r["margin"] for r in rows]
    assert margins[0] is None and len(set(margins)) == len(margins)
    assert rows[0]["fell"] == rows[0]["states"]  # no support on one side: physics falls too
    assert all(r["fell"] == 0 for r in rows if r["margin"] is not None and r["margin"] >= 4.5)
    assert out["transitions"]["samples"] == 6 and out["transitions"]["speed"] == 1


def test_compare_on_randomised_robots_gives_rates_in_their_intervals_whatever_the_jobs(capsys):
    argv = ["physics", "compare", "--samples", "40", "--transitions", "4", "--robots", "2", "--json"]
    assert main([*argv, "--jobs", "1"]) == 0
    one = json.loads(capsys.readouterr().out)
    assert main([*argv, "--jobs", "2"]) == 0
    two = json.loads(capsys.readouterr().out)
    for key in ("by_margin", "fell_by", "fall_rate_50"):
        assert one[key] == two[key]
        assert one["transitions"][key] == two["transitions"][key]
    for out in (one, one["transitions"]):
        assert out["robots"] == 2 and out["randomised"]
        rows = out["by_margin"]
        for r in rows:
            lo, hi = r["ci95"]
            assert r["trials"] == 2 * r["states"] and r["rate"] == pytest.approx(r["fell"] / r["trials"])
            assert 0 <= lo <= r["rate"] <= hi <= 1
        assert set(out["fell_by"]) == {"switch", "tilt", "lifted_foot"}
        assert sum(out["fell_by"].values()) == sum(r["fell"] for r in rows)
    assert one["transitions"]["samples"] == 4


def test_compare_json_names_its_tolerances_the_switches_alone_and_a_fitted_border_sane_at_small_sizes(capsys):
    """``--robots 3`` on a small sample: every drawn parameter with its range; the switch-only rule with its own
    counts and crossing; the crossing a logistic fit whose cluster-bootstrap band holds it and stays within a few
    cm of the border (the pointwise bands once gave 0.68 to 13.09 cm at this size)."""
    from fggrl.hardware.spec import load_physics

    _, phys = load_physics()
    assert main(["physics", "compare", "--samples", "120", "--transitions", "30", "--robots", "3", "--jobs", "2",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    tol = out["tolerances"]
    assert set(tol) >= {"link_cm", "mass_pct", "friction", "servo_offset_deg", "backlash_deg", "floor_slope_deg",
                        "com_offset_cm", "battery_v", "gain_pct", "deadband_deg", "latency_ms",
                        "contact_softness_pct", "switch_force_pct", "indefiniteness_com_sd_cm"}
    assert tol["battery_v"] == list(phys.tolerances.battery_v) and all(lo <= hi for lo, hi in
                                                                          (v for v in tol.values() if isinstance(v, list)))
    for part in (out, out["transitions"]):
        only = part["switch_only"]
        assert only["fell"] == part["fell_by"]["switch"] == sum(r["fell"] for r in only["by_margin"])
        assert [r["trials"] for r in only["by_margin"]] == [r["trials"] for r in part["by_margin"]]
        for cross in (part["fall_rate_50"], only["fall_rate_50"]):
            assert cross["method"] == "logistic" and cross["replicates"] > 0
            lo, hi = cross["band_cm"]
            assert -3 <= lo <= cross["margin_cm"] <= hi <= 5, cross
    assert main(["physics", "compare", "--samples", "20", "--transitions", "0", "--jobs", "1", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["tolerances"] is None  # the nominal robot draws nothing


def test_robot_study_json_counts_every_episode_in_one_category(capsys):
    assert main(["robot-study", "--backend", "sim", "--episodes", "4", "--jobs", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["episodes"] == 4 and sum(out["categories"].values()) == 4
    assert [e["deficient_leg"] for e in out["per_episode"]] == [6, 1, 6, 1]
    assert out["paper"] == {"perfect": 9, "acceptable": 10, "late": 5, "not_learned": 6}


def _rec(step, state, nxt, legs="five", attempts=1, source="memorized-state"):
    return StepRecord(0, step, "E", legs, state, nxt, 1, 1, source, 2.0, 1.0, attempts, attempts - 1, 1, 1)


def _walk(first_step, n, cycle):
    return [_rec(first_step + k, cycle[k % len(cycle)], cycle[(k + 1) % len(cycle)]) for k in range(n)]


def test_the_categories_of_section_7():
    spec = load_study()
    cycle = [11, 22, 33]
    noise = [_rec(k, 1000 + k, 1001 + k, attempts=2) for k in range(1, 41)]  # no pattern: falls at every step
    perfect = noise + _walk(41, 110, cycle)
    assert categorise(perfect, spec) == ("perfect", 50)
    lost = perfect[:80] + [_rec(81, 22, 0, source="reset")] + _walk(82, 69, cycle)
    assert categorise(lost, spec)[0] == "acceptable"
    late = [_rec(k, 1000 + k, 1001 + k, attempts=2) for k in range(1, 111)] + _walk(111, 40, cycle)
    assert categorise(late, spec) == ("late", 120)
    clean_but_no_cycle = [_rec(k, k, k + 1) for k in range(1, 151)]
    assert categorise(clean_but_no_cycle, spec) == ("not_learned", None)


def test_the_compare_report_names_the_margin_physics_falls_below(capsys):
    assert main(["physics", "compare", "--samples", "90", "--transitions", "0", "--jobs", "1"]) == 0
    text = capsys.readouterr().out
    assert re.search(r"physics stands every state from -?\d+(\.\d+)? cm up", text)


def test_compare_plots_the_fall_rate_curve(tmp_path, capsys):
    png = tmp_path / "fall-rate.png"
    assert main(["physics", "compare", "--samples", "40", "--transitions", "0", "--jobs", "1", "--plot", str(png)]) == 0
    assert f"figure: {png}" in capsys.readouterr().out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_fall_rate_plot_names_its_50_percent_lines(tmp_path, monkeypatch):
    import fggrl.figures
    from fggrl.physics.compare import Comparison, Row
    from fggrl.physics.plots import fall_rate_plot

    kept = []
    monkeypatch.setattr(fggrl.figures, "save_png", lambda fig, path, title, dpi: kept.append(fig))
    import numpy as np

    rows = [Row(-1.0, 10, 10, 10), Row(0.0, 10, 10, 8), Row(1.0, 10, 10, 2), Row(2.0, 10, 10, 0)]
    margins = np.repeat([-1.0, 0.0, 1.0, 2.0], 10)  # the same trials, one sample each, for the fitted border
    fell = np.concatenate([np.ones(10), np.arange(10) < 8, np.arange(10) < 2, np.zeros(10)]).astype(bool)[None, :]
    comparison = Comparison(40, rows, 2.0, sample_margins=margins, fell_matrix=fell)
    fall_rate_plot({"standing still": comparison}, tmp_path / "f.png")
    labels = [t.get_text() for t in kept[0].axes[0].get_legend().get_texts()]
    cross = comparison.crossing(0.5)["margin_cm"]
    assert "50 % fell" in labels and f"standing still: 50 % fell at {cross:.2f} cm" in labels, labels
