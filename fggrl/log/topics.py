"""Every topic of an fggrl log, with its JSON Schema and a one-line doc: the single place they are defined.

Each message is one JSON object; every field has exactly one JSON type (what Foxglove's schema parser
reads), every field is required but the optional ones, which a message leaves out when it has no value
(never ``null``), and no other field is allowed. Producers hand the writer ``None`` for an optional value
without one; ``as_logged`` leaves it out (the writer, the live view, replay), ``as_read`` puts ``None``
back for the readers that expect every field (``fggrl check``). States are arrays of six leg-states 0..5, leg 1 first (``[4, 3, 0, 4, 0, 5]``).
The view topics (``VIEW_TOPICS``: /tf_static, /tf, /fggrl/scene, /fggrl/events) carry Foxglove's own message
types instead (fggrl.log.foxglove_schemas), so that Foxglove draws the robot; fggrl.view writes them.
``docs/log-topics.md`` is generated from this module (``python -m fggrl.log.docs docs/log-topics.md``).
"""

from __future__ import annotations

from dataclasses import dataclass

from fggrl.log import foxglove_schemas as fox

STEP = "/fggrl/step"
LEG = "/fggrl/leg"
SUPERVISOR = "/fggrl/supervisor"
CANDIDATE = "/fggrl/candidate"
UTILITY = "/fggrl/utility"
REWARD = "/fggrl/reward"
FALL = "/fggrl/fall"
SPEED = "/fggrl/speed"
PHASE = "/fggrl/phase"
SERIAL = "/fggrl/serial"
PHYSICS = "/fggrl/physics"
RUN = "/fggrl/run"
TF = "/tf"
TF_STATIC = "/tf_static"
SCENE = "/fggrl/scene"
EVENTS = "/fggrl/events"

# --- field types --------------------------------------------------------------------------------


class _Optional(dict):
    """The schema of an optional field: left out of ``required``, and of a message that has no value for it."""


def _optional(schema: dict) -> dict:
    return _Optional(schema)


def _enum(*values: str) -> dict:
    return {"type": "string", "enum": list(values)}


def _int(lo: int | None = None, hi: int | None = None) -> dict:
    s: dict = {"type": "integer"}
    if lo is not None:
        s["minimum"] = lo
    if hi is not None:
        s["maximum"] = hi
    return s


_STATE = {"type": "array", "items": _int(0, 5), "minItems": 6, "maxItems": 6}
_NUMBER = {"type": "number"}
_STRING = {"type": "string"}
_SPEED = _int(1, 4)
_ORIGINS = ("memorized-transition", "memorized-state", "fsg")

_EPISODE = ("episode", _int(0), "episode number")
_STEP = ("step", _int(1), "step number within the episode, 1-based")
_ATTEMPT = ("attempt", _int(1), "attempt number within the step, 1-based (always 1 on six legs)")


@dataclass(frozen=True)
class Topic:
    """One topic: its name, schema title, one-line doc and fields ``(name, JSON Schema, doc)``."""

    name: str
    title: str
    doc: str
    fields: tuple[tuple[str, dict, str], ...]

    @property
    def optional(self) -> tuple[str, ...]:
        """The fields a message leaves out when it has no value for them."""
        return tuple(name for name, s, _ in self.fields if isinstance(s, _Optional))

    @property
    def schema(self) -> dict:
        return {
            "$schema": "https://json-schema.org/draft/2020-12/schema",
            "title": self.title,
            "description": self.doc,
            "type": "object",
            "properties": {name: {**s, "description": doc} for name, s, doc in self.fields},
            "required": [name for name, s, _ in self.fields if not isinstance(s, _Optional)],
            "additionalProperties": False,
        }


