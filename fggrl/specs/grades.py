"""Every value of every reading, and of every constant a search may list, graded against the paper's text.

A grade is one of

- ``literal``: what the text says, where it says one thing;
- ``reading``: one of several honest readings of a sentence that allows more than one;
- ``departure``: it contradicts an explicit sentence, equation or number.

Each grade quotes the sentence it rests on, with its section; ``note`` says why, and where the grade is
uncertain. This registry is the project's reading of the paper (``fggrl readings`` prints it, the
table of docs/reproduction.md is generated from it); a reading added to ``fggrl.specs.learning``
without a grade for each of its values fails when this module is loaded, naming the reading.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

from fggrl.specs import learning as L


class Grade(StrEnum):
    LITERAL = "literal"
    READING = "reading"
    DEPARTURE = "departure"


@dataclass(frozen=True)
class Graded:
    grade: Grade
    section: str
    quote: str
    note: str = ""

    @property
    def unsure(self) -> bool:
        """The grade's note says a reviewer might grade it otherwise."""
        return "Unsure:" in self.note


def _g(grade: Grade, section: str, quote: str, note: str = "") -> Graded:
    return Graded(grade, section, quote, note)


LIT, RD, DEP = Grade.LITERAL, Grade.READING, Grade.DEPARTURE

EVAP = "After every iteration, all the utilities in the lookup table are discounted with a factor of 0.9."
EVAP_WHY = "In this way, non-used utilities and states are eliminated in time."
ITEMS = ("After every iteration the utilities of memorized transitions ... are updated. In the following the "
         "items of updating are explained.")
EQ3 = "u := u + gamma^(i-n) r (1 - u), i = n - 4, n - 3, ..., n."
EQ4 = "p_u = sum_{j=1}^{k} u_j / k."
DRAW = ("If one of the memorized transitions is to be realized, a random selection is performed with a "
        "distribution proportional to the utilities of the transitions.")
MEMORIZED_6 = ("Second, one of the memorized states can directly be used as the next state, although it does "
               "not exist within the transitions experienced from the current state P(n).")
MEMORIZED_5 = "Step 1.ii: Check if there is any memorized state that is possible to make a transition."
WEIGHT_6 = ("one of them is selected randomly with a distribution proportional to the sum of the transition "
            "utilities of the candidates.")
WEIGHT_5 = ("the selection will be performed randomly according to a distribution proportional to the sum of "
            "the transition utilities of the memorized next state candidates.")
OWN_5 = ("If there is any memorized state possible to make a transition, it will be realized. Such candidates "
         "might or might not have been memorized as a possible transition from P(n).")
START = ("Current state at iteration n: P(n). This is equalized to the initialization state at the beginning of "
         "learning.")
FALL = "Step 3: Transition is unstable. The robot falls down. Make the robot stand at the state P(n)."
EQ5 = "r_sw = -1.5, if P(n+1) is statistically unstable."
RESET = ("Step 6: ... Assign P(n+1) to the initialization state, update the lookup table according to the "
         "reinforcement signal with value -1.5, assign P(n+1) := P_i.")
SUCCESS_AC = ("If the robot achieves a walk with continuous stability margin larger than 6 cm in the last ten "
              "steps of the epochs A and C it is considered to be successful")
SUCCESS_E = "If the robot can achieve a continuous stable walk with five legs in the last ten steps"
SIX_PROB = ("In case of existence of such a transition to a memorized state, the two possibilities of new "
            "transition generation are performed with equal probabilities of 0.5.")
FIVE_PROB = ("For the case of five-legged walking, the probability of using an existing state for transition "
             "generation is made 1, rather than 0.5.")

