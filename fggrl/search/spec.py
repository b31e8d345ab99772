"""Search files (specs/searches/*.toml): the space of readings and constants, the objective, the seeds.

    name = "section6"
    experiment = "experiments/paper-table1.toml"

    [space]                              # dotted keys (as `fggrl sweep` and `--set` take them) -> values
    "learning.readings.p_u" = ["mean", "sum-capped", "max"]

    [screening]                          # a trial runs its episodes in rungs (cumulative counts) and goes
    episodes = [100, 300, 1000]          # on past a rung only while among the best `keep` of the trials
    keep = 0.34                          # that reached it
    seed = 0                             # rung k runs its new episodes with run seed seed + k

    [confirmation]                       # the best `top` complete trials, re-run on held-out seeds:
    top = 5                              # replicate r runs `episodes` episodes with run seed seed + r
    replicates = 3
    episodes = 1000
    seed = 1000

Seeds: a run seed S gives episode i the seed ``SeedSequence(S).spawn(N)[i]``, that is entropy S and
spawn key (i,). The screening run seeds and the confirmation run seeds are refused unless they are
different integers, so no confirmation episode ever uses a seed of a screening episode.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

from fggrl.batch import runner
from fggrl.batch.overrides import SpecBase, UnknownKey
from fggrl.batch.sweep import _resolve_experiment
from fggrl.errors import SpecError
from fggrl.specs.experiment import check_name
from fggrl.specs.grades import grade_of
from fggrl.specs.paths import user_path
from fggrl.specs.learning import READING_SHORTHANDS
from fggrl.specs.schema import Field, ListOf, load

# The success criteria define what is measured (section 6): they stay literal and are never searched.
CRITERIA = ("learning.readings.success_margin", "learning.readings.five_legged_success",
            "learning.readings.success_bound", "learning.readings.judged_steps")
STATISTICS = ("binomial-deviance",)

SEARCH_SCHEMA = {
    "name": Field(str),
    "description": Field(str, required=False, default=""),
    "experiment": Field(str, required=False, default=None),
    "objective": Field({
        "statistic": Field(str, required=False, default="binomial-deviance", choices=STATISTICS),
        "figures": Field(ListOf(str, min_len=1), required=False, default=None),  # default: the paper's
    }),
    "space": Field(dict, required=False, default={}),
    "screening": Field({
        "episodes": Field(ListOf(int, min_len=1), required=False, default=[100, 300, 1000]),
        "keep": Field(float, required=False, default=1 / 3, minimum=1e-9, maximum=1.0),
        "seed": Field(int, required=False, default=0, minimum=0),
    }),
    "confirmation": Field({
        "top": Field(int, required=False, default=5, minimum=1),
        "replicates": Field(int, required=False, default=3, minimum=1),
        "episodes": Field(int, required=False, default=1000, minimum=1),
        "seed": Field(int, required=False, default=1000, minimum=0),
    }),
    "sampler": Field({
        "seed": Field(int, required=False, default=0, minimum=0),
        "startup_trials": Field(int, required=False, default=16, minimum=0),
        "batch": Field(int, required=False, default=8, minimum=1, maximum=64,
                       why="trials suggested together and screened in parallel"),
    }),
}


@dataclass
class SearchSpec:
    name: str
    description: str
    source: str
    base: SpecBase
    space: dict[str, list]  # dotted key -> its candidate values, in the file's order
    literal: dict[str, object]  # dotted key -> the value that leaves the shipped specs unchanged
    figures: dict[str, float]  # the paper's rate of every figure the objective sums over
    rungs: list[int]
    keep: float
    screening_seed: int
    top: int
    replicates: int
    confirmation_episodes: int
    confirmation_seed: int
    sampler_seed: int
    startup_trials: int
    batch: int = 8
    grades: dict = None  # dotted key -> value -> fggrl.specs.grades.Graded

    def departures(self, values: dict) -> list[str]:
        """The keys at which ``values`` departs from the text (fggrl.specs.grades), in the space's order."""
        return [k for k in self.space if self.grades[k][values[k]].grade == "departure"]

    def text_value(self, key: str):
        """The value of ``key`` graded literal: what the text states (the shipped default may depart from it,
        as Eq. (3)'s weight does); None where every value is a reading."""
        return next((v for v in self.space[key] if self.grades[key][v].grade == "literal"), None)

    def max_departures(self) -> int:
        """The most departures a point of the space can make: one per key with a departing value."""
        return sum(any(g.grade == "departure" for g in by.values()) for by in self.grades.values())

    def grading(self) -> str:
        """A fingerprint of the grades of the space's values: a study is judged by the grading it was made with."""
        what = {k: {str(v): [g.grade, g.section, g.quote] for v, g in by.items()} for k, by in self.grades.items()}
        return hashlib.sha256(json.dumps(what, sort_keys=True).encode()).hexdigest()[:16]

    def screening_seeds(self) -> list[int]:
        """The run seed of each rung's new episodes."""
        return [self.screening_seed + k for k in range(len(self.rungs))]

    def confirmation_seeds(self) -> list[int]:
        return [self.confirmation_seed + r for r in range(self.replicates)]

    def fingerprint(self) -> str:
        """What makes two trials comparable: the space, the objective and the screening episodes."""
        what = {"space": self.space, "figures": self.figures, "rungs": self.rungs, "keep": self.keep,
                "seeds": self.screening_seeds(), "experiment": self.base.paths["experiment"].name,
                "sampler": [self.sampler_seed, self.startup_trials, self.batch]}
        return hashlib.sha256(json.dumps(what, sort_keys=True).encode()).hexdigest()[:16]

    def describe(self) -> dict:
        return {"space": self.space, "figures": self.figures, "rungs": self.rungs,
                "screening_seeds": self.screening_seeds(), "source": self.source}