TOPICS: tuple[Topic, ...] = (
    Topic(STEP, "fggrl.Step",
          "One step taken: P(n) -> P(n+1), how it was chosen, and the learning table's size after it.", (
        _EPISODE, _STEP,
        ("epoch", _STRING, "epoch name, as in the experiment spec (Table 1: A to E)"),
        ("legs", _enum("six", "five"), "which algorithm chose the step"),
        ("state", _STATE, "P(n), the state before the step"),
        ("next", _STATE, "P(n+1), the state after the step"),
        ("v_commanded", _SPEED, "commanded speed, units per iteration"),
        ("v_used", _SPEED, "speed the step was taken at (1 while slowing down)"),
        ("source", _enum(*_ORIGINS, "reset"), "where P(n+1) came from"),
        ("margin", _optional(_NUMBER), "quasi-static stability margin of P(n+1) in cm; absent if it has none"),
        ("reward", _NUMBER, "reinforcement given for the step (Eq. 1 or Eq. 5)"),
        ("attempts", _int(0), "attempts made at this step (1 on six legs)"),
        ("falls", _int(0), "falls during the step"),
        ("memorized_states", _int(0), "memorized states after the step"),
        ("memorized_transitions", _int(0), "memorized transitions after the step"),
    )),
    Topic(LEG, "fggrl.Leg", "One leg's transition in one iteration (the leg machine).", (
        _EPISODE, _STEP, _ATTEMPT,
        ("leg", _int(1, 6), "leg number, 1 rear-left clockwise to 6 rear-right"),
        ("move", _enum("support", "lift", "stay", "land"), "the move's name (docs/design.md section 1)"),
        ("from", _int(0, 5), "leg-state before the iteration"),
        ("to", _int(0, 5), "leg-state after the iteration"),
        ("v", _SPEED, "speed of the iteration"),
        ("touchdown", _optional(_int(1, 5)), "touchdown position t of a landing leg; absent otherwise"),
    )),
    Topic(SUPERVISOR, "fggrl.Supervisor", "One transition of the robot-level supervisor machine.", (
        _EPISODE, _STEP, _ATTEMPT,
        ("trigger", _STRING, "the machine trigger that fired"),
        ("source", _STRING, "supervisor state before"),
        ("dest", _STRING, "supervisor state after"),
    )),
    Topic(CANDIDATE, "fggrl.Candidate", "One candidate next state, generated or recalled, and whether it was taken.", (
        _EPISODE, _STEP, _ATTEMPT,
        ("candidate", _optional(_STATE), "the candidate state; absent when none was drawn"),
        ("origin", _enum(*_ORIGINS), "how the candidate was found"),
        ("taken", {"type": "boolean"}, "whether the robot moved to it"),
        ("reason", _STRING, "why it was taken or not"),
        ("fsg_cycles", _optional(_int(0)), "free state generation cycles it took; absent if not generated"),
        ("weight", _optional(_NUMBER), "its selection weight; absent if not drawn by weight"),
    )),
    Topic(UTILITY, "fggrl.Utility", "One update of the utility table (section 4.1, docs/design.md section 4).", (
        _EPISODE, _STEP,
        ("kind", _enum("evaporate", "initialise", "reward", "remove-transition", "remove-state", "clear-history"),
         "which update"),
        ("from", _optional(_STATE), "source state P of the transition or state; absent if the update is global"),
        ("to", _optional(_STATE), "target state Q of the transition; absent if none"),
        ("before", _optional(_NUMBER), "utility (or, for remove-state, utility sum) before"),
        ("after", _optional(_NUMBER), "utility after"),
        ("factor", _optional(_NUMBER), "evaporation factor"),
        ("reward", _optional(_NUMBER), "reward distributed"),
        ("weight", _optional(_NUMBER), "Eq. (3) weight of this transition's share"),
        ("reason", _optional(_STRING), "why, for removals (e.g. fall, below-min-transition)"),
    )),
    Topic(REWARD, "fggrl.Reward", "The reinforcement of one step.", (
        _EPISODE, _STEP,
        ("reward", _NUMBER, "the reinforcement"),
        ("equation", _enum("eq1", "eq5"), "Eq. (1) six legs, Eq. (5) five legs"),
        ("margin", _optional(_NUMBER), "stability margin it was computed from, cm"),
        ("v_commanded", _SPEED, "commanded speed"),
        ("v_used", _SPEED, "speed used"),
    )),
    Topic(FALL, "fggrl.Fall", "The robot fell attempting a transition.", (
        _EPISODE, _STEP, _ATTEMPT,
        ("state", _STATE, "P, the state the attempt started from"),
        ("attempted", _STATE, "the state the robot tried to reach"),
        ("margin", _optional(_NUMBER), "margin of the attempted state in cm; absent if it has no support"),
        ("stood_up_at", _optional(_STATE), "state the robot stood up at; absent if it was reinitialised"),
    )),
    Topic(SPEED, "fggrl.Speed", "A speed command.", (
        _EPISODE, _STEP,
        ("v_commanded", _SPEED, "the new commanded speed"),
        ("v_previous", _optional(_SPEED), "the previous commanded speed; absent at the first command"),
        ("reason", _STRING, "why (epoch table, user, leg failure...)"),
    )),
    Topic(PHASE, "fggrl.Phase", "One phase of an iteration (touchdown, lift, retract) and its margin.", (
        _EPISODE, _STEP, _ATTEMPT,
        ("phase", _enum("touchdown", "lift", "retract"), "the phase just completed"),
        ("legs", _STATE, "leg-states at the end of the phase"),
        ("margin", _optional(_NUMBER), "stability margin at the end of the phase, cm; absent if unsupported"),
    )),
    Topic(SERIAL, "fggrl.Serial", "Bytes exchanged with a serial device; data is latin-1 text (see serial_text).", (
        ("time_ns", _int(0), "time of the exchange, ns since the Unix epoch"),
        ("direction", _enum("tx", "rx"), "tx sent to the device, rx received from it"),
        ("data", _STRING, "the bytes, each as the character of the same code (latin-1); JSON escapes control bytes"),
    )),
    Topic(PHYSICS, "fggrl.Physics", "The physics robot (MuJoCo) after one phase of an iteration: body pose, feet down.", (
        _STEP, _ATTEMPT,
        ("phase", _enum("touchdown", "lift", "retract"), "the phase just completed (retract: after the settle time)"),
        ("time_s", _NUMBER, "simulated time since the robot last stood up, s"),
        ("position_cm", {"type": "array", "items": _NUMBER, "minItems": 3, "maxItems": 3},
         "body origin in the world, cm (floor z = 0)"),
        ("tilt_deg", _NUMBER, "angle between the body's z axis and the vertical, degrees"),
        ("feet_down", {"type": "array", "items": _int(1, 6), "maxItems": 6}, "legs whose foot touches the floor"),
        ("body_down", {"type": "boolean"}, "the body (its switches) touches the floor"),
        ("fell", {"type": "boolean"}, "body down, or tilted past the spec's limit"),
    )),
    Topic(RUN, "fggrl.Run", "The run's start and end.", (
        ("event", _enum("start", "end", "interrupted", "fault"), "start; normal end; Ctrl-C or signal; error"),
        ("detail", _STRING, "free text: the command, the exit reason or the error"),
        ("steps", _optional(_int(0)), "on an end, interrupted or fault event: the /fggrl/step records before it; "
                                      "absent on start"),
        ("digest", _optional(_STRING), "with steps: SHA-256 of those records' compact JSON texts, each followed "
                                       "by a newline, as `sha256:<hex>` (fggrl.log.seal); absent on start"),
    )),
)