# reading name (a field of fggrl.specs.learning.Readings) -> value -> grade
READING_GRADES: dict[str, dict[object, Graded]] = {
    "evaporation": {
        L.Evaporation.ALL: _g(LIT, "4.1", EVAP),
        L.Evaporation.ALL_BUT_TAKEN: _g(DEP, "4.1", EVAP, "spares the transition just taken, against 'all the "
                                        f"utilities'; the next sentence ('{EVAP_WHY}') gives it a motive"),
        L.Evaporation.ALL_BUT_REWARDED: _g(DEP, "4.1", EVAP, "spares the five transitions rewarded this iteration, "
                                           f"against 'all the utilities'; motive: '{EVAP_WHY}'"),
        L.Evaporation.NONE: _g(DEP, "4.1", EVAP, "no discount at all"),
    },
    "evaporation_order": {
        L.Order.BEFORE_REWARD: _g(RD, "4.1", ITEMS, "the text lists evaporation before reward distribution but "
                                  "states no order between the items"),
        L.Order.AFTER_REWARD: _g(RD, "4.1", ITEMS, "'after every iteration' can put the discount after this "
                                 "iteration's reward; no order is stated"),
    },
    "eq3_weight": {
        L.Eq3Weight.AS_PRINTED: _g(LIT, "4.1, Eq. (3)", EQ3, "as printed, i - n <= 0: the oldest of the five "
                                   "transitions gets 0.8^-4 = 2.44 times the reward, the newest 1"),
        L.Eq3Weight.NEWEST_FULL: _g(DEP, "4.1, Eq. (3)", EQ3, "the project's default: gamma^(n-i) gives the newest "
                                    "transition the whole reward and discounts the older ones, as a learning rate "
                                    "of 0.8 suggests; it reads the printed exponent as a misprint, so it contradicts "
                                    "Eq. (3) as printed. Unsure: a reviewer may call it a reading of a misprint"),
        L.Eq3Weight.ONE: _g(DEP, "4.1, Eq. (3)", EQ3, "drops gamma, which Eq. (3) and 'The learning rate ... "
                            "is taken to be 0.8' state"),
    },
    "negative_reward_scale": {
        L.NegativeRewardScale.ONE_MINUS_U: _g(LIT, "4.1, Eq. (3)", EQ3, "every reward, negative too, is scaled by "
                                              "(1 - u)"),
        L.NegativeRewardScale.U: _g(DEP, "4.1, Eq. (3)", EQ3, "scales a negative reward by u, against the printed "
                                    "(1 - u)"),
        L.NegativeRewardScale.NONE: _g(DEP, "4.1, Eq. (3)", EQ3, "adds a negative reward unscaled, against the "
                                       "printed (1 - u)"),
    },
    "new_transition_init": {
        L.Order.BEFORE_REWARD: _g(RD, "4.1, Eq. (2)", "If the transition is experienced the first time it is "
                                  "assigned the utility of 0.5.", "the 0.5 is set, then this iteration's reward "
                                  "updates it; no order is stated"),
        L.Order.AFTER_REWARD: _g(RD, "4.1, Eq. (2)", "If the transition is experienced the first time it is "
                                 "assigned the utility of 0.5.", "this iteration's reward first, then the 0.5; no "
                                 "order is stated"),
    },
    "p_u": {
        L.PU.MEAN: _g(LIT, "4.2, Eq. (4)", EQ4),
        L.PU.SUM_CAPPED: _g(DEP, "4.2, Eq. (4)", EQ4, "the sum of P's utilities capped at 1, without Eq. (4)'s "
                            "division by k"),
        L.PU.MAX: _g(DEP, "4.2, Eq. (4)", EQ4, "the largest utility of P's transitions instead of their mean"),
    },
    "draw": {
        L.Draw.PROPORTIONAL: _g(LIT, "4.2", DRAW),
        L.Draw.GREEDY: _g(DEP, "4.2", DRAW, "the best transition or state, against 'a random selection ... "
                          "proportional to the utilities'"),
    },
    "memorized_states_six": {
        L.MemorizedStates.TABLE_KEYS: _g(RD, "4.1-4.2", MEMORIZED_6, "the states of the lookup table, as 'Memorized "
                                         "state elimination' removes a state by its outgoing utilities"),
        L.MemorizedStates.TRANSITION_TARGETS: _g(RD, "4.1-4.2", MEMORIZED_6, "'The visited states ... are recorded': "
                                                 "a state some memorized transition leads to is a visited one"),
    },
    "memorized_states_five": {
        L.MemorizedStates.TABLE_KEYS: _g(RD, "5, Step 1.ii", MEMORIZED_5, "as on six legs: the lookup table's states"),
        L.MemorizedStates.TRANSITION_TARGETS: _g(RD, "5, Step 1.ii", MEMORIZED_5, "as on six legs: the states "
                                                 "memorized transitions lead to"),
    },
    "memorized_state_weight_six": {
        L.StateWeight.OUTGOING: _g(RD, "4.2", WEIGHT_6, "a candidate's transitions read as those from it, as in "
                                   "'the sum of the utilities of all experienced transitions from a state' (4.1)"),
        L.StateWeight.INCOMING: _g(RD, "4.2", WEIGHT_6, "the utilities of the transitions into the candidate"),
    },
    "memorized_state_weight_five": {
        L.StateWeight.OUTGOING: _g(RD, "5, Step 1.ii", WEIGHT_5, "as on six legs: the candidate's own transitions"),
        L.StateWeight.INCOMING: _g(RD, "5, Step 1.ii", WEIGHT_5, "as on six legs: the transitions into it"),
    },
    "own_transitions_six": {
        False: _g(LIT, "4.2", MEMORIZED_6, "a memorized state used directly is one not among P's transitions"),
        True: _g(DEP, "4.2", MEMORIZED_6, "P's own targets also count, against 'although it does not exist within "
                 "the transitions experienced from P(n)'. Unsure: 'although' might be read as concessive "
                 "('even if it does not'), which would make this a reading"),
    },
    "own_transitions_five": {
        True: _g(LIT, "5, Step 1", OWN_5),
        False: _g(DEP, "5, Step 1", OWN_5, "leaves out the states P's transitions lead to (Step 1.i has offered "
                  "them), against 'might or might not have been memorized as a possible transition from P(n)'"),
    },
    "five_legged_start": {
        L.FiveLeggedStart.FROM_P: _g(RD, "5 and 6", START, "section 6: 'the robot falls while walking with the "
                                     "speed of 3 units ... Then it passes to the speed of 1' - the five-legged "
                                     "learning goes on from the state it fell at, as Step 3 stands it up at P(n)"),
        L.FiveLeggedStart.FROM_INITIAL: _g(RD, "5 and 6", START, "the five-legged learning begins at its "
                                           "initialization state [1 1 1 1 1 1]"),
    },
    "fall_distributes_reward": {
        False: _g(RD, "5, Steps 3-6", FALL, "Step 3 updates nothing; the -1.5 comes once, at the give-up of Step 6"),
        True: _g(RD, "5, Eq. (5)", EQ5, "Eq. (5) gives an unstable P(n+1) the reward -1.5, so a fall rewards the "
                 "history too"),
    },
    "history_at_reset": {
        L.HistoryAtReset.CLEAR: _g(RD, "4.1 and 5, Step 6", RESET, "Eq. (3) rewards 'the last five transitions that "
                                   "lead to P(n+1)': none before a reset leads past P_i"),
        L.HistoryAtReset.KEEP: _g(RD, "4.1 and 5, Step 6", RESET, "the text says nothing of the history at a reset. "
                                  "Unsure: if 'that lead to P(n+1)' is read strictly, keeping it is a departure"),
    },
    "success_margin": {
        L.SuccessMargin.EVERY: _g(LIT, "6", SUCCESS_AC, "'continuous': at each of the last ten steps"),
        L.SuccessMargin.MEAN: _g(DEP, "6", SUCCESS_AC, "the mean of the last ten margins, against 'continuous'"),
    },
    "five_legged_success": {
        L.FiveLeggedSuccess.FIRST_ATTEMPT: _g(RD, "6", SUCCESS_E, "each of the last ten steps a five-legged step "
                                              "walked at its first attempt: 'continuous' read as no fall at all"),
        L.FiveLeggedSuccess.NO_FALL: _g(RD, "6", SUCCESS_E, "each of the last ten steps walked without a fall"),
        L.FiveLeggedSuccess.NO_RESET: _g(DEP, "6", SUCCESS_E, "a fall retried within the step allowed, against "
                                         "'continuous stable walk' (section 7's occasional falls are the robot's)"),
    },
    "five_legged_reward": {
        L.FiveLeggedReward.EQ5: _g(LIT, "6", "for the last epoch the reinforcement in Eq. (5) [is] used."),
        L.FiveLeggedReward.BLENDED: _g(DEP, "6 and 8", "for the last epoch the reinforcement in Eq. (5) [is] used.",
                                       "section 8's future work, not the algorithm of section 6"),
    },
}

