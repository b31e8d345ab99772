"""The learning spec (specs/learning.toml): every constant of FGGRL and every reading of the paper."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from enum import StrEnum
from pathlib import Path

from fggrl.errors import SpecError
from fggrl.specs.paths import spec_path
from fggrl.specs.schema import Field, ListOf, load

PROB = dict(minimum=0.0, maximum=1.0)
# Free state generation ends with probability 1 from every good state when it can draw every successor:
# each Step 2 lift probability strictly inside (0, 1) (a supporting leg may lift or stay) and a positive
# Step 3 restore probability (Step 3 restores at most six legs, each pass one with probability >= r).
# A good state has a good successor (section 3.2), so each cycle reaches one with a probability bounded
# away from 0 and the number of cycles is geometric. The floor keeps that bound usable: at 0.1 the
# slowest good state needs about 10^3 cycles on average, at 0.01 about 10^6 (a livelock); a zero lift
# probability at leg-state 5 never ends from some good states.
FSG_FLOOR = 0.1
MAGNITUDE = dict(minimum=-1e6, maximum=1e6)  # far beyond the paper's values (|x| <= 1.5), the utilities overflow
MAX_HISTORY = 1000  # Eq. (3): every step rewards each transition of the history; the paper shares among 5
MAX_ATTEMPTS = 100  # section 5: each attempt is a fall and a stand-up; the paper makes 3


# --- readings: where the paper's text can be read more than one way (docs/design.md section 4) ------
# Each reading is a closed set, checked once when the spec is loaded; code compares members, never strings.

class Evaporation(StrEnum):  # section 4.1: which utilities evaporate each iteration
    ALL = "all"
    ALL_BUT_TAKEN = "all-but-taken"
    ALL_BUT_REWARDED = "all-but-rewarded"
    NONE = "none"


class Order(StrEnum):  # before or after this iteration's reward distribution
    BEFORE_REWARD = "before-reward"
    AFTER_REWARD = "after-reward"


class Eq3Weight(StrEnum):  # Eq. (3): the weight of the transition i steps back
    NEWEST_FULL = "gamma^(n-i)"
    AS_PRINTED = "gamma^(i-n)"
    ONE = "one"


class NegativeRewardScale(StrEnum):  # Eq. (3): a negative reward scaled by (1-u) as printed, by u, or not
    ONE_MINUS_U = "1-u"
    U = "u"
    NONE = "none"


class PU(StrEnum):  # Eq. (4): the probability of realising one of P's memorized transitions
    MEAN = "mean"
    SUM_CAPPED = "sum-capped"
    MAX = "max"


class Draw(StrEnum):  # section 4.2: a memorized transition or state drawn by utility, or the best
    PROPORTIONAL = "proportional"
    GREEDY = "greedy"


class MemorizedStates(StrEnum):  # sections 4.2 and 5 Step 1.ii: which states count as memorized
    TABLE_KEYS = "table-keys"
    TRANSITION_TARGETS = "transition-targets"


class StateWeight(StrEnum):  # a memorized state's weight: the sum of its outgoing or incoming utilities
    OUTGOING = "outgoing"
    INCOMING = "incoming"


class FiveLeggedStart(StrEnum):  # section 6, epoch E: the first fall starts the five-legged algorithm
    FROM_P = "from-P"
    FROM_INITIAL = "from-initial"


class HistoryAtReset(StrEnum):  # section 5 Step 6: the history of transitions at a reset
    CLEAR = "clear"
    KEEP = "keep"


class SuccessMargin(StrEnum):  # section 6, epochs A and C: each of the last steps above 6 cm, or their mean
    EVERY = "every"
    MEAN = "mean"


class FiveLeggedSuccess(StrEnum):  # section 6, epoch E: what makes a last step a success
    FIRST_ATTEMPT = "first-attempt"
    NO_FALL = "no-fall"
    NO_RESET = "no-reset"


class FsgRestore(StrEnum):  # section 3.2, Step 3: which lifted legs a pass may put back
    EVERY_LIFTED = "every-lifted"  # every leg Step 2 lifted ("the legs with leg-state zero")
    VIOLATING = "violating"  # only a lifted leg with a lifted neighbour (those that break the rule)


class SlowdownReward(StrEnum):  # section 4.3 and Eq. (1)'s third line: the reward of a slowed step
    SLOWDOWN = "slowdown"  # -1.5 (reward.slowdown), v_unit != v_commanded
    MARGIN = "margin"  # Eq. (1)'s first two lines, from the margin, as an ordinary step


class SlowdownSelection(StrEnum):  # section 4.3: how a slowed step at v = 1 picks its next state
    FSG = "fsg"  # free state generation only ("generation according to the speed of 1 unit per iteration")
    TABLE = "table"  # section 4.2's selection at v = 1, the table included


class SuccessBound(StrEnum):  # section 6: "larger than 6 cm"
    STRICT = "strict"  # margin > 6
    INCLUSIVE = "inclusive"  # margin >= 6


class JudgedSteps(StrEnum):  # section 6: which steps are "the last ten steps" of an epoch
    LAST_TEN = "last-ten"  # the epoch's last ten steps, as numbered (Table 1)
    LAST_TEN_WALKED = "last-ten-walked"  # the last ten steps walked at the commanded speed (resets and slowed
                                         # steps not counted)


class FiveLeggedReward(StrEnum):  # the reward of a five-legged step the robot stood
    EQ5 = "eq5"  # Eq. (5): 1, whatever the margin (section 5)
    BLENDED = "blended"  # section 8's future work: Eq. (5) blended with the model's margin (fggrl.learning)



@dataclass(frozen=True)
class FsgParams:
    """Free state generation's probabilities (section 3.2)."""

    lift_probability: tuple[float, ...]  # Step 2, for leg-states 1..5 (0.2 .. 0.6)
    restore_probability: float  # Step 3 (0.5)

