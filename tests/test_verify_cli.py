"""``fggrl verify``: the public JSON shape and the readable table."""

import json

from fggrl.cli import main


def test_verify_json_has_the_public_shape(capsys):
    assert main(["verify", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    for key in ("states", "stable", "unstable", "min_ssrn_margin", "visitable", "speeds", "claims"):
        assert key in data
    assert (data["states"], data["stable"], data["unstable"], data["min_ssrn_margin"]) == (46656, 41510, 5146, 4.5)
    assert sorted(data["speeds"]) == ["1", "2", "3", "4"]
    for s in data["speeds"].values():
        assert {"ssrn", "minus1", "minus2", "minus3", "good"} <= set(s)
        assert s["ssrn"] == s["minus1"] + s["minus2"] + s["good"]
    assert data["claims"] and all(isinstance(v, bool) for v in data["claims"].values())
    assert all(data["claims"].values())


def test_verify_table_says_all_claims_hold(capsys):
    assert main(["verify"]) == 0
    out = capsys.readouterr().out
    assert "46,656" in out and "41,510" in out and "all claims hold" in out and "FAIL" not in out


def test_verify_reports_support_positions_the_legs_cannot_reach(tmp_path, capsys):
    from fggrl.specs.paths import SPECS_DIR

    text = (SPECS_DIR / "ea308-hardware.toml").read_text().replace("tibia_cm = 7.0", "tibia_cm = 3.0")
    short = tmp_path / "short-legs.toml"
    short.write_text(text)
    assert main(["verify", "--json", "--hardware", str(short)]) == 1
    data = json.loads(capsys.readouterr().out)
    assert data["claims"]["every_support_position_reachable"] is False
    assert any("leg" in p and "reach" in p for p in data["problems"])