# spec key (section.key of specs/learning.toml) -> value -> grade: the constants a search space lists
CONSTANT_GRADES: dict[str, dict[object, Graded]] = {
    "selection.memorized_state_probability": {
        0.5: _g(LIT, "4.2", SIX_PROB),
        **{p: _g(DEP, "4.2", SIX_PROB, f"{p} against the printed 0.5") for p in (0.25, 0.75, 1.0)},
    },
    "selection.five_legged_memorized_state_probability": {
        1.0: _g(LIT, "5.1", FIVE_PROB),
        **{p: _g(DEP, "5.1", FIVE_PROB, f"{p} against the printed 1") for p in (0.5, 0.75)},
    },
}


def _values(kind: type) -> list:
    return [False, True] if kind is bool else list(kind)


def check_registry() -> None:
    """Every value of every reading has a grade (a reading added without one fails here, by name)."""
    for name, kind in L.READING_TYPES.items():
        graded = READING_GRADES.get(name)
        if graded is None:
            raise LookupError(f"reading {name!r} has no grades in fggrl/specs/grades.py")
        missing = [v for v in _values(kind) if v not in graded]
        if missing:
            raise LookupError(f"reading {name!r} has no grade for {', '.join(map(repr, missing))} "
                              "in fggrl/specs/grades.py")
        extra = [v for v in graded if v not in _values(kind)]
        if extra:
            raise LookupError(f"reading {name!r} grades unknown values {extra!r} in fggrl/specs/grades.py")


