"""``fggrl replay``: re-run a logged episode from the specs and seed the log stores, and compare.

A simulated run is re-run on the simulated robot and must reproduce every event. A run recorded on
the serial robot is re-run with the falls the real robot had (the decisions then replay exactly),
and each attempt is also put to the simulated robot, to report where the real robot's falls
differed from the model's prediction.
"""

from __future__ import annotations

import json
from collections import Counter
from dataclasses import dataclass, field

from fggrl.episode import setup_of
from fggrl.backends.base import Outcome, RobotBackend
from fggrl.backends.sim import SimBackend
from fggrl.arguments import MAX_SEED
from fggrl.backends import BACKENDS
from fggrl.errors import FggrlError, Verdict, one_line
from fggrl.log import topics as T
from fggrl.log.errors import NotALogFile
from fggrl.model.state import fmt

NOT_REPLAYED = (T.RUN, T.SERIAL, *T.VIEW)  # wall-clock texts, device bytes and the drawn scene: the original run only
ROBOT_NAMES = {"serial": "the serial robot", "mujoco": "the MuJoCo robot"}  # what drove a run, by its backend
OBSERVED = (T.PHASE, T.PHYSICS)  # what a real or physics robot's backend measured: not reproduced by a playback


class PlaybackRobot(RobotBackend):
    """A robot that falls exactly where the recorded one fell; the simulated robot predicts alongside."""

    name = "playback"

    def __init__(self, falls: set[tuple[int, int]], model: SimBackend):
        super().__init__()
        self.falls, self.model = falls, model
        self.disagreements: list[tuple[int, int, tuple, tuple, bool, bool]] = []

    def set_deficient(self, legs) -> None:
        self.model.set_deficient(legs)

    def start(self, state) -> None:
        self.model.start(state)

    def execute(self, it) -> Outcome:
        fell = (it.step, it.attempt) in self.falls
        predicted = self.model.execute(it)
        if predicted.fell != fell:
            self.disagreements.append((it.step, it.attempt, it.before, it.after, fell, predicted.fell))
        if predicted.fell or fell:
            self.model.stand_up(it.before) if fell else self.model.start(it.after)
        return Outcome(fell, predicted.phase_margins)

    def stand_up(self, state) -> None:
        self.model.stand_up(state)


@dataclass
class Divergence:
    index: int  # events that agreed before it
    step: int | None
    topic: str
    field: str
    recorded: object
    replayed: object


@dataclass
class ReplayReport:
    events: int  # events compared
    steps: int
    backend: str
    divergence: Divergence | None = None
    fall_differences: list = field(default_factory=list)
    note: str | None = None
    not_replayed: dict = field(default_factory=dict)  # why -> events of the log left out of the comparison
    recorded_backend: str = "sim"  # the robot the log was recorded on
    lost: str | None = None  # damaged records the reader skipped: their messages cannot be compared

    @property
    def identical(self) -> bool:
        """Every event of the log reproduced: none differs, and none was lost to damage (a log that lost
        messages cannot be called identical to anything)."""
        return self.divergence is None and self.lost is None


@dataclass
class Survey:
    """What a replay must know of a log before re-running it (one pass, kept small)."""

    episode: int | None = None
    steps: int = 0  # the steps to re-run
    falls: set = field(default_factory=set)  # (step, attempt) of each recorded fall
    halted: bool = False  # the supervisor was halted (Ctrl-C, a signal, a fault): the rest is not replayed
    skipped: Counter = field(default_factory=Counter)  # topic -> events not compared


def _skip(real_robot: bool) -> tuple[str, ...]:
    return NOT_REPLAYED + OBSERVED if real_robot else NOT_REPLAYED


def _compared(messages, real_robot: bool, survey: Survey | None = None):
    """The events a replay must reproduce, in log order, with log times unless a real robot was driven.

    The log holds exactly these: a run that was halted is compared up to its halt, since what follows
    (the safe stop, the end event) answered a Ctrl-C, a signal or a fault that a replay does not have.
    """
    skip = _skip(real_robot)
    halted = False
    for t, ns, m in messages:
        if halted or t in skip:
            if survey is not None:
                survey.skipped["after the halt" if halted and t not in skip else t] += 1
            continue
        if t == T.SUPERVISOR and m.get("trigger") == "halt":
            halted = True
            if survey is not None:
                survey.halted = True
                survey.skipped["after the halt"] += 1
            continue
        yield t, 0 if real_robot else ns, m


