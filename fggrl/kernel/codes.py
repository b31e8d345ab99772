"""The numbers the machine compiler and the interpreter agree on (plain Python: no numba here).

Every guard and action of the machines' registries (``fggrl machines show`` lists them) has one id;
the compiler (fggrl.runtime.compile) writes those ids into a machine's tables and the interpreter
(fggrl.kernel.interpreter) calls the compiled function of each id. tests/test_machine_compiler.py
checks that the two registries and these tables name the same callables.
"""

from __future__ import annotations

# --- the supervisor's guards (fggrl.runtime.supervisor, docs/machines.md) ------------------------------
GUARDS = {name: i for i, name in enumerate((
    "on_five_legs", "good_at_commanded_speed", "has_candidate", "stable", "walking_on_six_legs", "attempts_left"))}
(G_ON_FIVE_LEGS, G_GOOD_AT_COMMANDED_SPEED, G_HAS_CANDIDATE, G_STABLE, G_WALKING_ON_SIX_LEGS,
 G_ATTEMPTS_LEFT) = range(len(GUARDS))

# --- the supervisor's actions --------------------------------------------------------------------------
ACTIONS = {name: i for i, name in enumerate((
    "report_transition", "start_robot", "command_epoch", "begin_step", "choose_at_speed", "choose_slowdown",
    "choose_five", "command_touchdown", "command_lift", "command_retract", "execute", "reward_six", "reward_five",
    "note_fall", "stand_up_at_p", "stay_down", "give_up", "stop_robot"))}
(A_REPORT_TRANSITION, A_START_ROBOT, A_COMMAND_EPOCH, A_BEGIN_STEP, A_CHOOSE_AT_SPEED, A_CHOOSE_SLOWDOWN,
 A_CHOOSE_FIVE, A_COMMAND_TOUCHDOWN, A_COMMAND_LIFT, A_COMMAND_RETRACT, A_EXECUTE, A_REWARD_SIX, A_REWARD_FIVE,
 A_NOTE_FALL, A_STAND_UP_AT_P, A_STAY_DOWN, A_GIVE_UP, A_STOP_ROBOT) = range(len(ACTIONS))

# --- the leg machine: what the supervisor commands (fggrl.runtime.leg), compiled to a table of moves ------
LEG_MOVES = ("support", "lift", "stay", "land", "place")
M_SUPPORT, M_LIFT, M_STAY, M_LAND, M_PLACE = range(len(LEG_MOVES))
LEG_GUARDS = ("reaches_target", "speed_allows")
LEG_ACTIONS = ("report_move",)  # logging only: nothing to compile

# --- the triggers the episode runner fires (fggrl.runtime.runner) -------------------------------------
RUNNER_TRIGGERS = ("start", "epoch", "step", "finish", "halt")
NEEDED_TRIGGERS = ("start", "epoch", "step", "finish")  # halt is fired only to stop on an error
(MI_N_TRIGGERS, MI_INITIAL, MI_LEG_INITIAL, MI_START, MI_EPOCH, MI_STEP, MI_FINISH, MI_HALT) = range(8)

# --- the context of one step (fggrl.runtime.supervisor.StepContext), the legs' states and, when an episode
# stops, why: one int64 array
(C_LEAF, C_P, C_FIVE, C_VCMD, C_EPOCH, C_STEP, C_ATTEMPTS, C_FALLS, C_Q, C_SOURCE, C_V, C_MODE, C_FELL,
 C_ROW) = range(14)
C_LEGS = 14  # CTX[C_LEGS + i]: leg i + 1's leg-state, as its leg machine has it
MODE_NONE, MODE_SIX, MODE_FIVE = 0, 1, 2

# --- how an episode ends --------------------------------------------------------------------------------
OK = 0
(E_STUCK, E_LIVELOCK, E_NOT_GOOD, E_MOVE_REFUSED, E_FULL) = range(1, 6)
# CTX[X_*]: what the Python side needs to say what happened
(X_CODE, X_LEAF, X_TRIGGER, X_STEP, X_LEG, X_MOVE, X_FROM, X_TO) = range(C_LEGS + 6, C_LEGS + 14)
X_V = X_TRIGGER  # E_NOT_GOOD and E_MOVE_REFUSED: the speed (-1: none, a placement)
N_CTX = X_TO + 1
