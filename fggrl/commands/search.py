"""``fggrl search``: the front of fit against departures from the paper, confirmed on held-out seeds."""

from __future__ import annotations

import sys

from fggrl import arguments as A


def add_parsers(sub) -> None:
    p = sub.add_parser("search", help="search the readings for the front of fit to section 6 against departures")
    p.add_argument("search", metavar="SEARCH_SPEC", help="search file, e.g. specs/searches/section6.toml")
    p.add_argument("--trials", type=A.bounded(1, A.MAX_TRIALS), default=400,
                   help="complete trials the study holds when done, exactly (default 400); a resumed study "
                        "runs the rest")
    p.add_argument("--episodes", type=A.episodes, default=None,
                   help="screening episodes of a complete trial (default: the search file's last rung; "
                        "the other rungs scale with it)")
    p.add_argument("--storage", metavar="URL", default=None,
                   help="optuna storage (default sqlite:///logs/searches/NAME/study.db); its trials go beside it, "
                        "in a CSV named after it (study.db.trials.csv)")
    p.add_argument("--jobs", "-j", type=A.jobs, default=None,
                   help="worker processes (default and most: the CPUs this process may use); the results are "
                        "the same for any number")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a report")
    p.set_defaults(func=run)


def _row(label: str, figures: dict, names, extra: str = "") -> str:
    return f"{label:<16}" + "".join(f"{figures[k]:>7}" for k in names) + extra


def format_report(result: dict) -> str:
    names = list(result["paper"])
    conf = result["confirmation"]
    lines = [f"search {result['name']}: {result['trials']} trials in the study ({result['complete']} ran every rung, "
             f"{result['pruned']} stopped at a rung, {result['repeats']} repeats); this run {result['ran']} trials "
             f"in {result['seconds']:.0f} s",
             f"episodes: {result['episodes']['screening']} screening, {result['episodes']['confirmation']} "
             f"confirmation; study in {result['storage']}, trials in {result['csv']}", "",
             f"the front, confirmed on held-out seeds ({conf['replicates']} x {conf['episodes']} episodes, run seeds "
             f"{', '.join(map(str, conf['seeds']))}); per 1000 episodes, deviance summed over {', '.join(names)}:",
             _row("departures", {k: k for k in names}, names, "   deviance (se)  trial  departing at"),
             _row("paper", {k: round(v * 1000) for k, v in result["paper"].items()}, names)]
    lit = result["literal"]  # (its deviance rounded as the front's are, fggrl.search.front: one value, one figure)
    if lit:
        lines.append(_row(f"default ({len(lit['departures'])})", {k: round(1000 * lit["rate"][k]) for k in names},
                          names, f" {round(lit['deviance_per_1000'], 2):>8.1f} ({round(lit['deviance_se'], 2):.1f})"))
    for e in result["front"]:
        if e["trial"] is None:
            lines.append(f"{e['count']:<16}(no fully screened trial)")
            continue
        departing = ", ".join(k.removeprefix("learning.") for k in e["departures"]) or "-"
        lines.append(_row(str(e["count"]), {k: round(e["confirmed"][k]["per_1000"]) for k in names}, names,
                          f" {e['deviance']:>8.1f} ({e['deviance_se']:.1f}) {e['trial']:>6}  {departing}"))
    prof = result["profile"]
    if prof:
        lines += ["", f"profile by the rule ({result['rule']}): trial {prof['trial']}, "
                      f"{prof['count']} departures"]
    return "\n".join(lines)


def run(args) -> int:
    from fggrl.signals import describe, stop_on_signals

    held = None  # (--trials and --episodes are bounded by their argparse types)
    with stop_on_signals():
        try:
            return _search(args)
        except KeyboardInterrupt as exc:
            name, code = describe(exc)
            held = getattr(exc, "held", None)
            print(f"fggrl search: stopped by {name}; the study keeps every complete trial"
                  + (f" ({held})" if held is not None else "") + ": run the same command to resume",
                  file=sys.stderr, flush=True)
            return code


def _search(args) -> int:
    import json

    from fggrl.commands.montecarlo import job_count
    from fggrl.outputs import no_negative_zero
    from fggrl.progress import Bar
    from fggrl.search import front as fr
    from fggrl.search import optimize
    from fggrl.search import storage as st
    from fggrl.search.confirm import confirm
    from fggrl.search.effects import study_effects
    from fggrl.search.pool import EpisodePool
    from fggrl.search.spec import load_search

    spec = load_search(args.search, args.episodes)
    jobs = job_count(args.jobs, "local")
    url = args.storage or st.default_storage(spec.name)
    if args.storage is None:
        st.csv_path(url, spec.name).parent.mkdir(parents=True, exist_ok=True)
    st.check_url(url)
    lock = st.Lock(url)
    try:
        storage = st.open_storage(url)
        st.check_study(storage, spec, url)
        with EpisodePool(jobs, spec.base.setup(spec.literal)) as pool:
            study = optimize.make_study(spec, storage, url)
            held = min(args.trials, len(optimize.complete(study)))  # (a resumed study's bar starts there)
            with Bar(args.trials, "trials", desc="search", initial=held) as bar:
                try:
                    ran = optimize.run_search(spec, study, pool, args.trials, url,
                                              lambda s, *_: bar.reach(len(optimize.complete(s))))
                except KeyboardInterrupt as exc:
                    exc.held = f"{len(optimize.complete(study))} of {args.trials}"
                    raise
            confirmation = confirm(spec, study, pool)
    finally:
        lock.release()
    trials = optimize.complete(study)
    attrs = [optimize.info(t) for t in trials]
    repeats = sum("duplicate_of" in a for a in attrs)
    full = sum(a.get("reached") == spec.rungs[-1] and "duplicate_of" not in a for a in attrs)
    entries = fr.front(confirmation["confirmed"], spec.max_departures(), spec.figures)
    best, prof = fr.best_entry(entries), fr.profile_entry(entries)
    confirmed_episodes = sum(v["episodes"] for k, v in study.user_attrs.items() if k.startswith("fggrl_confirmation:"))
    result = {
        "name": spec.name, "spec": spec.source, "storage": url, "csv": str(st.csv_path(url, spec.name)),
        "trials": len(trials), "complete": full, "pruned": len(trials) - full - repeats, "repeats": repeats,
        "ran": ran["ran"], "stale_failed": ran["stale"], "seconds": round(ran["seconds"], 1),
        "study_seconds": round(study.user_attrs.get(optimize.WALL, 0.0), 1),
        "episodes": {"screening": sum(a.get("episodes", 0) for a in attrs), "confirmation": confirmed_episodes},
        "paper": spec.figures, "max_departures": spec.max_departures(),
        "confirmation": {"replicates": spec.replicates, "episodes": spec.confirmation_episodes,
                         "seeds": spec.confirmation_seeds(), "screening_seeds": spec.screening_seeds()},
        "front": entries, "best": best, "rule": fr.RULE, "profile": prof,
        "confirmed": confirmation["confirmed"], "literal": confirmation["literal"],
        "effects": study_effects(study, spec),
    }
    print(json.dumps(no_negative_zero(result), indent=2) if args.json else format_report(result))
    return 0
