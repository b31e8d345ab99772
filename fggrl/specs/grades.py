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
STEP3 = ("Step 3: Check if P'' satisfies the rule of neighborhood. If it does not satisfy, change the state of the "
         "legs with leg-state zero to their values in P' with a probability of 0.5. Repeat this process till a "
         "state satisfying the rule of neighborhood is obtained.")
STEP4 = "Step 4: Check if P''' is a -1 or -2 state. If it is either -1 or -2, goto step 1."
SLOW_R = ("The state transitions get the negative reward of -1.5 when the speed is lowered for transition "
          "purposes. In this way memorization of the transition states are avoided.")
SLOW_GEN = ("Once a non -1 and non -2 SSRN for the commanded speed is reached with generations according to 1 unit "
            "per iteration, the robot can go on with the commanded speed.")
LAST_TEN = ("If the robot achieves a walk with continuous stability margin larger than 6 cm in the last ten steps "
            "of the epochs A and C")
SUB = ("As a result, in one iteration, considering two units of advancement, transitions from 0 to 3, 4, or 5 are "
       "possible.")
COUNT_0_2 = "the legs in leg-state 0 can go to the leg-state of either 0 or 2"
MIN_MARGIN = ("with the actual Robot-EA308 used for this paper, the minimum margin for a stable walk is 2 cm. "
              "Therefore, throughout the paper the minimum stability margin will be taken as 2 cm")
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
    # --- the model's and the supervisor's readings (sections 3.2, 4.3 and 6) ---
    "fsg_restore": {
        L.FsgRestore.EVERY_LIFTED: _g(LIT, "3.2, Step 3", STEP3, "each pass draws for every leg Step 2 lifted "
                                      "(a forced lift has 0 in P' too, so it stays lifted)"),
        L.FsgRestore.VIOLATING: _g(RD, "3.2, Step 3", STEP3, "'the legs with leg-state zero' read as those that "
                                   "break the rule: only a lifted leg with a lifted neighbour is put back. "
                                   "Unsure: the sentence names every zero leg, so a reviewer may call it a departure"),
    },
    "slowdown_reward": {
        L.SlowdownReward.SLOWDOWN: _g(LIT, "4.3, Eq. (1)", SLOW_R),
        L.SlowdownReward.MARGIN: _g(DEP, "4.3, Eq. (1)", SLOW_R, "a slowed step paid from its margin like any "
                                    "other, against the third line of Eq. (1)"),
    },
    "slowdown_selection": {
        L.SlowdownSelection.FSG: _g(LIT, "4.2-4.3", SLOW_GEN, "'generations according to 1 unit per iteration', "
                                    "and 4.2: 'If the command of speed is changed at an instant, the memorized "
                                    "transitions cannot be used'"),
        L.SlowdownSelection.TABLE: _g(DEP, "4.2-4.3", SLOW_GEN, "a slowed step selects from the table as at "
                                      "speed (section 4.2 at v = 1), against 'the memorized transitions cannot "
                                      "be used'"),
    },
    "success_bound": {
        L.SuccessBound.STRICT: _g(LIT, "6", LAST_TEN, "'larger than 6 cm': a margin of exactly 6 fails"),
        L.SuccessBound.INCLUSIVE: _g(DEP, "6", LAST_TEN, "a margin of exactly 6 cm passes, against 'larger than'"
                                     " (margins come in steps of 0.5 cm, so 6.0 happens)"),
    },
    "judged_steps": {
        L.JudgedSteps.LAST_TEN: _g(LIT, "6, Table 1", LAST_TEN, "the epoch's last ten steps as Table 1 numbers "
                                   "them (steps 91-100 of the epoch)"),
        L.JudgedSteps.LAST_TEN_WALKED: _g(RD, "6 and 7", LAST_TEN, "'a walk ... in the last ten steps': the last "
                                          "ten steps the robot walked at the commanded speed, a reset (section 7: "
                                          "'the attempts are not considered as real steps') or a slowed step not "
                                          "counted. Unsure: Table 1's step numbers favour the literal reading"),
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


# robot spec key -> value -> grade: the model's readings that live in the robot spec (section 2)
ROBOT_GRADES: dict[str, dict[object, Graded]] = {
    "landing_rule": {
        "touchdown-then-retract": _g(LIT, "2 and 6", SUB, "the sub-transition to the touchdown, then the "
                                     "retraction within the iteration; the only rule that gives section 6's tripod "
                                     "0-5-0-5-0-5 <-> 5-0-5-0-5-0 at v = 4"),
        "touchdown-only": _g(DEP, "2 and 3.2, Step 1", SUB, "Step 1's random {1..5-v} taken as the end position: "
                             "0 -> 1..3 at v = 2, against 'transitions from 0 to 3, 4, or 5'; no tripod at v = 4"),
        "section2-sentence": _g(DEP, "2", COUNT_0_2, "the count of 3-0-3-0-3-3 ('0 or 2' at v = 2): a lifted "
                                "leg lands at v only, against 'from 0 to 3, 4, or 5' and section 6's tripod. "
                                "Unsure: it is the paper's own sentence, for its computed count"),
    },
    "stable_bound": {
        "inclusive": _g(LIT, "2", MIN_MARGIN, "a margin of 2 cm is stable; the five-legged cycle the paper "
                        "learned (section 6) holds states of exactly 2 cm"),
        "strict": _g(DEP, "2 and 6", MIN_MARGIN, "a margin of exactly 2 cm is a fall, against the paper's "
                     "learned five-legged cycle, whose states [4 3 0 4 0 X] and [0 5 3 0 3 X] have 2 cm"),
    },
}

# What the model fixes with one reading only, and why no other is honest (printed by `fggrl readings`)
FIXED: dict[str, Graded] = {
    "the -1 and -2 classification": _g(
        LIT, "3.1, Theorems 2-3", "Given the speed of walk in units per iteration, a SSRN is designated as a -1 "
        "state if it does not lead to any SSRN", "computed from the definitions; Theorems 2 and 3's patterns, "
        "used as the test instead, mark the same states at every speed on the Robot-EA308 "
        "(tests/test_grades.py), so the two readings are one"),
    "the rule of neighbourhood": _g(
        LIT, "3.1", "Considering all the legs in clockwise direction, namely in the circle of 1.2.3.4.5.6.1, if a "
        "leg is lifted, then both the legs in the neighborhood should be supporting.",
        "the circle is stated leg by leg"),
    "the stability margin": _g(
        LIT, "2 and 5.1", "The stability margin of a support polygon ... is defined as the minimum of the front "
        "and rear stability margins.", "front and rear margins along the direction of walking, where the polygon "
        "crosses the centre line, at the end of the retraction (5.1); the paper's figures pin it: 41,510 stable "
        "states, Theorem 1's (P - R)/2 = 4.5 cm and the eight five-legged margins of section 6, all reproduced "
        "by the tests"),
    "a deficient leg": _g(
        LIT, "5", "because of the rear-leg deficiency, either the first or the last leg-state is realized as 0, "
        "although it is commanded as 1.", "a deficient leg never supports, whatever it is commanded; the "
        "five-legged margins of section 6 rest on it"),
    "free state generation from a state it cannot start from": _g(
        LIT, "3.2 and 5", "It takes the current state, which is neither -1 nor -2, and the speed of walk in units "
        "per iteration as the input", "on five legs a memorized state can be -1 or -2 at v = 1; Step 1.iii has "
        "no input then, and the step gives up at once (Step 6), as no attempt can be made. On six legs section "
        "4.3's slowdown keeps its input good"),
    "Step 4's return to Step 1": _g(
        LIT, "3.2, Steps 1 and 4", STEP4, "Step 1 runs again and draws each landing leg's touchdown anew. Keeping "
        "the first touchdowns is no honest reading: from 264 good states at v = 1 and 864 at v = 2 some draw "
        "of touchdowns leaves no good P''', and free state generation never ends (tests/test_grades.py), against 'The random generation "
        "of the next state is guaranteed to stop in finite number of cycles'"),
    "the order of free state generation's draws": _g(
        LIT, "3.2, Steps 1-3", STEP3, "each step draws its legs in the order 1 to 6 (docs/kernel.md); another "
        "order draws other uniforms for the same legs with the same probabilities, so it changes which states "
        "an episode of a given seed visits, never their distribution"),
    "the slowdown's speed and its end": _g(
        LIT, "4.3", "If it is so, the speed is temporarily reduced to 1 unit per iteration till a state which is "
        "not -1 or -2 is reached with respect to the newly commanded speed.", "v = 1 until P(n) is good at the "
        "commanded speed; on a decrease (B to C) no state needs it, as the text says and the tests prove "
        "exhaustively"),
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
    """The grade of ``value`` for the spec key ``learning.readings.NAME`` or ``learning.SECTION.KEY``
    or ``robot.KEY``; None where the registry has none."""
    if dotted.startswith("robot."):
        table = ROBOT_GRADES.get(dotted.removeprefix("robot."))
        return table.get(value) if table is not None and isinstance(value, str) else None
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
    for key, table in ROBOT_GRADES.items():
        for value, g in table.items():
            out.append({"key": f"robot.{key}", "value": value, "grade": str(g.grade), "section": g.section,
                        "quote": g.quote, "note": g.note})
    for key, table in CONSTANT_GRADES.items():
        for value, g in sorted(table.items()):
            out.append({"key": key, "value": value, "grade": str(g.grade), "section": g.section,
                        "quote": g.quote, "note": g.note})
    return out


check_registry()
