"""``fggrl search``: an optuna search over combinations of readings, confirmed on held-out seeds."""

from __future__ import annotations

from fggrl import arguments as A


def add_parsers(sub) -> None:
    p = sub.add_parser("search", help="search the combinations of readings for the one closest to section 6")
    p.add_argument("search", metavar="SEARCH_SPEC", help="search file, e.g. specs/searches/section6.toml")
    p.add_argument("--trials", type=A.bounded(1, A.MAX_TRIALS), default=200,
                   help="trials the study should hold when done (default 200); a resumed study runs the rest")
    p.add_argument("--episodes", type=A.episodes, default=None,
                   help="screening episodes of a complete trial (default: the search file's last rung; "
                        "the other rungs scale with it)")
    p.add_argument("--storage", metavar="URL", default=None,
                   help="optuna storage (default sqlite:///logs/searches/NAME/study.db); trials.csv goes beside it")
    p.add_argument("--jobs", "-j", type=A.jobs, default=None,
                   help="processes sharing the study (default and most: the CPUs this process may use)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a report")
    p.set_defaults(func=run)


def _row(label: str, figures: dict, names, extra: str = "") -> str:
    return f"{label:<14}" + "".join(f"{figures[k]:>7}" for k in names) + extra


def format_report(result: dict) -> str:
    names = list(result["paper"])
    conf = result["confirmation"]
    lines = [f"search {result['name']}: {result['trials']} trials in the study ({result['complete']} complete, "
             f"{result['pruned']} pruned, {result['failed']} failed); this run {result['ran']} trials "
             f"in {result['seconds']:.0f} s",
             f"episodes: {result['episodes']['screening']} screening, {result['episodes']['confirmation']} "
             f"confirmation; study in {result['storage']}, trials in {result['csv']}", "",
             f"confirmed on held-out seeds ({conf['replicates']} x {conf['episodes']} episodes, run seeds "
             f"{', '.join(map(str, conf['seeds']))}); deviance per 1000 episodes, summed over {', '.join(names)}:",
             _row("", {k: k for k in names}, names, "   deviance  screening  95% CI of each rate"),
             _row("paper", {k: round(v * conf["episodes"]) for k, v in result["paper"].items()}, names)]

    def line(label, c, screening=None):
        per = {k: round(r * conf["episodes"]) for k, r in c["rate"].items()}
        ci = " ".join(f"[{lo:.3f},{hi:.3f}]" for lo, hi in (c["ci95"][k] for k in names))
        s = f"{screening:>9.1f}" if screening is not None else f"{'':>9}"
        return _row(label, per, names, f" {c['deviance_per_1000']:>10.1f} {s}  {ci}")

    if result["literal"]:
        lines.append(line("literal", result["literal"]))
    for c in result["confirmed"]:
        lines.append(line(f"trial {c['trial']}", c, c["screening"]["deviance_per_1000"]))
    best = result["best"]
    if best:
        lines += ["", f"best confirmed: trial {best['trial']}; its choices that differ from the shipped specs:"]
        lines += [f"    {k} = {v!r}" for k, v in best["changed"].items()] or ["    (none)"]
        lines.append("mean-margin criterion for A and C (reported, not searched): "
                     + ", ".join(f"{k} {r:.3f}" for k, r in best["rate_mean_margin"].items()))
        lines.append(f"overfit: deviance per 1000 episodes {best['screening']['deviance_per_1000']:.1f} on the "
                     f"screening seeds, {best['deviance_per_1000']:.1f} on held-out ones "
                     f"({best['overfit']['deviance_per_1000']:+.1f}); rates screening minus confirmation "
                     + ", ".join(f"{k} {v:+.3f}" for k, v in best["overfit"]["rate"].items()))
    eff = result["effects"]
    if eff["main"]:
        lines += ["", f"what matters ({eff['trials']} trials; share of the variance of the {eff['response']}):"]
        for k, e in list(eff["main"].items())[:8]:
            means = ", ".join(f"{v} {m['mean']:.0f}" for v, m in e["mean_by_value"].items())
            lines.append(f"    {e['eta2']:.3f}  {k.removeprefix('learning.')}  (mean by value: {means})")
        lines.append("  interactions beyond the main effects:")
        lines += [f"    {p['eta2']:.3f}  {' x '.join(k.removeprefix('learning.') for k in p['keys'])}"
                  for p in eff["interactions"][:5]]
    return "\n".join(lines)


def run(args) -> int:
    import json

    from fggrl.commands.montecarlo import job_count
    from fggrl.search import optimize
    from fggrl.search.confirm import confirm
    from fggrl.search.effects import study_effects
    from fggrl.search.spec import load_search

    if args.episodes is not None and args.episodes < 1:
        from fggrl.errors import UsageError

        raise UsageError(f"--episodes must be at least 1, got {args.episodes}")
    spec = load_search(args.search, args.episodes)
    url = args.storage or optimize.default_storage(spec)
    if args.storage is None:
        optimize.csv_path(url, spec).parent.mkdir(parents=True, exist_ok=True)
    jobs = job_count(args.jobs, "local")
    ran = optimize.run_search(spec, url, args.trials, jobs, args.episodes)
    study = optimize.make_study(spec, optimize.open_storage(url))
    trials = study.get_trials(deepcopy=False)
    states = [t.state.name for t in trials]
    confirmation = confirm(spec, study, jobs)
    confirmed = confirmation["confirmed"]
    best = None
    if confirmed:
        b = confirmed[0]
        best = {**b, "changed": {k: v for k, v in b["values"].items() if spec.literal.get(k) != v}}
    n_confirm = sum(c["episodes"] for c in confirmed) + (confirmation["literal"]["episodes"]
                                                          if confirmation["literal"] else 0)
    result = {
        "name": spec.name, "spec": spec.source, "storage": url, "csv": str(optimize.csv_path(url, spec)),
        "trials": states.count("COMPLETE") + states.count("PRUNED"), "complete": states.count("COMPLETE"),
        "pruned": states.count("PRUNED"), "failed": states.count("FAIL"), "ran": ran["ran"],
        "seconds": round(ran["seconds"], 1),
        "study_seconds": round(study.user_attrs.get("fggrl_wall_seconds", 0.0), 1),
        "episodes": {"screening": sum(t.user_attrs.get("episodes", 0) for t in trials), "confirmation": n_confirm},
        "paper": spec.figures,
        "confirmation": {"replicates": spec.replicates, "episodes": spec.confirmation_episodes,
                         "seeds": spec.confirmation_seeds(), "screening_seeds": spec.screening_seeds()},
        "best": best, "confirmed": confirmed, "literal": confirmation["literal"],
        "effects": study_effects(study, spec),
    }
    print(json.dumps(result, indent=2) if args.json else format_report(result))
    return 0