def survey_of(messages, real_robot: bool) -> Survey:
    """The steps to re-run: up to the last step record, and one more if the log holds the first events
    of the next step (a killed or halted run), which the replay must reproduce as far as they go."""
    sv = Survey()
    last, trailing, finished = 0, False, False
    for t, _, m in _compared(messages, real_robot, sv):
        if sv.episode is None and isinstance(m.get("episode"), int):
            sv.episode = m["episode"]
        if t == T.STEP and isinstance(m.get("step"), int):
            last, trailing, finished = m["step"], False, False
        else:
            trailing = True
            finished = finished or (t == T.SUPERVISOR and m.get("trigger") == "finish")
        if t == T.FALL:
            sv.falls.add((m.get("step"), m.get("attempt")))
    sv.steps = last + (trailing and not finished)
    return sv


def _first_field(a: dict, b: dict) -> str:
    for k in list(a) + [k for k in b if k not in a]:
        if a.get(k, "<absent>") != b.get(k, "<absent>"):
            return k
    return "?"


def difference(i: int, r, p) -> Divergence | None:
    """How the i-th recorded event ``r`` and replayed event ``p`` differ; None if they are the same."""
    if r == p:
        return None
    (rt, rns, rm), (pt, pns, pm) = r, p
    step = rm.get("step", pm.get("step"))
    if rt != pt:
        return Divergence(i, step, rt, "topic", rt, pt)
    if rm == pm:
        return Divergence(i, step, rt, "log_time_ns", rns, pns)
    f = _first_field(rm, pm)
    return Divergence(i, step, rt, f, rm.get(f), pm.get(f))


class _Enough(Exception):
    """The replay has gone as far as the log: every recorded event is compared, or one differs."""


class ComparingWriter:
    """The replay's writer: compares each replayed event with the next recorded one as it is made."""

    def __init__(self, recorded, real_robot: bool, whole: bool):
        self.recorded = iter(recorded)
        self.whole = whole  # the log holds the whole run: a replayed event beyond it is a divergence
        self.skip = _skip(real_robot)
        self.real_robot = real_robot
        self.compared = 0
        self.divergence: Divergence | None = None

    def write(self, topic: str, message: dict, log_time_ns: int) -> None:
        if self.divergence is not None:  # the first one stands: a library on the way may have swallowed _Enough
            raise _Enough
        if topic in self.skip:
            return
        replayed = (topic, 0 if self.real_robot else log_time_ns, json.loads(json.dumps(T.as_logged(topic, message))))
        recorded = next(self.recorded, None)
        if recorded is None:  # the log ends here; if the run was killed or halted, the replay has shown all it can
            if self.whole:
                self.divergence = Divergence(self.compared, message.get("step"), topic, "event count",
                                             self.compared, f"more than {self.compared}")
            raise _Enough
        self.divergence = difference(self.compared, recorded, replayed)
        if self.divergence is not None:
            raise _Enough
        self.compared += 1

    def finish(self) -> None:
        """The replay ended: a recorded event still unmatched is a divergence."""
        left = next(self.recorded, None)
        if self.divergence is None and left is not None:
            t, _, m = left
            more = 1 + sum(1 for _ in self.recorded)
            self.divergence = Divergence(self.compared, m.get("step"), t, "event count", self.compared + more,
                                         self.compared)


def replay_log(path, backend: str | None = None) -> ReplayReport:
    """Replay the log at ``path``, reading it twice (a survey, then the comparison) in flat memory."""
    from fggrl.log.reader import stream_log

    first = stream_log(path)  # a log still being written grows: the second pass reads what the first saw
    return _replay(first, lambda: stream_log(path, upto=first.size).messages, backend)


def replay_contents(contents, backend: str | None = None) -> ReplayReport:
    """Replay a log read with read_log."""
    return _replay(contents, lambda: contents.messages, backend)


_MAX_SEED_DIGITS = 4000  # a whole number Python reads (its limit is 4300 digits); any seed fggrl writes is far shorter


def seed_of(contents) -> int:
    """The seed the log stores: a whole number 0, 1, 2, ... (what ``fggrl run --seed`` writes)."""
    seed = contents.metadata.get("seed")
    if seed is None:
        raise FggrlError(f"{contents.path}: the log stores no seed; it cannot be replayed")
    shown = seed if len(seed) <= 40 else seed[:40] + "..."
    if not (seed.isascii() and seed.isdigit() and len(seed) <= _MAX_SEED_DIGITS):
        raise NotALogFile(f"{contents.path}: the log's seed {shown!r} is not a whole number 0, 1, 2, ...: "
                          "it cannot be replayed")
    if int(seed) > MAX_SEED:
        raise NotALogFile(f"{contents.path}: the log's seed {shown} is beyond the seeds fggrl run takes "
                          f"(0 to {MAX_SEED:,}): it cannot be replayed")
    return int(seed)


