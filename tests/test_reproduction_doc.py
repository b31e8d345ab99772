"""docs/reproduction.md's headline figures, regenerated: the default readings and the shipped profile, run
on the confirmation's held-out seeds (3 x 1000 episodes), give the counts per 1000 that the page quotes;
the README and the profile's header quote the page."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from fggrl.search.confirm import confirm_many
from fggrl.search.pool import EpisodePool
from fggrl.search.profile import point_of
from fggrl.search.spec import load_search
from fggrl.specs.paths import SPECS_DIR

ROOT = Path(__file__).resolve().parents[1]
FIGS = ("A", "C", "E", "all")
PROFILE = SPECS_DIR / "learning-section6.toml"


def in_short(label: str) -> tuple[int, dict, float]:
    """The departures, the counts per 1000 and the deviance of the page's 'In short' row starting ``label``."""
    row = next(line for line in (ROOT / "docs" / "reproduction.md").read_text().splitlines()
               if line.startswith(f"| {label}"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    return int(cells[1]), {k: int(c.split()[0]) for k, c in zip(FIGS, cells[2:6])}, float(cells[6])


def quoted(text: str) -> dict:
    """The counts of a sentence 'A 896, C 965, E 714, all three 617'."""
    m = re.search(r"A (\d+), C (\d+), E (\d+), all\s+three\s+(\d+)", text)
    return dict(zip(FIGS, map(int, m.groups())))


@pytest.fixture(scope="module")
def confirmed():
    spec = load_search(SPECS_DIR / "searches" / "section6.toml")
    points = {"default readings": dict(spec.literal), "profile": point_of(spec, PROFILE)}
    with EpisodePool(1) as pool:
        results = confirm_many(spec, list(points.values()), pool)
    return spec, points, dict(zip(points, results))


@pytest.mark.parametrize("label", ["default readings", "profile"])
def test_the_quoted_figures_regenerate_on_the_held_out_seeds(confirmed, label):
    spec, points, results = confirmed
    r = results[label]
    departures, per_1000, deviance = in_short(label)
    assert {k: round(1000 * r["rate"][k]) for k in FIGS} == per_1000
    assert r["deviance_per_1000"] == pytest.approx(deviance, abs=0.5 if label == "default readings" else 0.05)
    assert len(spec.departures(points[label])) == departures


def readme_table() -> list[dict]:
    """The README's section-6 table: each row's readings, command (the words of its inline code) and counts."""
    readme = (ROOT / "README.md").read_text()
    section = readme[readme.index("## Section 6"):]
    out = []
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("| ") and len(cells) == 6 and "`fggrl" in cells[1]:
            command = re.search(r"`fggrl ([^`]+)`", cells[1]).group(1).split()
            out.append({"readings": cells[0], "argv": command, "where": cells[1],
                        "counts": dict(zip(FIGS, map(int, cells[2:])))})
    return out


def montecarlo(capsys, argv) -> dict:
    """The success counts that ``fggrl ARGV --json`` prints (in this process, one worker)."""
    from fggrl.cli import main

    assert main([*argv, "--json", "--jobs", "1"]) == 0
    return json.loads(capsys.readouterr().out)["success"]


LABELS = {"default": "default readings", "profile": "profile"}


def test_the_readme_quotes_what_its_commands_print_on_seed_0(capsys):
    rows = [r for r in readme_table() if "(seed 0)" in r["where"]]
    assert sorted(r["readings"] for r in rows) == sorted(LABELS)
    for r in rows:
        assert "--seed" not in r["argv"] and r["argv"][0] == "montecarlo"
        assert montecarlo(capsys, r["argv"]) == r["counts"], r["where"]


def test_the_readme_quotes_the_page_and_its_command_gives_the_confirmation(confirmed, capsys):
    """The held-out rows are the page's; their command on one of the seeds gives that seed's replicate."""
    spec, _, results = confirmed
    rows = [r for r in readme_table() if "--seed S" in " ".join(r["argv"])]
    assert sorted(r["readings"] for r in rows) == sorted(LABELS)
    seeds = spec.confirmation_seeds()
    for r in rows:
        assert f"S = {', '.join(map(str, seeds))}" in r["where"] or r["readings"] == "profile"
        label = LABELS[r["readings"]]
        assert r["counts"] == in_short(label)[1]
        argv = [str(seeds[0]) if w == "S" else w for w in r["argv"]]
        replicate = results[label]["replicates"][0]
        assert replicate["seed"] == seeds[0] and montecarlo(capsys, argv) == replicate["success"]
    assert spec.confirmation_episodes == 1000  # (as the README's table says: 1000 episodes per seed)


def test_the_profile_quotes_the_page():
    assert quoted(PROFILE.read_text()) == in_short("profile")[1]
    readme = (ROOT / "README.md").read_text()
    section = readme[readme.index("## Section 6"):]
    assert f"makes {in_short('profile')[0]} departures" in section
    assert f"{in_short('default readings')[0]} departure from the text" in section
