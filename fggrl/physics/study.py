"""Section 7's robot study: five-legged episodes on a robot that reports its falls, each categorised.

Each episode is the study's experiment (150 steps at v = 1 with a rear leg deficient, the leg
alternating right and left) run through the event-driven supervisor on a backend, the physics robot
by default. Its records are categorised as section 7 defines:

- a *pattern* is ``pattern_steps`` consecutive five-legged steps each taken at its first attempt that
  revisit a state (a cycle); it is *learned* at the last of those steps;
- *perfect*: learned within ``learn_within_steps`` and kept to the end: no reset after it, and every
  later step lands in one of the pattern's states;
- *acceptable*: learned within ``learn_within_steps``, then lost;
- *late*: first learned after ``learn_within_steps``;
- *not learned*: never.

Every attempted transition is tallied by the state it tried to reach, so the study reports the
"on-the-border" states it met: those that stood at some attempts and fell at others, and each fall by
the criterion that decided it (switch, tilt, lifted_foot: fggrl.physics.robot). With
``randomised_robots`` (the shipped study) each episode's robot is drawn within the hardware spec's
tolerances from the episode's seed (fggrl.physics.variation): 30 episodes, 30 robots.
"""

from __future__ import annotations

import dataclasses
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from fggrl.backends.base import Iteration, Outcome, RobotBackend
from fggrl.batch.runner import worker_pool
from fggrl.episode import Setup, StepRecord
from fggrl.errors import SpecError
from fggrl.specs.paths import spec_path
from fggrl.specs.schema import Field, ListOf, load

CATEGORIES = ("perfect", "acceptable", "late", "not_learned")

STUDY_SCHEMA = {
    "experiment": Field(str),
    "episodes": Field(int, minimum=1),
    "deficient_legs": Field(ListOf(int, min_len=1)),
    "learn_within_steps": Field(int, minimum=1),
    "pattern_steps": Field(int, minimum=2),
    "randomised_robots": Field(bool, required=False, default=False,
                               doc="each episode on its own robot drawn within the hardware spec's tolerances"),
    "paper": Field({c: Field(int, minimum=0) for c in CATEGORIES}),
}


@dataclass(frozen=True)
class StudySpec:
    experiment: Path
    episodes: int
    deficient_legs: tuple[int, ...]
    learn_within_steps: int
    pattern_steps: int
    paper: dict[str, int]
    source: str = ""
    randomised_robots: bool = False


def _check(data: dict, path) -> None:
    for i, leg in enumerate(data["deficient_legs"]):
        if not 1 <= leg <= 6:
            raise SpecError(path, f"deficient_legs[{i}]", f"legs are numbered 1..6, got {leg}")
    counted = sum(data["paper"].values())
    if counted != data["episodes"]:  # [paper] categorises the paper's episodes, which ``episodes`` says (section 7)
        raise SpecError(path, "paper", f"the categories count {counted} episodes, the study has {data['episodes']}")


def load_study(path: Path | str | None = None) -> StudySpec:
    path = spec_path(path, "robot-study.toml")
    d = load(path, STUDY_SCHEMA, _check)
    exp = Path(d["experiment"])
    exp = exp if exp.is_absolute() else (Path(path).parent / exp if (Path(path).parent / exp).exists()
                                         else spec_path(None, d["experiment"]))
    return StudySpec(exp, d["episodes"], tuple(d["deficient_legs"]), d["learn_within_steps"], d["pattern_steps"],
                     d["paper"], str(path), d["randomised_robots"])


# ----- categories


def _clean(r: StepRecord) -> bool:
    return r.legs == "five" and r.attempts == 1 and r.source != "reset"


def learned_pattern(records: list[StepRecord], length: int) -> tuple[int, frozenset[int]] | None:
    """(index of the step the first pattern is learned at, its states), or None if none is ever learned."""
    run = 0
    for i, r in enumerate(records):
        run = run + 1 if _clean(r) else 0
        if run >= length:
            window = records[i - length + 1:i + 1]
            states = [w.state for w in window] + [window[-1].next]
            if len(set(states)) < len(states):
                return i, frozenset(states)
    return None


def pattern_cycle(records: list[StepRecord], length: int) -> tuple[int, ...] | None:
    """The first learned pattern's cycle, in walking order from its smallest state (None if none is learned):
    the states between the two visits of the state the pattern's window revisits."""
    found = learned_pattern(records, length)
    if found is None:
        return None
    i, _ = found
    window = records[i - length + 1:i + 1]
    path = [w.state for w in window] + [window[-1].next]
    for end in range(1, len(path)):
        if path[end] in path[:end]:
            cycle = path[path.index(path[end]):end]
            k = cycle.index(min(cycle))
            return tuple(cycle[k:] + cycle[:k])
    return None


