"""The write phase of bench/reproduction.py: docs/reproduction.md and specs/learning-section6.toml from
the outputs of its run phase (logs/reproduction/) and the grades of fggrl.specs.grades."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "reproduction.md"
PROFILE = ROOT / "specs" / "learning-section6.toml"
FIGS = ("A", "C", "E", "all")
PAPER = {"A": 891, "C": 996, "E": 685, "all": 604}  # section 6
NOISE = " (within noise)"


def machine_note(run: dict) -> str:
    """What the machine was doing while the timed runs ran: a load average under 1.5 per core is quiet."""
    cpus, start, end = (run["machine_at_start"]["cpus"], run["machine_at_start"]["load"][0],
                        run["machine_at_end"]["load"][0])
    busy = max(start, end) > 1.5 * cpus
    return (f"The machine has {cpus} cores; load average {start} at the start, {end} at the end: "
            + ("it was shared with other jobs, so these times are upper bounds for a quiet machine."
               if busy else "a quiet machine, nothing else running."))


def short(key: str) -> str:
    return key.removeprefix("learning.").removeprefix("readings.")


def per(c: dict) -> str:
    return " | ".join(f"{c[k]['per_1000']:.0f} [{c[k]['ci95'][0]:.0f}, {c[k]['ci95'][1]:.0f}]" for k in FIGS)


def counts(c: dict) -> str:
    return " | ".join(str(round(c[k]["per_1000"])) for k in FIGS)


def rates(r: dict) -> dict:
    """A confirmation result (rate, ci95) as front-entry figures."""
    return {k: {"per_1000": 1000 * r["rate"][k], "ci95": [1000 * x for x in r["ci95"][k]]} for k in FIGS}


def grades_table() -> list[str]:
    from fggrl.specs.grades import rows

    out = ["| key | value | grade | section | rests on | note |", "|---|---|---|---|---|---|"]
    for r in rows():
        value = str(r["value"]).lower() if isinstance(r["value"], bool) else r["value"]
        out.append(f"| {r['key']} | `{value}` | **{r['grade']}** | {r['section']} | \"{r['quote']}\" | "
                   f"{r['note'].replace('|', '/')} |")
    return out


def front_table(res: dict) -> list[str]:
    out = ["| departures | trial | A | C | E | all three | deviance / 1000 (se) | screening | departs at |",
           "|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    for e in res["front"]:
        if e["trial"] is None:
            out.append(f"| {e['count']} | - | | | | | | | no fully screened trial |")
            continue
        mark = " (profile)" if res["profile"] and e["trial"] == res["profile"]["trial"] else ""
        mark += " (best)" if e["trial"] == res["best"]["trial"] else ""
        out.append(f"| {e['count']}{mark} | {e['trial']} | {per(e['confirmed'])} | {e['deviance']:.1f} "
                   f"({e['deviance_se']:.1f}) | {e['screening_deviance']:.1f} | "
                   f"{', '.join(short(k) for k in e['departures']) or '-'} |")
    return out


def knockout_table(res: dict, knock: dict, entry: dict, title: str) -> list[str]:
    rows = knock.get(str(entry["trial"]), {})
    if not rows:
        return []
    c = entry["confirmed"]
    out = [f"{title} (trial {entry['trial']}, {entry['count']} departures), and the same with each departure put "
           "back to the text's value, one at a time, on the same held-out seeds:", "",
           "| point | A | C | E | all three | deviance / 1000 (se) | what the departure buys |",
           "|---|---:|---:|---:|---:|---:|---:|",
           f"| the entry | {counts(c)} | {entry['deviance']:.1f} "
           f"({entry['deviance_se']:.1f}) | |"]
    idle = []
    for key, r in sorted(rows.items(), key=lambda kv: -kv[1]["deviance"]):
        band = 2 * (r["deviance_se"] ** 2 + entry["deviance_se"] ** 2) ** 0.5
        buys = r["deviance"] - entry["deviance"]
        if buys <= band:
            idle.append(short(key))
        out.append(f"| ... {short(key)} back to the text | {' | '.join(str(round(r['per_1000'][k])) for k in FIGS)} | "
                   f"{r['deviance']:.1f} ({r['deviance_se']:.1f}) | {buys:+.1f}{NOISE if buys <= band else ''} |")
    out.append("")
    if idle:
        out += [f"Within noise (at most 2 standard errors of the difference): {', '.join(idle)}; by the same rule "
                "as the profile's, the fit does not need these departures one at a time.", ""]
    return out


DIPS = (  # what `fggrl dips` shows (README.md points here)
    '`fggrl dips` shows how they fail, episode by episode on the reference engine (run seed 1000 by '
    'default, the first 1000 confirmation episodes): for the last ten steps of A and C, where each came '
    'from (free state generation, a memorized transition, a memorized state) and which of them are at or '
    'below the 6 cm criterion; for E, whether a failed episode had a reset among its last ten steps or a '
    "fall only, and the five-legged cycles E settles into, beside the paper's two (Fig. 4, section 7). "
    '`fggrl dips --learning specs/learning-section6.toml` does the same for the profile.')


def literal_section(res: dict, knock: dict) -> list[str]:
    lit = res["literal"]
    lvl0 = res["front"][0]
    mean = lit["rate_mean_margin"]
    dev = {k: round(1000 * lit["rate"][k]) for k in FIGS}
    out = [f"The shipped defaults (`specs/learning.toml`) give **A {dev['A']}, C {dev['C']}, E {dev['E']}, all three "
           f"{dev['all']}** per 1000 (confirmed, deviance {lit['deviance_per_1000']:.0f} per 1000), against the "
           "paper's 891, 996, 685, 604. By the registry they make "
           f"{len(lit['departures'])} departure{'s' if len(lit['departures']) != 1 else ''}"
           + (f" ({', '.join(short(k) for k in lit['departures'])}: the project reads Eq. (3)'s printed exponent "
              "as a misprint)" if lit["departures"] else "") + "."
           + (" So `specs/learning.toml` is not the literal point: that is the front's entry with 0 departures "
              "(above), whose every value is the text's own or an honest reading of it." if lit["departures"] else "")]
    if lvl0["trial"] is not None:
        c = lvl0["confirmed"]
        out += ["", f"With no departure at all, the best point the search found (trial {lvl0['trial']}) gives A "
                f"{c['A']['per_1000']:.0f}, C {c['C']['per_1000']:.0f}, E {c['E']['per_1000']:.0f}, all three "
                f"{c['all']['per_1000']:.0f} (deviance {lvl0['deviance']:.0f}): the honest readings alone do not "
                "reproduce section 6; A and C, which are judged by the margin of each of the last ten steps, stay "
                "far below the paper's."]
    rows = knock.get(str(res["profile"]["trial"]), {}) if res["profile"] else {}
    if rows:
        top = sorted(rows.items(), key=lambda kv: -kv[1]["deviance"])[:2]
        out += ["", "What the text's own values cost, measured on the profile below: put back one at a time, "
                + " and ".join(f"{short(k)} raises the deviance from {res['profile']['deviance']:.0f} to "
                               f"{r['deviance']:.0f}" for k, r in top)
                + " (the knock-outs further down)."]
    out += ["", "Judged by the *mean* of the last ten margins instead of each (reported, never searched), the "
            f"default readings give A {1000 * mean['A']:.0f} and C {1000 * mean['C']:.0f} per 1000: most failures of "
            "A and C under the default readings are walks whose margin dips under 6 cm at one of the last ten steps."]
    out += ["", DIPS]
    return out


def unsure_note(entry: dict) -> list[str]:
    """The entry's departures whose grade the registry marks unsure, and what is left if they are readings."""
    from fggrl.specs.grades import grade_of

    unsure = [k for k in entry["departures"] if grade_of(k, entry["readings"][k]).unsure]
    if not unsure:
        return []
    firm = [short(k) for k in entry["departures"] if k not in unsure]
    return [f"Of its {entry['count']} departures, {len(unsure)} "
            f"{'is' if len(unsure) == 1 else 'are'} graded with a doubt in the registry's note "
            f"({', '.join(short(k) for k in unsure)}: see the grades above). A reader who takes "
            f"{'it' if len(unsure) == 1 else 'them'} as readings finds that this profile departs from the text in "
            f"{len(firm)} place{'' if len(firm) == 1 else 's'}: {', '.join(firm) or 'none'}.", ""]