def _replay(contents, messages_again, backend: str | None) -> ReplayReport:
    from fggrl.log.upgrade import require_current
    from fggrl.runtime.recorder import Recorder, machines_from_metadata, run_event
    from fggrl.runtime.runner import run_episode

    require_current(contents)  # an older log format: one line, naming it
    md = contents.metadata
    seed = seed_of(contents)
    setup = setup_of(contents)
    machines = machines_from_metadata(md, origin=contents.path)
    recorded_backend = md.get("backend", "sim")
    if recorded_backend not in BACKENDS:
        raise NotALogFile(f"{contents.path}: the log names the backend {one_line(recorded_backend)[:40]!r}, not one "
                          f"of fggrl's ({', '.join(BACKENDS)}): it cannot be replayed")
    backend = backend or "sim"  # every log replays on the simulated robot (a serial or physics one with its falls)
    if backend != "sim":
        raise FggrlError(f"{contents.path}: a replay runs on the simulated robot only (--backend sim), not {backend}")
    real = recorded_backend != "sim"
    survey = survey_of(contents.messages, real)
    if survey.steps == 0:
        raise Verdict(f"{contents.path}: the log holds no step; nothing to replay (check fails it alike)")
    writer = ComparingWriter(_compared(messages_again(), real), real, contents.complete and not survey.halted)
    recorder = Recorder(writer)
    robot = PlaybackRobot(survey.falls, SimBackend(setup.tables)) if real else SimBackend(setup.tables, events=recorder)
    run_event(recorder, "start", f"replay of {contents.path}")  # the original's start event, for the clock
    try:
        run_episode(setup, seed, backend=robot, recorder=recorder, steps=survey.steps, episode=survey.episode or 0,
                    machines=machines)
    except _Enough:
        pass
    else:
        writer.finish()
    report = ReplayReport(writer.compared, survey.steps, backend, writer.divergence,
                          not_replayed=dict(survey.skipped), recorded_backend=recorded_backend)
    if isinstance(robot, PlaybackRobot):
        report.fall_differences = robot.disagreements
    if contents.damage:
        n = len(contents.damage)
        report.lost = f"{n} damaged record{'s' if n > 1 else ''} lost {'their' if n > 1 else 'its'} messages"
    if contents.recovered and not contents.closed and not contents.damage and not contents.cut_short:
        report.note = (f"{contents.path} has no footer (the run was killed, or is still being written): replayed the "
                       f"recovered part, up to its last complete record ({contents.recovered})")
    elif contents.recovered:
        report.note = f"{contents.recovered}; compared the recovered part"
    return report


def format_report(report: ReplayReport, deficient=()) -> str:
    lines = []
    if report.note:
        lines.append(report.note)
    d = report.divergence
    left_out = ", ".join(f"{t} ({n:,})" for t, n in report.not_replayed.items())
    total = report.events + sum(report.not_replayed.values())
    if d is None and report.lost:
        lines.append(f"replay not identical: {report.lost}, which cannot be compared; the {report.events:,} events "
                     f"left in {report.steps} steps reproduce exactly (of the log's {total:,}; not replayed: "
                     f"{left_out or 'none'})")
    elif d is None:
        lines.append(f"replay identical: {report.events:,} events in {report.steps} steps reproduced exactly "
                     f"(of the log's {total:,}; not replayed: {left_out or 'none'})")
    else:
        lines.append(f"replay differs at event {d.index + 1:,} (step {d.step}, {d.topic}, field {d.field!r}): "
                     f"recorded {d.recorded!r}, replayed {d.replayed!r}; {d.index:,} events agree before it")
    if report.backend == "sim" and report.fall_differences is not None and report.fall_differences:
        robot = ROBOT_NAMES.get(report.recorded_backend, f"the {report.recorded_backend} robot")
        lines.append(f"{robot}'s falls differ from the model's at {len(report.fall_differences)} attempts:")
        for step, attempt, a, b, fell, pred in report.fall_differences:
            lines.append(f"  step {step} attempt {attempt}: {fmt(a)} -> {fmt(b)} "
                         f"{'fell' if fell else 'stood'}, the model predicts it {'falls' if pred else 'stands'}")
    return "\n".join(lines)
