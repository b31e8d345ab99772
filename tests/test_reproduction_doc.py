"""docs/reproduction.md's headline figures, regenerated: the literal reading and the shipped profile, run
on the confirmation's held-out seeds (3 x 1000 episodes), give the counts per 1000 that the page quotes;
the README and the profile's header quote the page."""

from __future__ import annotations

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
    points = {"literal reading": dict(spec.literal), "profile": point_of(spec, PROFILE)}
    with EpisodePool(1) as pool:
        results = confirm_many(spec, list(points.values()), pool)
    return spec, points, dict(zip(points, results))


@pytest.mark.parametrize("label", ["literal reading", "profile"])
def test_the_quoted_figures_regenerate_on_the_held_out_seeds(confirmed, label):
    spec, points, results = confirmed
    r = results[label]
    departures, per_1000, deviance = in_short(label)
    assert {k: round(1000 * r["rate"][k]) for k in FIGS} == per_1000
    assert r["deviance_per_1000"] == pytest.approx(deviance, abs=0.5 if label == "literal reading" else 0.05)
    assert len(spec.departures(points[label])) == departures


def test_the_readme_and_the_profile_quote_the_page():
    readme = (ROOT / "README.md").read_text()
    section = readme[readme.index("## Section 6"):]
    literal, profile = section.split("The section-6 profile", 1)
    assert quoted(literal) == in_short("literal reading")[1]
    assert quoted(profile) == in_short("profile")[1]
    assert quoted(PROFILE.read_text()) == in_short("profile")[1]
    assert f"{in_short('profile')[0]} departures" in profile