def learned_cycle(seed: int = 1, leg: int = 6, episodes: int = 30, backend: str = "sim") -> tuple[int, tuple[int, ...]] | None:
    """(episode, cycle): the first of ``episodes`` episodes of the robot study seeded ``seed`` whose deficient leg is
    ``leg`` that learns a pattern on ``backend`` (the model's robot by default), and its cycle; None if none does."""
    from fggrl.rng import episode_seed
    from fggrl.runtime.runner import run_episode

    _init(None, None, None, None, backend, {})
    spec = _WORKER["spec"]
    if leg not in spec.deficient_legs:
        return None
    for index in range(episodes):
        if spec.deficient_legs[index % len(spec.deficient_legs)] != leg:
            continue
        setup = _WORKER["setups"][leg]
        from fggrl.backends.sim import SimBackend

        records = run_episode(setup, episode_seed(seed, index), backend=SimBackend(setup.tables), episode=index)
        cycle = pattern_cycle(records, spec.pattern_steps)
        if cycle is not None:
            return index, cycle
    return None


def categorise(records: list[StepRecord], spec: StudySpec) -> tuple[str, int | None]:
    """Section 7's category of one episode, and the step its first pattern was learned at."""
    found = learned_pattern(records, spec.pattern_steps)
    if found is None:
        return "not_learned", None
    i, states = found
    step = records[i].step
    if step > spec.learn_within_steps:
        return "late", step
    kept = all(r.source != "reset" and r.next in states for r in records[i + 1:])
    return ("perfect" if kept else "acceptable"), step


# ----- episodes


class _Tally(RobotBackend):
    """A backend that counts, per attempted state, its attempts and falls (the on-the-border states)."""

    def __init__(self, inner: RobotBackend):
        super().__init__()
        self.inner = inner
        self.attempts: Counter = Counter()
        self.falls: Counter = Counter()
        self.fell_by: Counter = Counter()  # criterion -> falls it decided
        self.deficient: tuple[int, ...] = ()

    def start(self, state) -> None:
        self.inner.start(state)

    def execute(self, iteration: Iteration) -> Outcome:
        out = self.inner.execute(iteration)
        state = tuple(0 if i in self.deficient else s for i, s in enumerate(iteration.after, start=1))
        self.attempts[state] += 1  # a deficient leg's command makes no difference: counted as lifted
        self.falls[state] += out.fell
        if out.fell:
            self.fell_by[out.detail.get("fell_by") or "model"] += 1  # the sim backend's falls are the model's
        return out

    def stand_up(self, state) -> None:
        self.inner.stand_up(state)

    def set_deficient(self, legs) -> None:
        self.deficient = tuple(legs)
        self.inner.set_deficient(legs)

    def stop(self, reason: str) -> None:
        self.inner.stop(reason)

    def close(self) -> None:
        self.inner.close()


@dataclass
class Episode:
    index: int
    deficient_leg: int
    category: str
    learned_at: int | None
    falls: int
    resets: int
    attempts: dict  # attempted state (six leg-states) -> attempts
    falls_by_state: dict  # attempted state -> falls
    fell_by: dict = field(default_factory=dict)  # criterion -> falls it decided


@dataclass
class Study:
    spec: StudySpec
    backend: str
    seed: int
    episodes: list[Episode]
    seconds: float = 0.0
    jobs: int = 1
    border: list[dict] = field(default_factory=list)
    hardware: str | None = None  # the hardware spec's path (None: the shipped one)

    @property
    def categories(self) -> dict[str, int]:
        c = Counter(e.category for e in self.episodes)
        return {k: c.get(k, 0) for k in CATEGORIES}

    @property
    def fall_rule(self) -> str:
        """What says the study's robot fell: the hardware spec's ``physics.fall_rule``, or the model's geometry."""
        if self.backend != "mujoco":
            return "model"
        from fggrl.hardware.spec import load_physics

        return str(load_physics(self.hardware)[1].fall_rule)

    @property
    def fell_by(self) -> dict[str, int]:
        total: Counter = Counter()
        for e in self.episodes:
            total.update(e.fell_by)
        return dict(sorted(total.items()))


_WORKER: dict = {}


def _init(study_path: str | None, robot_path, learning_path, hardware_path, backend: str, overrides: dict) -> None:
    from fggrl.batch.overrides import SpecBase

    spec = load_study(study_path)
    base = SpecBase(spec.experiment, robot_path, learning_path).setup(overrides)
    setups = {}
    for leg in sorted(set(spec.deficient_legs)):
        epochs = tuple(dataclasses.replace(e, deficient_legs=(leg,)) if e.deficient_legs else e
                       for e in base.experiment.epochs)
        s = Setup(base.robot, base.learning, dataclasses.replace(base.experiment, epochs=epochs), base.paths)
        s.__dict__["tables"] = base.tables  # the tables depend on the robot only: build them once
        setups[leg] = s
    physics = None
    if backend == "mujoco":
        from fggrl.hardware.spec import load_physics

        physics = load_physics(hardware_path)
    _WORKER.update(spec=spec, setups=setups, physics=physics, backend=backend, hardware_path=hardware_path,
                   live=None)


