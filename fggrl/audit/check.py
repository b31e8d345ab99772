"""``fggrl check``: audit a recorded run against the paper's rules, without re-running it.

The rules are computed from the specs stored in the log through the model layer (stepping,
geometry, tables) and an independent rebuild of the utility table (fggrl.audit.utilities);
nothing of fggrl.learning or fggrl.runtime is used.
"""

from __future__ import annotations

import dataclasses
import math
from collections import Counter, defaultdict
from dataclasses import dataclass, field

from fggrl.audit.utilities import TOL, UtilityAudit
from fggrl.episode import Setup, setup_of
from fggrl.backends import BACKENDS
from fggrl.errors import FggrlError, one_line
from fggrl.learning import reward_stood_five
from fggrl.log import topics as T
from fggrl.log.reader import Undecodable
from fggrl.log.seal import Seal, step_text
from fggrl.log.validate import Validator
from fggrl.model.geometry import EPS, state_margin
from fggrl.model.state import INITIAL_STATE, encode, fmt
from fggrl.model.stepping import leg_move_name, touchdown_of

RULES = {
    "specs": "the specs the log stores load, every number in them is finite, and the backend it names is fggrl's",
    "readable": "every record of the log can be read: a damaged record is named by topic and byte, and the audit "
                "goes on after it",
    "schema": "every record fits its topic's schema (fggrl.log.topics)",
    "records": "a log holds at least one step, whatever ended the run (a log of no step has nothing that "
               "can hold); each step has one step record; steps come in order, none twice",
    "end": "the run's end event is last and closes exactly the step records the log holds (count and digest)",
    "leg-move": "every leg transition is a legal move at its speed (docs/design.md section 1)",
    "leg-composition": "the leg transitions of the step's last attempt compose P(n) -> P(n+1)",
    "continuity": "each step starts where the previous one ended; steps are numbered 1, 2, ...",
    "schedule": "epoch and commanded speed follow the experiment spec (Table 1)",
    "speed-command": "each step's commanded speed is the last /fggrl/speed command before it, which names the one before",
    "six-legged-good": "six legs: P(n) and P(n+1) satisfy the rule of neighbourhood, neither -1 nor -2 at the speed used",
    "speed-change": "v = 1 only while P(n) is not good at the commanded speed (section 4.3)",
    "margin": "the recorded margin is the geometry's margin of P(n+1), deficient legs removed (section 2)",
    "theorem-1": "six legs, no deficient leg: margin >= (P - R)/2",
    "reward": "the reward follows Eq. (1) on six legs, Eq. (5) on five; /fggrl/reward says the same as the step",
    "candidate": "the candidate taken at the step's last attempt is P(n+1), found the way the step says",
    "supervisor": "the supervisor's transitions chain: each starts in the state the previous one reached",
    "five-legged": "five legs: at most the spec's attempts, falls = failed attempts, a give-up resets to [1 1 1 1 1 1]",
    "fall": "a simulated fall happens exactly when the attempted state is unstable",
    "utility-table": "the utility table rebuilt from the recorded updates follows section 4.1",
}
# What the rules above read; the other topics of a log are listed as not audited.
AUDITED = (T.STEP, T.LEG, T.FALL, T.UTILITY, T.REWARD, T.SPEED, T.CANDIDATE, T.SUPERVISOR, T.RUN)
CLOSING = ("end", "interrupted", "fault")  # the /fggrl/run events that end a run
_VALIDATORS = {topic: Validator(schema) for topic, schema in T.SCHEMAS.items()}


@dataclass
class Violation:
    episode: int | None  # None: the log as a whole
    step: int | None
    rule: str
    detail: str

    def __str__(self) -> str:
        where = "log" if self.episode is None else f"episode {self.episode}"
        if self.step is not None:
            where += f" step {self.step}"
        return f"{where}: {self.rule}: {self.detail}"


@dataclass
class Report:
    steps: int = 0
    events: int = 0  # every message of the log
    topics: Counter = field(default_factory=Counter)  # messages per topic
    violations: list[Violation] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.violations

    @property
    def not_audited(self) -> dict[str, int]:
        """Topics of the log that no rule reads, with their message counts."""
        return {t: n for t, n in sorted(self.topics.items()) if t not in AUDITED}