def paper_intervals(res: dict) -> dict:
    """The paper's counts with their 95% Wilson intervals at its 1000 episodes (section 6)."""
    from fggrl.batch.stats import wilson

    return {k: [1000 * x for x in wilson(PAPER[k], 1000)] for k in FIGS}


def inside(c: dict, ci: dict) -> list[str]:
    """The counts of a confirmed entry that fall inside the paper's intervals."""
    return [k for k in FIGS if ci[k][0] <= c[k]["per_1000"] <= ci[k][1]]


def intervals_section(res: dict) -> list[str]:
    ci = paper_intervals(res)
    out = ["The paper's counts are themselves draws of 1000 episodes. Their 95% Wilson intervals: "
           + ", ".join(f"{k} {PAPER[k]} [{ci[k][0]:.0f}, {ci[k][1]:.0f}]" for k in FIGS)
           + ". A reading that reproduces section 6 should put every confirmed count inside them:", "",
           "| departures | trial | inside | outside (confirmed count against the interval) |", "|---:|---:|---|---|"]
    hit = None
    for e in res["front"]:
        if e["trial"] is None:
            continue
        ok = inside(e["confirmed"], ci)
        bad = [f"{k} {e['confirmed'][k]['per_1000']:.0f} vs [{ci[k][0]:.0f}, {ci[k][1]:.0f}]" for k in FIGS if k not in ok]
        if not bad and hit is None:
            hit = e
        out.append(f"| {e['count']} | {e['trial']} | {', '.join(ok) or '-'} | {'; '.join(bad) or '-'} |")
    out.append("")
    if hit is not None:
        out.append(f"**The fewest departures that land every count inside the paper's intervals: {hit['count']}** "
                   f"(trial {hit['trial']}: {', '.join(short(k) for k in hit['departures']) or 'none'}).")
    else:
        walking = [e for e in res["front"] if e["trial"] is not None and e["confirmed"]["E"]["per_1000"] >= 100]
        c_best = max(e["confirmed"]["C"]["per_1000"] for e in walking)
        out.append("**No entry of the front lands every count inside the paper's intervals.** "
                   f"C is the count that stays out: no entry that learns to walk on five legs (E at least 100) reaches C "
                   f"{ci['C'][0]:.0f} (the best such entry confirms C {c_best:.0f}), and the one reading that "
                   "does reach it, the landing rule of section 2's count, gives E nearly 0 (below). The text, read "
                   "every honest way and many departing ways, does not give section 6's C; what it leaves open "
                   "is listed under the grades (the readings) and under FIXED (the parts it pins down).")
    return out + [""]