def _episode(args) -> Episode:
    from fggrl.runtime.runner import run_episode

    index, seed = args
    spec, w = _WORKER["spec"], _WORKER
    leg = spec.deficient_legs[index % len(spec.deficient_legs)]
    setup = w["setups"][leg]
    recorder = _live_recorder(setup, w.get("live"), w["hardware_path"])
    if w["backend"] == "mujoco":
        from fggrl.backends.mujoco import MujocoBackend
        from fggrl.physics.variation import NOMINAL, draw

        hw, phys = w["physics"]
        variation = draw(phys.tolerances, seed, 0) if spec.randomised_robots else NOMINAL
        inner: RobotBackend = MujocoBackend(setup.robot, hw, phys, events=recorder, seed=seed, variation=variation)
        if w.get("on_backend") is not None:  # fggrl physics render --episode: the clip watches this robot
            w["on_backend"](inner)
    else:
        from fggrl.backends.sim import SimBackend

        inner = SimBackend(setup.tables, events=recorder)
    robot = _Tally(inner)
    records = run_episode(setup, seed, backend=robot, episode=index, recorder=recorder)
    robot.close()
    category, learned = categorise(records, spec)
    return Episode(index, leg, category, learned, sum(r.falls for r in records),
                   sum(r.source == "reset" for r in records), dict(robot.attempts), dict(robot.falls),
                   dict(robot.fell_by))


def _live_recorder(setup, live, hardware_path):
    """With a live view (``fggrl robot-study --live``): a Recorder that shows the episode's events and its 3D
    scene (fggrl.view.scene, the kinematics of the hardware spec) on ``live``, as ``fggrl run --live`` does;
    there is no log. Without one, None."""
    if live is None:
        return None
    from fggrl.hardware import load_hardware
    from fggrl.runtime.recorder import Recorder
    from fggrl.view import scene_builder

    return Recorder(live, view=scene_builder(setup, load_hardware(hardware_path)))


def border_states(episodes: list[Episode], margins_by_leg) -> list[dict]:
    """Attempted states that stood at some attempts and fell at others, with their model margins."""
    attempts: Counter = Counter()
    falls: Counter = Counter()
    for e in episodes:
        for s, n in e.attempts.items():
            attempts[(e.deficient_leg, s)] += n
            falls[(e.deficient_leg, s)] += e.falls_by_state.get(s, 0)
    out = []
    for (leg, s), n in attempts.items():
        f = falls[(leg, s)]
        if 0 < f < n:
            out.append({"state": list(s), "deficient_leg": leg, "margin": margins_by_leg(leg, s), "attempts": n,
                        "fell": f})
    return sorted(out, key=lambda d: (-d["attempts"], d["state"]))


def run_study(spec_path_: str | None = None, *, backend: str = "mujoco", seed: int = 1, episodes: int | None = None,
              jobs: int = 1, robot=None, learning=None, hardware=None, overrides: dict | None = None,
              live=None) -> Study:
    """``episodes`` (default: the study spec's) on ``backend``; ``overrides`` are dotted spec keys
    (``learning.readings.five_legged_reward``) as ``fggrl montecarlo --set`` takes them. With ``live``
    (a fggrl.view.live.LiveView) the episodes run one at a time in this process, each shown on it."""
    import time

    from fggrl.model.geometry import state_margin
    from fggrl.rng import episode_seeds

    from fggrl.progress import track

    spec = load_study(spec_path_)
    n = episodes or spec.episodes
    t0 = time.perf_counter()
    seeds = episode_seeds(seed, n)
    init = (spec_path_, robot, learning, hardware, backend, dict(overrides or {}))
    tasks = list(enumerate(seeds))
    _init(*init)  # here too: spec errors before any worker starts, and the robot of the border states
    if live is not None or jobs <= 1:
        _WORKER["live"] = live
        try:
            eps = list(track((_episode(t) for t in tasks), len(tasks), "episodes", desc="robot-study"))
        finally:
            _WORKER["live"] = None
    else:
        with worker_pool(jobs, _init, init) as pool:
            eps = list(track(pool.map(_episode, tasks), len(tasks), "episodes", desc="robot-study"))
    r = _WORKER["setups"][spec.deficient_legs[0]].robot
    study = Study(spec, backend, seed, eps, time.perf_counter() - t0, jobs, hardware=hardware)
    study.border = border_states(eps, lambda leg, s: state_margin(r, s, (leg,)))
    return study


__all__ = ["CATEGORIES", "StudySpec", "Study", "Episode", "load_study", "categorise", "learned_pattern",
           "pattern_cycle", "learned_cycle",
           "run_study", "border_states"]