def non_finite(value, where: str) -> list[str]:
    """Where a spec holds NaN or an infinity (each would switch a comparison, and so a rule, off)."""
    if isinstance(value, float):
        return [] if math.isfinite(value) else [f"{where} = {value}"]
    if dataclasses.is_dataclass(value):
        return [x for f in dataclasses.fields(value) for x in non_finite(getattr(value, f.name), f"{where}.{f.name}")]
    if isinstance(value, dict):
        return [x for k, v in value.items() for x in non_finite(v, f"{where}.{k}")]
    if isinstance(value, (list, tuple)):
        return [x for i, v in enumerate(value) for x in non_finite(v, f"{where}[{i}]")]
    return []


def _load_setup(contents, rep: Report) -> Setup | None:
    try:
        setup = setup_of(contents)
    except FggrlError as e:  # a stored spec the loaders refuse: the run cannot be judged
        rep.violations.append(Violation(None, None, "specs", " ".join(str(e).split())))
        return None
    except (ValueError, TypeError, KeyError, IndexError, RecursionError, OverflowError, MemoryError) as e:
        # the spec texts come from the log, not from the user: whatever a loader trips on is a violation
        problem = " ".join(str(e).split())[:200] or type(e).__name__
        rep.violations.append(Violation(None, None, "specs", f"the stored specs cannot be loaded "
                                                             f"({type(e).__name__}: {problem})"))
        return None
    bad = [x for name in ("robot", "learning", "experiment")
           for x in non_finite(getattr(setup, name), f"spec.{name}")]
    if bad:
        rep.violations.append(Violation(None, None, "specs", f"not a finite number: {', '.join(bad)}"))
        return None
    return setup


def check_contents(contents, setup: Setup | None = None) -> Report:
    """Audit ``contents`` (from read_log or stream_log) in one pass, keeping one step's events at a time."""
    from fggrl.log.upgrade import require_current
    from fggrl.log.validate import stored_schema_problems

    require_current(contents)  # an older log format: one line, naming it
    rep = Report()
    setup = setup or _load_setup(contents, rep)
    if setup is None:
        for topic, _, msg in contents.messages:
            rep.events += 1
            if type(msg) is Undecodable:
                rep.violations.append(_unreadable(msg, None, None))
            else:
                rep.topics[topic] += 1
        return rep
    backend = contents.metadata.get("backend", "sim")
    if backend not in BACKENDS:
        rep.violations.append(Violation(None, None, "specs", f"the log names the backend {one_line(backend)[:40]!r}, "
                                                             f"not one of fggrl's ({', '.join(BACKENDS)})"))
    audit = _LogAudit(setup, backend == "sim", rep)
    for topic, _, msg in contents.messages:
        if type(msg) is Undecodable:
            audit.lost(msg)
        else:
            audit.take(topic, msg)
    if contents.cut_short:
        rep.violations.append(Violation(None, None, "readable", contents.cut_short))
    audit.finish(contents.complete or contents.closed)
    rep.violations += [Violation(None, None, "schema", p) for p in stored_schema_problems(contents.schemas, T.SCHEMAS)]
    return rep