@dataclass(frozen=True)
class ViewTopic:
    """A topic on one of Foxglove's message types; ``contents`` says what fggrl puts in it."""

    name: str
    schema: dict
    doc: str
    contents: tuple[str, ...]

    @property
    def title(self) -> str:
        return self.schema["title"]


VIEW_TOPICS: tuple[ViewTopic, ...] = (
    ViewTopic(TF_STATIC, fox.FRAME_TRANSFORMS, "The robot's fixed frames, once, before anything else is drawn (a "
              "viewer that seeks keeps the last message of each topic before the new time: this one).", (
        "`body` -> `legN_hip` (N = 1..6): where leg N is mounted on the body, turned to the mount's heading",
    )),
    ViewTopic(TF, fox.FRAME_TRANSFORMS, "The robot's moving frames after each phase of each iteration (section 5.1: "
              "touchdown, lift, retract), from the hardware spec's kinematics, in metres; axes x forward, y left, "
              "z up (REP 103).", (
        "`world` -> `body`: the body over the ground (z = standing height), moved forward (+x) v units by each "
        "retraction; lowered and tilted about x after a fall",
        "`legN_hip` -> `legN_coxa` (N = 1..6): turned by the coxa angle; `legN_coxa` -> `legN_femur` -> "
        "`legN_tibia` -> `legN_foot`: the femur and tibia pitch, the foot",
        "every message holds every moving frame: first as the previous message left them, stamped 1 ns before the "
        "message's first phase (so a viewer that interpolates holds the robot still between steps), then the "
        "frames each phase changed, stamped with the phase's time",
        "a simulated run sends one message per step, logged with the step's /fggrl/step record, holding every "
        "phase of every attempt of the step; a robot in real time one per phase",
    )),
    ViewTopic(SCENE, fox.SCENE_UPDATE, "What the 3D panel draws, in metres: for a simulated run once per step, "
              "with its /fggrl/step record (the robot as the step leaves it); for a robot in real time after each "
              "phase and each fall. Every message draws the whole robot.", (
        "entity `body` (frame `body`): the body, a plate joining the hips",
        "entity `legs` (frame `body`): the legs as lines from hip to foot (green supporting, blue lifted, grey "
        "deficient), a ball at each foot, each leg's number above its hip, and the support polygon on the "
        "ground through the supporting feet",
        "entity `margin` (frame `body`): the centre of gravity (a ball) and the margin as text, green when stable "
        "and red below the minimum margin or after a fall",
        "entity `fall-K` (frame `world`), the K-th fall: a red square on the ground where the body fell",
    )),
    ViewTopic(EVENTS, fox.LOG, "One line per supervisor event worth reading, for Foxglove's Log panel.", (
        "`name` says which event: `epoch`, `speed`, `slowdown` (its start and end), `fall`, `retry`, `give-up`, "
        "`reset`, `cycle` (a learned five-legged cycle, when the steps first settle into it)",
        "`level`: INFO (2), or WARNING (3) for falls, give-ups and resets",
    )),
)