@dataclass(frozen=True)
class Readings:
    """One choice per ambiguous passage. The defaults, stated here and only here, are each the text's literal
    value or one of the readings its sentence allows, but for ``eq3_weight``, which reads Eq. (3)'s printed
    exponent as a misprint (a departure, fggrl.specs.grades; docs/design.md section 4); `specs/learning.toml`
    repeats them for the reader."""

    evaporation: Evaporation = Evaporation.ALL
    evaporation_order: Order = Order.BEFORE_REWARD
    eq3_weight: Eq3Weight = Eq3Weight.NEWEST_FULL
    negative_reward_scale: NegativeRewardScale = NegativeRewardScale.ONE_MINUS_U
    new_transition_init: Order = Order.BEFORE_REWARD
    p_u: PU = PU.MEAN
    draw: Draw = Draw.PROPORTIONAL
    memorized_states_six: MemorizedStates = MemorizedStates.TABLE_KEYS  # section 4.2
    memorized_states_five: MemorizedStates = MemorizedStates.TABLE_KEYS  # section 5, Step 1.ii
    memorized_state_weight_six: StateWeight = StateWeight.OUTGOING  # section 4.2
    memorized_state_weight_five: StateWeight = StateWeight.OUTGOING  # section 5, Step 1.ii
    own_transitions_six: bool = False  # P's own transitions' targets are memorized-state candidates (4.2)
    own_transitions_five: bool = True  # ... on five legs: "might or might not have been memorized" (5, 1.ii)
    five_legged_start: FiveLeggedStart = FiveLeggedStart.FROM_P
    fall_distributes_reward: bool = False  # a fall also distributes the give-up reward over the history
    history_at_reset: HistoryAtReset = HistoryAtReset.CLEAR
    success_margin: SuccessMargin = SuccessMargin.EVERY
    five_legged_success: FiveLeggedSuccess = FiveLeggedSuccess.FIRST_ATTEMPT
    five_legged_reward: FiveLeggedReward = FiveLeggedReward.EQ5
    # the model's and the supervisor's readings (sections 3.2, 4.3 and 6; fggrl.specs.grades)
    fsg_restore: FsgRestore = FsgRestore.EVERY_LIFTED  # section 3.2, Step 3
    slowdown_reward: SlowdownReward = SlowdownReward.SLOWDOWN  # section 4.3, Eq. (1)
    slowdown_selection: SlowdownSelection = SlowdownSelection.FSG  # section 4.3
    success_bound: SuccessBound = SuccessBound.STRICT  # section 6, epochs A and C
    judged_steps: JudgedSteps = JudgedSteps.LAST_TEN  # section 6

    def memorized_states(self, five: bool) -> MemorizedStates:
        return self.memorized_states_five if five else self.memorized_states_six

    def memorized_state_weight(self, five: bool) -> StateWeight:
        return self.memorized_state_weight_five if five else self.memorized_state_weight_six


READING_TYPES: dict[str, type] = {f.name: f.type for f in fields(Readings)}
for _name, _t in READING_TYPES.items():  # the annotations are strings under `from __future__`
    READING_TYPES[_name] = bool if _t == "bool" else globals()[_t]
# A key that sets a six- and a five-legged reading at once; the per-mode key, when given, wins.
READING_SHORTHANDS = {
    "memorized_states": ("memorized_states_six", "memorized_states_five"),
    "memorized_state_weight": ("memorized_state_weight_six", "memorized_state_weight_five"),
}
DEFAULT_READINGS = Readings()


def _reading_field(name: str, kind: type) -> Field:
    if kind is bool:
        return Field(bool, required=False, default=None)
    return Field(str, required=False, default=None, choices=tuple(m.value for m in kind))


READINGS_SCHEMA = {name: _reading_field(name, kind) for name, kind in READING_TYPES.items()}
READINGS_SCHEMA.update({short: _reading_field(short, READING_TYPES[split[0]])
                        for short, split in READING_SHORTHANDS.items()})


def readings_from_dict(raw: dict) -> Readings:
    """The readings of a validated `[readings]` table: shorthands expanded, defaults filled in."""
    values = {}
    for name, kind in READING_TYPES.items():
        value = raw.get(name)
        if value is None:
            short = next((s for s, split in READING_SHORTHANDS.items() if name in split), None)
            value = raw.get(short) if short else None
        if value is not None:
            values[name] = value if kind is bool else kind(value)
    return Readings(**values)