def scaled_rungs(rungs: list[int], episodes: int) -> list[int]:
    """The rungs rescaled so that the last is ``episodes`` (``--episodes``), at least 1 apart."""
    out, last = [], 0
    for r in rungs:
        last = max(last + 1, round(r * episodes / rungs[-1]))
        out.append(last)
    out[-1] = max(out[-1], episodes)
    return out


def _is_scalar(v) -> bool:
    return isinstance(v, (str, bool, int, float))


def load_search(path: str | Path, episodes: int | None = None) -> SearchSpec:
    """Read and check a search file: every key must name a spec value, every value must be valid."""
    path = user_path(path)
    data = load(path, SEARCH_SCHEMA)
    check_name(data["name"], path, "name", "the folder logs/searches/NAME, its study and trials")
    base = SpecBase(_resolve_experiment(data["experiment"], path))
    try:
        literal_setup = base.setup({})
    except SpecError as exc:
        raise SpecError(path, "experiment", str(exc)) from None
    literal_key = runner.payload_key(runner.payload(literal_setup))

    space, literal, grades = {}, {}, {}
    if not data["space"]:
        raise SpecError(path, "space", "empty: name at least one dotted key with a list of values")
    split_keys = {f"learning.readings.{s}" for pair in READING_SHORTHANDS.values() for s in pair}
    for key, values in data["space"].items():
        where = f'space."{key}"'
        if key in CRITERIA:
            raise SpecError(path, where, "a success criterion defines what is measured: it stays literal "
                                         "and cannot be searched")
        short = key.removeprefix("learning.readings.")
        if short in READING_SHORTHANDS and any(k in split_keys for k in data["space"]):
            raise SpecError(path, where, f"sets {' and '.join(READING_SHORTHANDS[short])} at once; "
                                         "search the per-mode keys instead")
        try:
            base.check_key(key)
        except UnknownKey as exc:
            raise SpecError(path, where, str(exc)) from None
        if not isinstance(values, list) or not values:
            raise SpecError(path, where, "expected a non-empty list of values")
        for j, v in enumerate(values):
            if not _is_scalar(v):
                raise SpecError(path, f"{where}[{j}]", f"expected a string, number or true/false, got {v!r}")
            if values.index(v) != j:
                raise SpecError(path, f"{where}[{j}]", f"{v!r} is listed twice")
            try:
                s = base.setup({key: v})
            except SpecError as exc:
                raise SpecError(path, f"{where}[{j}]", exc.problem) from None
            if runner.payload_key(runner.payload(s)) == literal_key:
                literal[key] = v
            grade = grade_of(key, v)
            if grade is None:
                raise SpecError(path, f"{where}[{j}]", f"{v!r} has no grade against the paper's text "
                                                       "(fggrl/specs/grades.py; `fggrl readings` lists them)")
            grades.setdefault(key, {})[v] = grade
        space[key] = list(values)

    paper = literal_setup.experiment.paper
    if not paper:
        raise SpecError(path, "experiment", "the experiment has no [paper] figures to compare with")
    rates = {k: v / paper["episodes"] for k, v in paper["success"].items()}
    names = data["objective"]["figures"] or list(rates)
    for j, k in enumerate(names):
        if k not in rates:
            raise SpecError(path, f"objective.figures[{j}]", f"the paper reports no figure {k!r} "
                                                             f"(it reports: {', '.join(rates)})")
    for k in names:
        if not 0.0 < rates[k] < 1.0:
            raise SpecError(path, "objective.figures", f"the paper's rate of {k} is {rates[k]}: the deviance "
                                                       "needs a rate strictly between 0 and 1")

    sc, cf, sm = data["screening"], data["confirmation"], data["sampler"]
    rungs = sc["episodes"]
    if any(b <= a for a, b in zip(rungs, rungs[1:])) or rungs[0] < 1:
        raise SpecError(path, "screening.episodes", f"expected increasing episode counts, got {rungs}")
    if episodes is not None:
        rungs = scaled_rungs(rungs, episodes)
    spec = SearchSpec(
        name=data["name"], description=data["description"], source=str(path), base=base, space=space,
        literal=literal, figures={k: rates[k] for k in names}, rungs=rungs, keep=sc["keep"],
        screening_seed=sc["seed"], top=cf["top"], replicates=cf["replicates"],
        confirmation_episodes=cf["episodes"], confirmation_seed=cf["seed"],
        sampler_seed=sm["seed"], startup_trials=sm["startup_trials"], batch=sm["batch"], grades=grades)
    shared = set(spec.screening_seeds()) & set(spec.confirmation_seeds())
    if shared:
        raise SpecError(path, "confirmation.seed", f"run seeds {sorted(shared)} are also screening seeds: "
                                                   "confirmation must use seeds the search never saw")
    return spec