BY_NAME: dict[str, Topic] = {t.name: t for t in TOPICS}
SCHEMAS: dict[str, dict] = {t.name: t.schema for t in TOPICS} | {t.name: t.schema for t in VIEW_TOPICS}
VIEW: tuple[str, ...] = tuple(t.name for t in VIEW_TOPICS)

# Keys of the "fggrl" metadata record. The writer fills fggrl_version and log_format when the caller does not.
# Format 2 (since issue 18): one JSON type per field, optional values left out instead of null,
# message indexes in every chunk, the scene on REP 103 axes with /tf_static. Format 1: the logs before.
LOG_FORMAT = "2"
OLD_FORMATS = {"1": "fields typed `[T, \"null\"]` with `null` for no value, no message indexes, the scene on "
                    "x-lateral, y-forward axes with only the transforms that changed"}
METADATA_KEYS: dict[str, str] = {
    "fggrl_version": "version of the fggrl package that wrote the log",
    "log_format": "version of this topic list (currently " + LOG_FORMAT + ")",
    "upgraded_from": "only in a log rewritten by `fggrl log upgrade`: the format and fggrl version of the original, "
                     "as `format 1, fggrl 0.1.0`",
    "seed": "the run's random seed",
    "command": "the command line of the run",
    "backend": "the robot backend (sim, serial or mujoco)",
    "clock": "what log times mean: `wall` (ns since the Unix epoch: a robot driven in real time) or `logical` "
             "(a simulated run: step * 1 s + the event's number within the step, in ns)",
    "spec.<name>": "TOML text of each spec the run used (e.g. spec.robot, spec.learning, spec.experiment)",
    "spec.machine.<name>": "TOML text of each state machine definition (e.g. spec.machine.leg)",
}


OPTIONAL: dict[str, tuple[str, ...]] = {t.name: t.optional for t in TOPICS if t.optional}


def as_logged(topic: str, message: dict) -> dict:
    """``message`` as a log holds it: each optional field whose value is None left out."""
    fields = OPTIONAL.get(topic)
    if fields is None:
        return message
    get = message.get
    for k in fields:
        if k in message and get(k) is None:
            return {k: v for k, v in message.items() if v is not None or k not in fields}
    return message


def as_read(topic: str, message: dict) -> dict:
    """``message`` as read from a log, with each optional field it leaves out set to None."""
    fields = OPTIONAL.get(topic)
    if fields is None or all(k in message for k in fields):
        return message
    return {**message, **{k: None for k in fields if k not in message}}


def serial_text(data: bytes) -> str:
    """The ``data`` field of a /fggrl/serial message: lossless, readable for ASCII protocols."""
    return bytes(data).decode("latin-1")


def serial_bytes(text: str) -> bytes:
    """The bytes of a /fggrl/serial ``data`` field."""
    return text.encode("latin-1")