# --- the spec ------------------------------------------------------------------------------------

LEARNING_SCHEMA = {
    "fsg": Field({
        "lift_probability": Field(ListOf(float, min_len=5, max_len=5)),
        "restore_probability": Field(float, **PROB),
    }),
    "utilities": Field({
        "initial": Field(float, **PROB),
        "evaporation": Field(float, **PROB),
        "min_transition": Field(float, minimum=0.0, maximum=MAGNITUDE["maximum"]),
        "min_state_sum": Field(float, minimum=0.0, maximum=MAGNITUDE["maximum"]),
        "learning_rate": Field(float, minimum=0.0, maximum=1.0),
        "history": Field(int, minimum=1, maximum=MAX_HISTORY, why="each step rewards every transition of the history"),
        # utilities live in [0, 1] (section 4.1): Eq. (4) reads their mean as a probability
        "min_utility": Field(float, required=False, default=0.0, **PROB),
        "max_utility": Field(float, required=False, default=1.0, **PROB),
    }),
    "reward": Field({
        "slowdown": Field(float, **MAGNITUDE),
        "stable_step": Field(float, **MAGNITUDE),
        "give_up": Field(float, **MAGNITUDE),
        "blend_weight": Field(float, required=False, default=0.5, **PROB),
    }),
    "selection": Field({
        "memorized_state_probability": Field(float, **PROB),
        "five_legged_memorized_state_probability": Field(float, **PROB),
    }),
    "five_legged": Field({
        "attempts": Field(int, minimum=1, maximum=MAX_ATTEMPTS, why="each attempt is a fall and a stand-up"),
        "speed": Field(int, minimum=1, maximum=4),
    }),
    "readings": Field(READINGS_SCHEMA),
}


@dataclass(frozen=True)
class Learning:
    """Every learning constant, flattened for the hot paths."""

    fsg: FsgParams
    initial: float
    evaporation: float
    min_transition: float
    min_state_sum: float
    learning_rate: float
    history: int
    min_utility: float
    max_utility: float
    slowdown_reward: float
    stable_reward: float
    give_up_reward: float
    blend_weight: float  # section 8, reading five_legged_reward = "blended": the model margin's share
    memorized_state_probability: float
    five_memorized_state_probability: float
    attempts: int
    five_speed: int
    readings: Readings = DEFAULT_READINGS
    source: str = field(default="", compare=False)


def check_consistency(data: dict, path: Path) -> None:
    for i, p in enumerate(data["fsg"]["lift_probability"]):
        if not FSG_FLOOR <= p <= 1.0 - FSG_FLOOR:
            raise SpecError(path, f"fsg.lift_probability[{i}]",
                            f"free state generation needs every lift probability in [{FSG_FLOOR}, {1 - FSG_FLOOR}] "
                            f"to end in bounded time, got {p}")
    r = data["fsg"]["restore_probability"]
    if r < FSG_FLOOR:
        raise SpecError(path, "fsg.restore_probability",
                        f"free state generation needs a restore probability >= {FSG_FLOOR} to end in bounded time, "
                        f"got {r}")
    u = data["utilities"]
    if u["min_utility"] >= u["max_utility"]:
        raise SpecError(path, "utilities.min_utility", "must be below utilities.max_utility")
    g, n = u["learning_rate"], u["history"]
    if g <= 0.0:
        raise SpecError(path, "utilities.learning_rate", f"gamma of Eq. (3) must be above 0, got {g}")
    if (n - 1) * -math.log(g) > math.log(1e300):
        raise SpecError(path, "utilities.history", f"gamma^-(history-1) of Eq. (3) overflows with gamma = {g}: "
                                                   f"at most {1 + int(math.log(1e300) / -math.log(g))} transitions")


def learning_from_dict(data: dict, source: str = "") -> Learning:
    u, r, s, f, rd = data["utilities"], data["reward"], data["selection"], data["five_legged"], data["readings"]
    return Learning(
        fsg=FsgParams(tuple(data["fsg"]["lift_probability"]), data["fsg"]["restore_probability"]),
        initial=u["initial"], evaporation=u["evaporation"], min_transition=u["min_transition"],
        min_state_sum=u["min_state_sum"], learning_rate=u["learning_rate"], history=u["history"],
        min_utility=u["min_utility"], max_utility=u["max_utility"],
        slowdown_reward=r["slowdown"], stable_reward=r["stable_step"], give_up_reward=r["give_up"],
        blend_weight=r["blend_weight"],
        memorized_state_probability=s["memorized_state_probability"],
        five_memorized_state_probability=s["five_legged_memorized_state_probability"],
        attempts=f["attempts"], five_speed=f["speed"],
        readings=readings_from_dict(rd), source=source)


def load_learning(path: Path | str | None = None) -> Learning:
    path = spec_path(path, "learning.toml")
    return learning_from_dict(load(path, LEARNING_SCHEMA, check_consistency), str(path))