def grade_of(dotted: str, value) -> Graded | None:
    """The grade of ``value`` for the spec key ``learning.readings.NAME`` or ``learning.SECTION.KEY``;
    None where the registry has none."""
    key = dotted.removeprefix("learning.")
    if key.startswith("readings."):
        name = key.removeprefix("readings.")
        table = READING_GRADES.get(name)
        if table is None:
            return None
        kind = L.READING_TYPES[name]
        try:
            value = value if kind is bool else kind(value)
        except ValueError:
            return None
        return table.get(value) if isinstance(value, bool) == (kind is bool) else None
    table = CONSTANT_GRADES.get(key)
    if table is None or isinstance(value, bool):
        return None
    return next((g for v, g in table.items() if v == value), None)


def rows() -> list[dict]:
    """The registry as rows: key, value, grade, section, quote, note (readings first, in spec order)."""
    out = []
    for name, table in READING_GRADES.items():
        for value, g in table.items():
            out.append({"key": f"readings.{name}", "value": value if isinstance(value, bool) else str(value),
                        "grade": str(g.grade), "section": g.section, "quote": g.quote, "note": g.note})
    for key, table in CONSTANT_GRADES.items():
        for value, g in sorted(table.items()):
            out.append({"key": key, "value": value, "grade": str(g.grade), "section": g.section,
                        "quote": g.quote, "note": g.note})
    return out


check_registry()