class _LogAudit:
    """The log-wide rules (schema, records, end), feeding each step's events to its episode's audit."""

    def __init__(self, setup: Setup, simulated: bool, rep: Report):
        self.setup, self.simulated, self.rep = setup, simulated, rep
        self.episodes: dict[int, _EpisodeAudit] = {}
        self.seal = Seal()  # of the step records read so far
        self.closing = None  # the /fggrl/run event that ended the run
        self.key, self.group, self.broken = None, [], False  # the step whose events are being gathered
        self.gap = self.gap_next = False  # a record of the step being gathered (of the next one) could not be read
        self.table_lost = self.table_lost_next = False  # ... and it may have been an update of the utility table

    def lost(self, record: Undecodable) -> None:
        """A record that could not be read: a violation where it stands; the step it belongs to is not
        judged (its other records are), and the audit takes up again at the next step."""
        rep, key = self.rep, self.key
        rep.events += 1
        if record.topic:
            rep.topics[record.topic] += 1
        rep.violations.append(_unreadable(record, *(key if key is not None else (None, None))))
        if record.topic is not None and record.topic not in AUDITED:
            return  # no rule reads it
        after_step = any(t == T.STEP for t, _ in self.group)
        table = record.topic in (None, T.UTILITY, T.STEP)
        if record.topic is None or not after_step:
            self.gap = True  # a chunk's worth may hold this step's records and the next one's
            self.table_lost |= table
        if record.topic is None or after_step:
            self.gap_next = True  # the step record is this step's last: what follows it is the next step's
            self.table_lost_next |= table

    def take(self, topic: str, msg: dict) -> None:
        rep = self.rep
        rep.events += 1
        rep.topics[topic] += 1
        if topic == T.STEP:
            self.seal.add(step_text(msg))
        validator = _VALIDATORS.get(topic)
        if validator is None:
            return
        found = validator.problems(msg)
        key = self.key
        episode = msg.get("episode") if _is_int(msg.get("episode")) else (key[0] if key else None)
        step = msg.get("step") if _is_int(msg.get("step")) else (key[1] if key else None)
        if self.closing is not None:
            rep.violations.append(Violation(episode, step, "end", f"a {topic} event after the run's "
                                                                   f"{self.closing['event']} event"))
        if found:
            more = f" (and {len(found) - 1} more)" if len(found) > 1 else ""
            rep.violations.append(Violation(episode, step, "schema", f"{topic} {found[0]}{more}"))
            self.broken = True
            return
        msg = T.as_read(topic, msg)  # optional fields left out become None for the rules
        if topic == T.RUN:
            if msg["event"] in CLOSING:
                self.closing = msg
                rep.violations += _end_violations(msg, self.seal)
            return
        if "episode" not in msg or "step" not in msg:
            return
        k = (msg["episode"], msg["step"])
        if k != key:
            if key is not None and k < key:
                rep.violations.append(Violation(k[0], k[1], "records", f"a {topic} event of step {k[1]} "
                                                                       f"after step {key[1]}'s"))
                self.broken = True
                return
            self._flush(last=False)
            self.key, self.group, self.broken = k, [], False
            self.gap, self.gap_next = self.gap_next, False
            self.table_lost, self.table_lost_next = self.table_lost_next, False
        self.group.append((topic, msg))

    def finish(self, complete: bool) -> None:
        rep, closing = self.rep, self.closing
        # a run that did not end (killed: no end event; or stopped by a signal or a fault) may have lost the records
        # its last step writes after its step record (the fall of a give-up's last attempt): they are not asked for
        self._flush(last=True, cut=closing is None and not complete or closing is not None
                    and closing["event"] != "end")
        if rep.steps == 0:  # nothing can be said to hold: the same verdict whatever ended the log so early
            if closing is not None:
                ended = f"the run's {closing['event']}: {closing['detail']}"
            elif complete:
                ended = "the file is closed without an end event"
            else:
                ended = "the file ends before it, with no end event: the run was killed, or the file cut"
            rep.violations.append(Violation(None, None, "records", f"the log holds no step ({ended}): there is "
                                                                   "nothing to check"))
        if closing is not None and closing["event"] == "interrupted":
            whole = closing["steps"] if closing["steps"] is not None else rep.steps
            rep.notes.append(f"the run was interrupted ({closing['detail']}) after {whole} whole steps: checked up "
                             "to there")
        if complete and closing is None:
            rep.violations.append(Violation(None, None, "end", "the file is complete but the run has no end event"))
        elif closing is None:
            rep.notes.append("the log has no end event (the run was killed or is still running): checked as far "
                             "as it goes")

    def _flush(self, last: bool, cut: bool = False) -> None:
        """Audit the gathered step; ``last``: no event follows it; ``cut``: and the run ended inside it, so the
        records that follow its step record may be missing."""
        if self.key is None:
            return
        (episode, step), rep = self.key, self.rep
        ep = self.episodes.setdefault(episode, _EpisodeAudit(self.setup, episode, self.simulated))
        records = [m for t, m in self.group if t == T.STEP]
        if self.broken:
            ep.stop(step, rep)
        elif self.gap:
            ep.resume_after(step, self.group, self.table_lost, rep)
        elif not records:
            if last and (self.closing is None or self.closing["event"] != "end"):
                rep.notes.append(f"episode {episode} step {step} has events but no step record (the run stopped "
                                 "there)")
            else:
                rep.violations.append(Violation(episode, step, "records", "events but no step record"))
                ep.stop(step, rep)
        else:
            if len(records) > 1:
                same = all(r == records[0] for r in records)
                rep.violations.append(Violation(episode, step, "records", f"{len(records)} step records"
                                                f"{', identical' if same else ' that contradict each other'}"))
            rep.violations += ep.step(self.group, rep if cut else None)
        rep.steps += bool(records)


def _unreadable(record: Undecodable, episode: int | None, step: int | None) -> Violation:
    what = f"a {record.topic} record" if record.topic else "a record"
    return Violation(episode, step, "readable", f"{what} cannot be read: {record.reason}")


def _is_int(x) -> bool:
    return isinstance(x, int) and not isinstance(x, bool)