def neighbour_rows(res: dict, nb: dict, entry: dict, kind: str) -> list[dict]:
    rows = [r for r in nb.get(str(entry["trial"]), []) if r["kind"] == kind]
    c = entry["confirmed"]
    for r in rows:
        r["delta"] = {k: r["per_1000"][k] - c[k]["per_1000"] for k in FIGS}
    return rows


def moves_section(res: dict, nb: dict) -> list[str]:
    from fggrl.specs.grades import grade_of

    entry = res["best"]
    rows = neighbour_rows(res, nb, entry, "space")
    if not rows:
        return []
    c = entry["confirmed"]
    rows.sort(key=lambda r: (-abs(r["delta"]["C"]), -abs(r["delta"]["all"])))
    out = [f"Every one-key change of the best entry (trial {entry['trial']}: A {counts(c)}), confirmed on the same "
           "held-out seeds; sorted by how far it moves C. A change of about 8 in C is 2 standard errors at "
           "C's rate (3000 episodes).", "",
           "| change | grade | departures | A | C | E | all three | C moves | deviance / 1000 |",
           "|---|---|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        g = grade_of(r["key"], r["value"])
        value = str(r["value"]).lower() if isinstance(r["value"], bool) else r["value"]
        out.append(f"| {short(r['key'])} = `{value}` | {g.grade if g else '?'} | {r['departures']} | "
                   f"{' | '.join(str(round(r['per_1000'][k])) for k in FIGS)} | {r['delta']['C']:+.0f} | "
                   f"{r['deviance']:.1f} |")
    big = [r for r in rows if abs(r["delta"]["C"]) >= 8]
    up = [r for r in big if r["delta"]["C"] > 0]
    raising = ", ".join(f"{short(r['key'])} = {r['value']}" for r in up)
    out += ["", f"{len(big)} of the {len(rows)} changes move C by 8 or more; "
            + (f"those that raise it: {raising}." if up else "none raises it."), ""]
    crit = neighbour_rows(res, nb, entry, "criterion")
    if crit:
        out += ["What measuring section 6 another way would give (the success criteria's other readings, "
                "never searched: they change what is counted, not the walk):", "",
                "| criterion | grade | A | C | E | all three | C moves |", "|---|---|---:|---:|---:|---:|---:|"]
        for r in crit:
            g = grade_of(r["key"], r["value"])
            out.append(f"| {short(r['key'])} = `{r['value']}` | {g.grade if g else '?'} | "
                       f"{' | '.join(str(round(r['per_1000'][k])) for k in FIGS)} | {r['delta']['C']:+.0f} |")
        out.append("")
    return out


def fixed_list() -> list[str]:
    from fggrl.specs.grades import FIXED

    out = ["What the text pins to one reading (`fggrl.specs.grades.FIXED`; `fggrl readings` prints it too):", ""]
    for what, g in FIXED.items():
        out.append(f"- **{what}** (section {g.section}): \"{g.quote}\" {g.note[0].upper()}{g.note[1:]}.")
    return out + [""]


def write_profile(res: dict, run: dict) -> None:
    from fggrl.search.front import RULE
    from fggrl.search.profile import profile_text

    e = res["profile"]
    c = e["confirmed"]
    from fggrl.specs.robot import load_robot

    robot = load_robot()  # a robot key of the point is not a learning constant: the commands name it
    sets = "".join(f" --set {k}={v}" for k, v in e["readings"].items()
                   if k.startswith("robot.") and str(getattr(robot, k.removeprefix("robot."))) != str(v))
    header = [
        "The profile of section 6 with the fewest departures from the paper, chosen from the front of",
        "`fggrl search specs/searches/section6.toml` by the stated rule (docs/reproduction.md):",
        *textwrap.wrap(f"{RULE}.", 96, initial_indent="    ", subsequent_indent="    "),
        *textwrap.wrap(f"It is trial {e['trial']}: {e['count']} departures "
                       f"({', '.join(short(k) for k in e['departures']) or 'none'}),", 100),
        f"confirmed on {e['episodes']} held-out episodes: A {c['A']['per_1000']:.0f}, C {c['C']['per_1000']:.0f}, "
        f"E {c['E']['per_1000']:.0f}, all three {c['all']['per_1000']:.0f} per 1000 (paper 891, 996, 685, 604);",
        f"deviance {e['deviance']:.1f} per 1000 (se {e['deviance_se']:.1f}), the best entry's "
        f"{res['best']['deviance']:.1f} (se {res['best']['deviance_se']:.1f}).",
        "",
        f"    fggrl run --learning specs/learning-section6.toml{sets}",
        f"    fggrl montecarlo --learning specs/learning-section6.toml{sets}",
        "",
        "Written by bench/reproduction.py; every value that is not the text's literal one is graded below from",
        "fggrl/specs/grades.py (`fggrl readings` prints the registry). The default readings stay the default",
        "(specs/learning.toml).",
    ]
    PROFILE.write_text(profile_text(e["readings"], header))


def write_all(out: Path) -> None:
    from fggrl.search.front import NOISE_SE, RULE

    two = json.loads((out / "jobs2" / "result.json").read_text())
    one = json.loads((out / "jobs1" / "result.json").read_text())
    knock = json.loads((out / "knockouts.json").read_text())
    nb_path = out / "neighbours.json"
    nb = json.loads(nb_path.read_text()) if nb_path.exists() else {}
    run = json.loads((out / "run.json").read_text())
    res = two
    prof, best, lit = res["profile"], res["best"], res["literal"]
    conf = res["confirmation"]
    write_profile(res, run)

    def timing(r, jobs):
        return (f"| `--jobs {jobs}` | {r['trials']} | {r['complete']} / {r['pruned']} / {r['repeats']} | "
                f"{r['episodes']['screening']:,} | {r['episodes']['confirmation']:,} | {r['seconds'] / 60:.1f} | "
                f"{r['wall_seconds'] / 60:.1f} |")

    lines = [
        "# Reproducing section 6: 1000 episodes of Table 1",
        "",
        "<!-- Generated by bench/reproduction.py from the runs it makes (logs/reproduction/); do not edit by hand. -->",
        "",
        "Section 6 of the paper runs the 500-step episode of Table 1 (epochs A v=1, B v=4, C v=2, D v=3,",
        "E: a rear leg fails, v=1) 1000 times and reports successes: **A 891, C 996, E 685, all three 604**.",
        "This page grades every reading of the paper against its text, shows the front of fit against the",
        "number of departures from the text that a search finds, and names the commands behind every number.",
        "All figures are *confirmed*: "
        f"{conf['replicates']} x {conf['episodes']} episodes on run seeds {', '.join(map(str, conf['seeds']))}, "
        "which the search never used (its screening seeds are "
        f"{', '.join(map(str, conf['screening_seeds']))}), with 95% Wilson intervals. The success criteria are "
        "always the literal ones of section 6.",
        "",
        "In short (per 1000 episodes, [95% interval]):",
        "",
        "| reading | departures | A | C | E | all three | deviance / 1000 |",
        "|---|---:|---:|---:|---:|---:|---:|",
        "| paper (section 6) | | 891 | 996 | 685 | 604 | 0 |",
        f"| default readings (`specs/learning.toml`) | {len(lit['departures'])} | {per(rates(lit))} | "
        f"{lit['deviance_per_1000']:.0f} |",
        *([f"| literal point (0 departures, trial {res['front'][0]['trial']}) | 0 | "
            f"{per(res['front'][0]['confirmed'])} | {res['front'][0]['deviance']:.1f} |"]
          if res["front"][0]["trial"] is not None else []),
        f"| profile (`specs/learning-section6.toml`, trial {prof['trial']}) | {prof['count']} | "
        f"{per(prof['confirmed'])} | {prof['deviance']:.1f} |",
    ]
    if best["trial"] != prof["trial"]:
        lines.append(f"| best fit on the front (trial {best['trial']}) | {best['count']} | {per(best['confirmed'])} | "
                     f"{best['deviance']:.1f} |")
    lines += [
        "",
        "## The grades: every value against the text",
        "",
        "Each allowed value of each reading, and of each constant a search lists, is graded `literal` (what the",
        "text says, where it says one thing), `reading` (one of several honest readings of a sentence that",
        "allows more than one) or `departure` (it contradicts an explicit sentence, equation or number), with",
        "the sentence it rests on (`fggrl/specs/grades.py`; `fggrl readings` prints the same table, `--json`",
        "too). A point's departures are its keys whose value is graded `departure`. Where a grade is uncertain",
        "its note says so.",
        "",
        *grades_table(),
        "",
        *fixed_list(),
        "## The search: the front of fit against departures",
        "",
        f"    fggrl search specs/searches/section6.toml --trials {run['trials']} --jobs 2",
        "",
        "`specs/searches/section6.toml` names the space: every reading of the learning rules except the success",
        "criteria and section 8's blended reward, the two selection probabilities of sections 4.2 and 5, and the",
        "readings of the model (the landing rule, the 2 cm bound, free state generation's Step 3) and of the",
        "supervisor (a slowed step's reward and selection, section 4.3); at most "
        f"{res['max_departures']} departures. A trial's fit is the **summed binomial deviance** of its four counts",
        "against the paper's rates (`fggrl/search/objective.py`), per 1000 episodes: 0 is the paper itself, a",
        "reading that succeeded at the paper's rates would give about 4. The study (`fggrl/search/optimize.py`,",
        "`fggrl/search/propose.py`) is a constrained search for each number of departures:",
        "",
        "- the first trial measures the default readings; the next random points are drawn level by level (each with",
        "  a given number of departures); then each slot of a batch takes one level in turn and proposes an",
        "  untried neighbour of that level's best trial (one key changed, in a seeded order, its knock-outs",
        "  first: a departure put back to the text's value), so the whole neighbourhood of a level's best is",
        "  tried before any point farther away: a local search for each level. A neighbour may land on another",
        "  level (a knock-out one level down, or a departure added), which is how levels fill from their",
        "  neighbours, and how a departure the fit does not need is found. No point is proposed twice;",
        "- trials run in seeded batches of 8, screened together on the workers and told back in trial order,",
        "  so the trials, the front and the best are the same for any `--jobs` (the run below checks it);",
        "- **rungs**: 100 episodes on run seed 0, 200 more on seed 1, 700 more on seed 2; a trial goes on past a",
        "  rung only among the best third of the trials *with as many departures* there;",
        "- **confirmation**: the two best fully screened trials of each level, and the default readings, on the",
        "  held-out seeds; the front is the best confirmed trial of each level.",
        "",
        "How the proposals were chosen (each measured once, `--trials 200 --jobs 2`, not re-run by this "
        "script; best confirmed deviance, and the profile's): optuna's multi-objective TPE on (deviance, "
        "departures) repeated 96 of its 200 trials and reached 480; random neighbours that had to keep their "
        "level exactly, 413; random neighbours of a level's three best (one or two keys changed), 272 (profile "
        "277, 4 departures); adding knock-outs and knock-ins of the levels beside, 313; the whole neighbourhood "
        "of a level's best before anything farther (above), 77 (profile 89, 4 departures). "
        f"This page's run uses {run['trials']} trials.",
        "",
        f"The front ({res['trials']} trials: {res['complete']} ran every rung, {res['pruned']} stopped at a rung, "
        f"{res['repeats']} repeats):",
        "",
        *front_table(res),
        "",
        "The entry with 0 departures is **the literal point**: the best point the search found among those",
        "whose every value is the text's own or one of its honest readings.",
        "",
        "## Within the paper's own intervals?",
        "",
        *intervals_section(res),
        "## Which reading moves C",
        "",
        *moves_section(res, nb),
        "## The default readings, and why they fall short",
        "",
        *literal_section(res, knock),
        "",
        "## The profile: the fewest departures within noise of the best",
        "",
        f"The rule (`fggrl/search/front.py`): {RULE}. The noise band is {NOISE_SE:g} standard errors of the",
        "difference of two confirmed deviances, sqrt(se_best^2 + se_entry^2). "
        f"The best entry has {best['count']} departures (deviance {best['deviance']:.1f}, "
        f"se {best['deviance_se']:.1f}); "
        f"the rule picks trial {prof['trial']} with {prof['count']} (deviance {prof['deviance']:.1f}, se "
        f"{prof['deviance_se']:.1f}), shipped as `specs/learning-section6.toml`, whose comments grade each value "
        "that is not literal from the registry.",
        "",
        *unsure_note(prof),
        "### What each departure buys",
        "",
        *knockout_table(res, knock, prof, "The profile"),
    ]
    if best["trial"] != prof["trial"]:
        lines += knockout_table(res, knock, best, "The best entry")
    ref_path = out / "reference.json"
    if ref_path.exists():
        ref = json.loads(ref_path.read_text())
        level = res["front"][len(ref["departures"])]
        f = ref["per_1000"]
        lines += [
            "### The profile of the search that did not count departures",
            "",
            f"The profile shipped at revision {ref['revision']}, found by a single-objective search "
            "that did not count departures, confirms on the same seeds at A "
            f"{f['A']:.0f}, C {f['C']:.0f}, E {f['E']:.0f}, all three {f['all']:.0f}, deviance {ref['deviance']:.1f} "
            f"(se {ref['deviance_se']:.1f}), with **{len(ref['departures'])} departures** by the registry "
            f"({', '.join(short(k) for k in ref['departures'])}).",
            (f"The front's entry with as many departures has deviance {level['deviance']:.1f}"
             if level["trial"] is not None else "The front holds no entry with as many departures")
            + f", and its best entry {best['deviance']:.1f}: "
            + (f"so this search, at {run['trials']} trials, has not found the best fits with many departures. "
               "The front is the front of what the study holds, and the profile is chosen from it; that "
               "profile fits better, with more departures."
               if ref["deviance"] < best["deviance"] - 2 * ref["deviance_se"] else "the front found matches it or does better, with at most as many departures."),
            "",
        ]
    same = "the same" if run["same_for_jobs_1_and_2"] else "**not** the same"
    lines += [
        "## Time and episodes",
        "",
        f"`bench/reproduction.py` ran the search twice on fresh storages, in the same run: {same} trials "
        "(trials.csv), front, best and profile for `--jobs 1` and `--jobs 2`.",
        "",
        "| run | trials | full / stopped / repeats | screening episodes | confirmation episodes | search min | "
        "wall min |",
        "|---|---:|---:|---:|---:|---:|---:|",
        timing(two, 2), timing(one, 1),
        "",
        "(search: the trials; wall: the whole command, confirmation included.) " + machine_note(run),
        "",
        "## Commands",
        "",
        "    fggrl readings                                                  # the grades",
        f"    fggrl search specs/searches/section6.toml --trials {run['trials']} --jobs 2 --json   # the front",
        "    fggrl montecarlo --learning specs/learning-section6.toml        # the profile",
        "    nice -n 10 .venv/bin/python bench/reproduction.py               # this page, regenerated",
        "",
        "Episode *i* of a run with seed *S* always uses `numpy.random.SeedSequence(S).spawn(N)[i]`, whatever",
        "the number of processes, so each figure above can be regenerated exactly.",
        "",
    ]
    DOC.write_text("\n".join(lines))
    print(f"wrote {DOC.relative_to(ROOT)} and {PROFILE.relative_to(ROOT)}")
