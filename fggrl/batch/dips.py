"""How epochs A, C and E fail (docs/reproduction.md, "How A, C and E fail"): over many episodes on the compiled
interpreter, where the last ten steps of A and C come from and which of them dip to 6 cm or below (section 6's
criterion), and the five-legged cycles epoch E settles into, beside the paper's two (Fig. 4, section 7).

Cycles are compared with the deficient leg left out and up to rotation (a cycle has no first state).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

from fggrl.batch.summary import cycle_start
from fggrl.episode import Setup, epoch_records, epoch_succeeded
from fggrl.model.state import decode
from fggrl.progress import track
from fggrl.rng import episode_seeds

WINDOW = 10  # section 6: "in the last ten steps"
# The paper's learned five-legged cycles, leg 6 left out: Fig. 4 (simulation) and section 7 (the robot)
PAPER_CYCLES = {
    "Fig. 4": ((4, 3, 0, 4, 0), (5, 4, 0, 5, 2), (0, 5, 3, 0, 3), (2, 0, 4, 2, 4), (3, 2, 5, 3, 5)),
    "section 7": ((0, 5, 0, 3, 5), (4, 0, 2, 4, 0), (5, 0, 3, 0, 4)),
}


def canonical(cycle) -> tuple:
    """The rotation of ``cycle`` that is smallest, so that two listings of one cycle compare equal."""
    cycle = tuple(cycle)
    return min(cycle[i:] + cycle[:i] for i in range(len(cycle)))


@dataclass
class Dips:
    episodes: int
    seed: int
    learning: str
    sources: dict = field(default_factory=lambda: {k: Counter() for k in "AC"})  # every last-ten step, by source
    dips: dict = field(default_factory=lambda: {k: Counter() for k in "AC"})  # steps at or below the criterion
    dip_sources: dict = field(default_factory=lambda: {k: Counter() for k in "AC"})
    e_failed: Counter = field(default_factory=Counter)  # failed E episodes: "reset" among the last ten, or "fall"
    e_falls: int = 0
    e_resets: int = 0
    cycles: Counter = field(default_factory=Counter)

    def to_json(self) -> dict:
        margin = {k: {f"{m:g}" if m is not None else "none": n for m, n in sorted(
            self.dips[k].items(), key=lambda kv: (kv[0] is None, kv[0] or 0))} for k in "AC"}
        return {"episodes": self.episodes, "seed": self.seed, "learning": self.learning,
                "last_ten_sources": {k: dict(self.sources[k]) for k in "AC"}, "dips_by_margin": margin,
                "dip_sources": {k: dict(self.dip_sources[k]) for k in "AC"},
                "e_failed": dict(self.e_failed), "e_falls_per_episode": self.e_falls / self.episodes,
                "e_resets_per_episode": self.e_resets / self.episodes,
                "e_cycles": sum(self.cycles.values()), "e_distinct_cycles": len(self.cycles),
                "paper_cycles": {name: self.cycles[canonical(c)] for name, c in PAPER_CYCLES.items()},
                "most_frequent": [[[list(s) for s in c], n] for c, n in self.cycles.most_common(3)]}


def count_dips(setup: Setup, episodes: int, seed: int, machines: tuple | None = None) -> Dips:
    """The tallies of ``episodes`` episodes of run seed ``seed`` (episode i: SeedSequence(seed).spawn(N)[i]),
    walked by ``machines`` (leg, supervisor; None: the shipped ones)."""
    from fggrl.kernel.run import KernelSetup
    from fggrl.runtime.models import compiled

    kernel = KernelSetup(setup, None, compiled(machines))
    epochs = {e.name: e for e in setup.experiment.epochs}
    out = Dips(episodes, seed, setup.paths.get("learning", ""))
    seeds = episode_seeds(seed, episodes)
    for i, records in enumerate(track((kernel.records(s, i) for i, s in enumerate(seeds)), episodes,
                                      "episodes", desc="dips")):
        for k in "AC":
            epoch = epochs[k]
            tail = epoch_records(records, epoch)[-WINDOW:]
            out.sources[k].update(r.source for r in tail)
            bad = [r for r in tail if r.margin is None or r.margin <= epoch.success.margin_cm]
            out.dips[k].update(r.margin for r in bad)
            out.dip_sources[k].update(r.source for r in bad)
        e = epoch_records(records, epochs["E"])
        out.e_falls += sum(r.falls for r in e)
        out.e_resets += sum(r.source == "reset" for r in e)
        if not epoch_succeeded(records, epochs["E"], setup.learning):
            out.e_failed["reset" if any(r.source == "reset" for r in e[-WINDOW:]) else "fall"] += 1
        found = cycle_start(e)
        if found:
            out.cycles[canonical(decode(q)[:5] for q in found[1])] += 1
    return out


SOURCES = (("fsg", "free state generation"), ("memorized-transition", "memorized transition"),
           ("memorized-state", "memorized state"))  # section 4.2: where a step's next state came from


def format_report(d: Dips) -> str:
    """The tallies as a person reads them: a table per epoch A and C, sentences for E."""
    def cycle(c) -> str:
        return " -> ".join("[" + " ".join(map(str, s)) + " X]" for s in c)

    def margins(counter) -> str:
        found = sorted(counter.items(), key=lambda kv: (kv[0] is None, kv[0] or 0))
        return ", ".join(f"{n} at {'no support' if m is None else f'{m:g} cm'}" for m, n in found) or "none"

    known = {k for k, _ in SOURCES}
    columns = [*SOURCES, *((k, k) for k in sorted({s for k in "AC" for s in d.sources[k]} - known))]
    width = max(len(name) for _, name in columns) + 2
    lines = [f"{d.episodes} episodes, run seed {d.seed} (episode i: SeedSequence({d.seed}).spawn(N)[i]); "
             f"learning spec {d.learning}", "",
             f"the last {WINDOW} steps of A and C, by where each step came from (section 4.2); a dip is a step at or "
             "below the epoch's margin criterion (section 6)",
             f"{'':<10}{'steps':>7}" + "".join(f"{name:>{width}}" for _, name in columns)]
    for k in "AC":
        for label, counter in ((f"{k}", d.sources[k]), (f"{k} dips", d.dip_sources[k])):
            lines.append(f"{label:<10}{sum(counter.values()):>7}" + "".join(f"{counter[s]:>{width}}"
                                                                             for s, _ in columns))
        lines.append(f"{'':<10}the dips' margins: {margins(d.dips[k])}")
    failed = sum(d.e_failed.values())
    lines += ["", f"E: {failed} of {d.episodes} episodes failed, {d.e_failed['reset']} with a reset among the last "
                  f"{WINDOW} steps and {d.e_failed['fall']} with a fall only; per episode "
                  f"{d.e_falls / d.episodes:.1f} falls and {d.e_resets / d.episodes:.1f} resets",
              f"E: {sum(d.cycles.values())} episodes end in a five-legged cycle, {len(d.cycles)} distinct; "
              + ", ".join(f"{name}'s in {d.cycles[canonical(c)]}" for name, c in PAPER_CYCLES.items())]
    if d.cycles:
        lines.append("the most frequent (leg 6 left out, X):")
        lines += [f"   {n} episode{'s' if n != 1 else ''}: {cycle(c)}" for c, n in d.cycles.most_common(3)]
    return "\n".join(lines)