def _end_violations(msg: dict, seal: Seal) -> list[Violation]:
    if msg["steps"] is None or msg["digest"] is None:
        return [Violation(None, None, "end", f"the {msg['event']} event does not say what it closes "
                                             "(steps and digest are null)")]
    if msg["steps"] != seal.steps:
        return [Violation(None, None, "end", f"the {msg['event']} event closes {msg['steps']} step records, "
                                             f"the log holds {seal.steps} before it")]
    if msg["digest"] != seal.digest:
        return [Violation(None, None, "end", f"the step records are not those the {msg['event']} event closes "
                                             f"(digest {seal.digest[:19]}..., the event says {msg['digest'][:19]}...)")]
    return []


class _EpisodeAudit:
    def __init__(self, setup: Setup, episode: int, simulated: bool):
        self.setup, self.episode, self.simulated = setup, episode, simulated
        self.robot, self.L, self.exp = setup.robot, setup.learning, setup.experiment
        self.tables = setup.tables
        self.utilities = UtilityAudit(self.L, INITIAL_STATE)
        self.prev = None  # the previous step record
        self.five = False
        self.v_cmd = None  # the speed the experiment calls for
        self.speed_command = None  # the last /fggrl/speed command
        self.machine = None  # the supervisor's state after its last transition
        self.stopped = None  # the step after which the rules are not audited
        self.gap = False  # the previous step's record could not be read: continuity cannot be judged

    def stop(self, step: int, rep: Report) -> None:
        """A record of ``step`` is unreadable: what follows cannot be judged against it."""
        if self.stopped is None:
            self.stopped = step
            rep.notes.append(f"episode {self.episode}: the rules are not audited from step {step} on, "
                             "where a record is missing or does not fit its schema")

    def resume_after(self, step: int, events: list[tuple[str, dict]], table_lost: bool, rep: Report) -> None:
        """A record of ``step`` could not be read: its rules are not judged, but what the next step
        starts from is taken from the records that remain, so the audit goes on after it (the utility
        table's rebuild only if no update of it can have been lost)."""
        if self.stopped is not None:
            return
        rep.notes.append(f"episode {self.episode} step {step} is not judged: a record of it cannot be read")
        if table_lost and self.utilities is not None:
            self.utilities = None
            rep.notes.append(f"episode {self.episode}: utility-table is not audited from step {step} on, where an "
                             "update of the table may be among the records that cannot be read")
        g = defaultdict(list)
        for topic, msg in events:
            g[topic].append(msg)
        for msg in g.get(T.SPEED, []):
            self.speed_command = msg["v_commanded"]
        for msg in g.get(T.SUPERVISOR, []):
            self.machine = msg["dest"]
        rec = g[T.STEP][0] if g.get(T.STEP) else None
        if self.utilities is not None and rec is not None:
            self.utilities.step(rec, g.get(T.UTILITY, []))  # a lost update shows as a violation later
        if rec is None:
            self.gap = True  # the next step's start cannot be compared with this one's end
        else:
            self.prev, self.gap = rec, False
            if rec["legs"] == "five" and not self.five:
                self.five, self.v_cmd = True, self.exp.epoch_at(rec["step"]).speed

    def step(self, events: list[tuple[str, dict]], cut: Report | None = None) -> list[Violation]:
        """Audit one step from its events, in file order. ``cut``: the log ends inside this step, after its step
        record; what the step writes after that record is judged as far as it goes (a note in ``cut`` says so)."""
        if self.stopped is not None:
            return []
        g = defaultdict(list)
        for topic, msg in events:
            g[topic].append(msg)
        rec = g[T.STEP][0]
        out: list[Violation] = []

        def bad(rule, detail):
            out.append(Violation(self.episode, rec["step"], rule, detail))

        for detail in self._ordered(events, rec):
            bad(*detail)
        state, nxt, v, vc = tuple(rec["state"]), tuple(rec["next"]), rec["v_used"], rec["v_commanded"]
        rule = self.robot.landing_rule
        # continuity and schedule
        expect_state = tuple(self.prev["next"]) if self.prev else INITIAL_STATE
        expect_step = self.prev["step"] + 1 if self.prev else 1
        if self.gap:  # the step before this one is lost: take up from here
            self.gap = False
        else:
            if rec["step"] != expect_step:
                bad("continuity", f"step {rec['step']} follows step {expect_step - 1}")
            if state != expect_state:
                bad("continuity", f"starts at {fmt(state)}, the previous step ended at {fmt(expect_state)}")
        epoch = self.exp.epoch_at(rec["step"])
        if rec["epoch"] != epoch.name:
            bad("schedule", f"epoch {rec['epoch']!r}, the experiment says {epoch.name!r}")
        if self.v_cmd is None or self.prev["epoch"] != epoch.name:
            self.v_cmd = epoch.speed_command(self.v_cmd, self.five)
        first_five = rec["legs"] == "five" and not self.five  # the step of the first fall
        if first_five:
            self.five, self.v_cmd = True, epoch.speed
        if vc != self.v_cmd:
            bad("schedule", f"commanded speed {vc}, the experiment calls for {self.v_cmd}")
        candidates = [c for c in g.get(T.CANDIDATE, []) if c["taken"] and c["attempt"] == max(rec["attempts"], 1)]
        if rec["source"] != "reset":
            if [(c["candidate"], c["origin"]) for c in candidates] != [(list(nxt), rec["source"])]:
                found = ", ".join(f"{c['candidate']} ({c['origin']})" for c in candidates) or "none"
                bad("candidate", f"the step went to {fmt(nxt)} ({rec['source']}); taken at attempt "
                                 f"{max(rec['attempts'], 1)}: {found}")
        # the leg machines
        legs_by_attempt = defaultdict(dict)
        for ev in g.get(T.LEG, []):
            name = leg_move_name(ev["from"], ev["to"], ev["v"], rule)
            if name is None or name != ev["move"]:
                bad("leg-move", f"leg {ev['leg']} {ev['move']} {ev['from']} -> {ev['to']} is not a legal move at v={ev['v']}")
            want_t = touchdown_of(ev["to"], ev["v"], rule) if name == "land" else None
            if ev["touchdown"] != want_t:
                bad("leg-move", f"leg {ev['leg']} touchdown {ev['touchdown']}, expected {want_t}")
            legs_by_attempt[ev["attempt"]][ev["leg"]] = ev
        if rec["source"] != "reset":
            last = legs_by_attempt.get(rec["attempts"], {})
            if sorted(last) != [1, 2, 3, 4, 5, 6]:
                bad("leg-composition", f"attempt {rec['attempts']} has transitions of legs {sorted(last)}")
            for leg, ev in last.items():
                if (ev["from"], ev["to"]) != (state[leg - 1], nxt[leg - 1]) or ev["v"] != v:
                    bad("leg-composition", f"leg {leg} moved {ev['from']} -> {ev['to']} at v={ev['v']}, "
                                           f"the step is {state[leg - 1]} -> {nxt[leg - 1]} at v={v}")
        # six-legged rules
        deficient = epoch.deficient_legs
        margin = state_margin(self.robot, nxt, deficient)
        six_margin = state_margin(self.robot, nxt)
        t = self.tables
        if rec["legs"] == "six":
            cs, cn = encode(state), encode(nxt)
            if not t.speeds[v].good[cs]:
                bad("six-legged-good", f"P(n) {fmt(state)} is not good at v={v}")
            if not (t.ssrn[cn] and t.speeds[v].good[cn]):
                bad("six-legged-good", f"P(n+1) {fmt(nxt)} is not an SSRN neither -1 nor -2 at v={v}")
            want_v = vc if t.speeds[vc].good[cs] else 1
            if v != want_v:
                bad("speed-change", f"walked at v={v}; P(n) {'is' if want_v == vc else 'is not'} good at v={vc}")
            if not deficient and (margin is None or margin < self.robot.theorem1_bound_cm - EPS):
                bad("theorem-1", f"margin {margin} below (P - R)/2 = {self.robot.theorem1_bound_cm}")
            want_r = _eq1(six_margin, v, vc, self.robot, self.L)
            equation, reward_margin = "eq1", six_margin
        else:
            if v != self.L.five_speed:
                bad("five-legged", f"five-legged step at v={v}, the spec says {self.L.five_speed}")
            if rec["attempts"] > self.L.attempts:
                bad("five-legged", f"{rec['attempts']} attempts, the spec allows {self.L.attempts}")
            if rec["source"] == "reset":
                # reading five_legged_start = "from-initial": the first fall gives up at once, its one attempt
                # counting as all of them (section 5's algorithm then starts at [1 1 1 1 1 1])
                at_once = (self.L.readings.five_legged_start == "from-initial" and rec["falls"] == 1
                           and rec["attempts"] == self.L.attempts and first_five)
                if nxt != INITIAL_STATE or (rec["falls"] != rec["attempts"] and not at_once):
                    bad("five-legged", f"a give-up must reset to {fmt(INITIAL_STATE)} after failed attempts")
                want_r, reward_margin = self.L.give_up_reward, None
            else:
                if rec["falls"] != rec["attempts"] - 1:
                    bad("five-legged", f"{rec['falls']} falls in {rec['attempts']} attempts that ended stable")
                want_r = reward_stood_five(margin, self.L, self.robot.min_margin_cm, self.robot.nominal_margin_cm)
                reward_margin = margin
            equation = "eq5"
        if not _same(rec["margin"], margin):
            bad("margin", f"recorded {rec['margin']}, the geometry gives {margin} for {fmt(nxt, deficient=deficient)}")
        if want_r is None:
            bad("reward", f"recorded {rec['reward']:.6g}, but Eq. (1) has no value: {fmt(nxt)} has no support")
        elif abs(rec["reward"] - want_r) > TOL:
            bad("reward", f"recorded {rec['reward']:.6g}, {'Eq. (1)' if rec['legs'] == 'six' else 'Eq. (5)'} "
                          f"gives {want_r:.6g}")
        said = [(e["reward"], e["equation"], e["margin"], e["v_commanded"], e["v_used"]) for e in g.get(T.REWARD, [])]
        if len(said) != 1 or not (_same(said[0][0], rec["reward"]) and said[0][1] == equation
                                  and _same(said[0][2], reward_margin) and said[0][3:] == (vc, v)):
            bad("reward", f"/fggrl/reward says {said or 'nothing'}; the step: reward {rec['reward']:.6g} by "
                          f"{equation} of margin {reward_margin} at v={v} (commanded {vc})")
        # falls
        falls = g.get(T.FALL, [])
        first = [f["attempt"] for f in falls] == list(range(1, len(falls) + 1))  # the later attempts' falls are lost
        if cut is not None and len(falls) < rec["falls"] and first:
            cut.notes.append(f"episode {self.episode} step {rec['step']}: {len(falls)} of its {rec['falls']} falls "
                             "are in the log, which ends after the step record: the others were not written")
        elif len(falls) != rec["falls"]:
            bad("five-legged", f"{len(falls)} falls recorded, the step says {rec['falls']}")
        if self.simulated:
            for f in falls:
                m = state_margin(self.robot, tuple(f["attempted"]), deficient)
                if m is not None and m >= self.robot.stable_floor_cm:
                    bad("fall", f"fell attempting {fmt(f['attempted'], deficient=deficient)}, which is stable ({m} cm)")
            if rec["source"] != "reset" and (margin is None or margin < self.robot.stable_floor_cm):
                bad("fall", f"P(n+1) {fmt(nxt, deficient=deficient)} is unstable but no fall was recorded")
        for detail in self.utilities.step(rec, g.get(T.UTILITY, [])) if self.utilities is not None else ():
            bad("utility-table", detail)
        self.prev = rec
        return out

    def _ordered(self, events, rec):
        """The rules that follow the order of events: speed commands and the supervisor's transitions."""
        for topic, msg in events:
            if topic == T.SPEED:
                if msg["v_previous"] != self.speed_command:
                    yield "speed-command", (f"the speed command {msg['v_commanded']} names {msg['v_previous']} "
                                            f"as the previous one, which was {self.speed_command}")
                self.speed_command = msg["v_commanded"]
            elif topic == T.SUPERVISOR:
                if self.machine is not None and msg["source"] != self.machine:
                    yield "supervisor", (f"transition {msg['trigger']!r} starts in {msg['source']!r}, the machine "
                                         f"was in {self.machine!r}")
                self.machine = msg["dest"]
            elif topic == T.STEP and msg is rec and rec["v_commanded"] != self.speed_command:
                yield "speed-command", (f"commanded speed {rec['v_commanded']}, the last speed command was "
                                        f"{self.speed_command}")


def _eq1(margin, v, vc, robot, L) -> float | None:
    """Eq. (1), written out again here so the check does not share the runtime's code path; a slowed step
    (section 4.3) earns the third line, or under the reading slowdown_reward = "margin" the first two."""
    if v != vc and L.readings.slowdown_reward == "slowdown":
        return L.slowdown_reward
    if margin is None:
        return None
    x = 2 / (1 + math.exp(robot.nominal_margin_cm - margin))
    return x - 1 if margin >= robot.nominal_margin_cm else x - 1.5


def _same(a, b) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return abs(a - b) < TOL
