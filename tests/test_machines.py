"""The machine definitions: loading, the fixed registry, load-time errors, rendering (docs/design.md section 5)."""

import itertools

import pytest

from fggrl.cli import main
from fggrl.errors import SpecError
from fggrl.model.state import RETURN, SPEEDS
from fggrl.model.stepping import LANDING_RULES, leg_move_name
from fggrl.runtime.leg import LEG, Leg, MoveRefused
from fggrl.runtime.machines import build_machine
from fggrl.runtime.models import load_machine
from fggrl.runtime.render import to_mermaid, to_text
from fggrl.runtime.supervisor import SUPERVISOR, Supervisor
from fggrl.specs.paths import MACHINES_DIR
from work import lines_run

MOVES = ("support", "lift", "stay", "land")


def test_shipped_machines_load():
    leg = load_machine("leg")
    sup = load_machine("supervisor")
    assert leg.leaves() == ["0", "1", "2", "3", "4", "5"] and not leg.hierarchical
    assert sup.hierarchical and sup.initial == "idle"
    assert {"six.at_speed", "six.slowing", "five.attempt", "five.fallen", "five.standing_up", "iteration.touchdown",
            "iteration.lift", "iteration.retract", "iteration.judge", "reinitialise"} <= set(sup.leaves())
    # one automatic trigger per busy state; the supervisor waits only where the runner acts
    assert {s for s in sup.leaves() if sup.waiting(s)} == {"idle", "ready", "finished", "stopped"}


def test_registry_names_are_model_methods():
    for reg, cls in ((LEG, Leg), (SUPERVISOR, Supervisor)):
        assert reg.model_class is cls and reg.entries
        for name in reg.entries:
            assert callable(getattr(cls, name)), name


@pytest.mark.parametrize("rule", LANDING_RULES)
def test_leg_guards_accept_exactly_the_legal_moves(rule):
    """Every (leg-state, target, speed, move): the machine fires iff leg_move_name says so (section 1)."""
    spec = load_machine("leg")
    for s, t, v, move in itertools.product(range(6), range(6), SPEEDS, MOVES):
        leg = Leg(1, rule, lambda *a: None)
        build_machine(spec, [leg], initial=str(s))
        legal = leg_move_name(s, t, v, rule) == move
        if legal:
            leg.move(move, t, v)
            assert leg.position == t
        else:
            with pytest.raises(MoveRefused):
                leg.move(move, t, v)
            assert leg.position == s


def test_place_has_no_speed_rule():
    leg = Leg(3, "touchdown-then-retract", lambda *a: None)
    build_machine(load_machine("leg"), [leg])
    for t in (0, 5, 2, RETURN):
        leg.move("place", t)
        assert leg.position == t


# --- load-time errors -------------------------------------------------------------------------------

SUPERVISOR_TEXT = (MACHINES_DIR / "supervisor.toml").read_text()
LEG_TEXT = (MACHINES_DIR / "leg.toml").read_text()


def _write(tmp_path, text, name="m.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


BROKEN = {
    "unknown-guard": (SUPERVISOR_TEXT.replace('conditions = ["attempts_left"]', 'conditions = ["attempts_left", "os.system"]'),
                      "transitions[", "unknown guard 'os.system'"),
    "action-as-guard": (SUPERVISOR_TEXT.replace('conditions = ["stable"]', 'conditions = ["give_up"]'),
                        ".conditions[0]", "'give_up' is a registered action, not a guard"),
    "unknown-action": (LEG_TEXT.replace('after = ["report_move"]\ndoc = "rise', 'after = ["print"]\ndoc = "rise'),
                       ".after[0]", "unknown action 'print'"),
    "unknown-key": (SUPERVISOR_TEXT.replace('name = "idle"\n', 'name = "idle"\non_entry = ["give_up"]\n'),
                    "states[0].on_entry", "unknown key"),
    "unreachable": (SUPERVISOR_TEXT + '\n[[states]]\nname = "nowhere"\ndoc = "no transition leads here"\n',
                    "states[", "state 'nowhere' is unreachable from the initial state 'idle'"),
    "no-source": (LEG_TEXT.replace('trigger = "stay"\nsource = 0', 'trigger = "stay"\nsource = []'),
                  ".source", "trigger 'stay' has no source state"),
    "external-without-transition": (LEG_TEXT.replace('external = ["support",', 'external = ["hop", "support",'),
                                    "machine.external[0]", "trigger 'hop' has no transition"),
    "unknown-state": (SUPERVISOR_TEXT.replace('dest = "five.standing_up"', 'dest = "five.standing"'),
                      ".dest", "unknown state 'five.standing'"),
    "two-automatic": (SUPERVISOR_TEXT.replace('trigger = "recover"\nsource = "five.fallen"\ndest = "reinitialise"',
                                              'trigger = "fall_back"\nsource = "five.fallen"\ndest = "reinitialise"'),
                      ".trigger", "at most one"),
    "dead-end": (SUPERVISOR_TEXT.replace('final = ["finished", "stopped"]', 'final = ["finished"]').replace(
        'source = "*"\ndest = "stopped"', 'source = "ready"\ndest = "stopped"'),
        "states[", "dead end"),
    "clash": (SUPERVISOR_TEXT.replace('trigger = "resume"', 'trigger = "execute"'),
              ".trigger", "clashes"),
    "duplicate-state": (LEG_TEXT.replace('name = 5\n', 'name = 4\n'), "states[5].name", "state '4' is defined twice"),
    "reserved-trigger": (LEG_TEXT.replace('trigger = "stay"', 'trigger = "state"'), ".trigger", "clashes"),
    "unknown-model": (LEG_TEXT.replace('model = "leg"', 'model = "tripod"'), "machine.model", "unknown model 'tripod'"),
}


@pytest.mark.parametrize("case", sorted(BROKEN))
def test_load_time_errors_name_file_and_entry(tmp_path, case):
    text, key, problem = BROKEN[case]
    assert text != SUPERVISOR_TEXT and text != LEG_TEXT
    path = _write(tmp_path, text)
    with pytest.raises(SpecError) as err:
        load_machine(path)
    msg = str(err.value)
    assert msg.startswith(str(path)) and key in err.value.key and problem in msg, msg


@pytest.mark.parametrize("case", ["unknown-guard", "unknown-key", "unreachable"])
def test_cli_reports_machine_errors_in_one_line(tmp_path, capsys, case):
    path = _write(tmp_path, BROKEN[case][0])
    assert main(["machines", "show", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err and str(path) in err and BROKEN[case][2] in err


def test_show_text_and_mermaid(capsys):
    assert main(["machines", "show"]) == 0
    text = capsys.readouterr().out
    for name in list(SUPERVISOR.entries) + list(LEG.entries):
        assert name in text
    assert main(["machines", "show", "supervisor", "--format", "mermaid"]) == 0
    mermaid = capsys.readouterr().out
    assert mermaid.startswith("stateDiagram-v2")
    sup = load_machine("supervisor")
    assert mermaid == to_mermaid(sup) + "\n"
    assert "state \"six\" as six {" in mermaid and "five_fallen --> five_standing_up : recover [attempts_left]" in mermaid
    assert "s0 --> s0 : stay" in to_mermaid(load_machine("leg"))
    assert "registry of the supervisor model" in to_text(sup)


# --- alternatives exclude each other -----------------------------------------------------------------

def _blocks(text: str) -> list[str]:
    return text.split("[[transitions]]")


def _settle(text: str, guard: str) -> int:
    """Index of the `settle` block whose conditions are ``guard``."""
    return next(i for i, b in enumerate(_blocks(text)) if 'trigger = "settle"' in b and f"conditions = {guard}" in b)


def test_alternatives_that_could_both_fire_are_refused(tmp_path):
    # without its `unless`, settle [stable] would be right only when listed after settle [stable, six legs]
    blocks = _blocks(SUPERVISOR_TEXT)
    i = _settle(SUPERVISOR_TEXT, '["stable"]')
    blocks[i] = blocks[i].replace('unless = ["walking_on_six_legs"]\n', "")
    text = "[[transitions]]".join(blocks)
    assert text != SUPERVISOR_TEXT
    with pytest.raises(SpecError, match="alternatives of 'settle' from 'iteration.judge'") as err:
        load_machine(_write(tmp_path, text))
    assert err.value.key.startswith("transitions[")
    two_dests = SUPERVISOR_TEXT.replace('dest = "five.fallen"', 'dest = ["five.fallen", "reinitialise"]')
    with pytest.raises(SpecError, match="alternatives of 'settle'"):
        load_machine(_write(tmp_path, two_dests, "n.toml"))


def test_the_order_of_alternatives_does_not_change_the_walk(tmp_path):
    from fggrl.episode import Setup
    from fggrl.runtime.runner import run_episode

    blocks = _blocks(SUPERVISOR_TEXT)
    i, j = _settle(SUPERVISOR_TEXT, '["stable", "walking_on_six_legs"]'), _settle(SUPERVISOR_TEXT, '["stable"]')
    blocks[i], blocks[j] = blocks[j], blocks[i]
    swapped = "[[transitions]]".join(blocks)
    assert swapped != SUPERVISOR_TEXT
    machines = (load_machine("leg"), load_machine(_write(tmp_path, swapped)))
    setup = Setup.load()
    assert run_episode(setup, 4, machines=machines) == run_episode(setup, 4)


def test_leg_alternatives_exclude_each_other_by_their_destination_guard(tmp_path):
    assert LEG.entries["reaches_target"].selects_dest and not LEG.entries["speed_allows"].selects_dest
    # without the destination guard, support 1 -> 2 and support 1 -> 3 could both fire
    text = LEG_TEXT.replace('conditions = ["reaches_target", "speed_allows"]', 'conditions = ["speed_allows"]')
    assert text != LEG_TEXT
    with pytest.raises(SpecError, match="do not exclude each other"):
        load_machine(_write(tmp_path, text))


def test_a_registry_refuses_a_second_callable_under_one_name():
    from fggrl.runtime.registry import Registry

    reg = Registry("toy")

    def ok(self, ev):
        return True

    reg.guard(ok)
    with pytest.raises(TypeError, match="already has 'ok'"):
        reg.guard(ok)


# --- structural checks: what would hang or cheat the driver (fggrl.runtime.machine_checks) ------------

SPIN = '''
[machine]
name = "leg"
model = "leg"
initial = 1
external = ["lift"]

[[states]]
name = 0
[[states]]
name = 1
[[states]]
name = 2

[[transitions]]
trigger = "lift"
source = 1
dest = 0
[[transitions]]
trigger = "spin"
source = 0
dest = 2
[[transitions]]
trigger = "spin_back"
source = 2
dest = 0
'''

STRUCTURE = {
    "automatic-loop": (SPIN, "states[0]", "state '0' loops forever"),
    "unguarded-cycle": (SPIN.replace('trigger = "spin_back"\nsource = 2\ndest = 0',
                                     'trigger = "spin_back"\nsource = 2\ndest = 1\nconditions = ["speed_allows"]\n'
                                     '[[transitions]]\ntrigger = "spin_back"\nsource = 2\ndest = 0'),
                        ".trigger", "a cycle of automatic transitions without a guard loops forever"),
    "only-halt": (SUPERVISOR_TEXT.replace('trigger = "resume"\nsource = "reinitialise"\ndest = "ready"',
                                          'trigger = "retry"\nsource = "five.standing_up"\ndest = "ready"'),
                  "states[", "state 'reinitialise' has no way out but 'halt'"),
    "final-only-by-halt": (SUPERVISOR_TEXT.replace('trigger = "finish"\nsource = "ready"', 'trigger = "finish"\nsource = "idle"'),
                           "states[1]", "state 'ready' cannot reach a final state (finished, stopped) but by 'halt'"),
    "step-records-nothing": (SUPERVISOR_TEXT.replace('unless = ["walking_on_six_legs"]\nafter = ["reward_five"]',
                                                     'unless = ["walking_on_six_legs"]\nafter = ["note_fall"]'),
                             ".trigger", "'step' can return to 'ready' without recording a step"),
}


@pytest.mark.parametrize("case", sorted(STRUCTURE))
def test_structural_errors_name_file_and_entry(tmp_path, capsys, case):
    text, key, problem = STRUCTURE[case]
    assert text != SUPERVISOR_TEXT
    path = _write(tmp_path, text)
    with pytest.raises(SpecError) as err:
        load_machine(path)
    msg = str(err.value)
    assert msg.startswith(str(path)) and key in err.value.key and problem in msg, msg
    assert main(["machines", "show", str(path)]) == 2
    out = capsys.readouterr().err
    assert out.count("\n") == 1 and problem in out


def test_step_recorders_are_registered_actions():
    from fggrl.runtime.machine_checks import STEP_RECORDED
    from fggrl.runtime.models import registries
    from fggrl.runtime.registry import ACTION

    for model, (trigger, actions) in STEP_RECORDED.items():
        reg = registries()[model]
        assert all(reg.entries[a].kind == ACTION for a in actions)
        assert trigger in load_machine(model).external


def _chain(n: int, dests: str = "") -> str:
    """A leg-model machine of n states s0 -> s1 -> ... -> end, one external trigger."""
    head = '[machine]\nname = "leg"\nmodel = "leg"\ninitial = "s0"\nexternal = ["go"]\nfinal = ["end"]\n'
    states = "".join(f'[[states]]\nname = "s{i}"\n' for i in range(n)) + '[[states]]\nname = "end"\n'
    moves = "".join(f'[[transitions]]\ntrigger = "go"\nsource = "s{i}"\ndest = "s{i + 1}"\n' for i in range(n - 1))
    last = f'[[transitions]]\ntrigger = "go"\nsource = "s{n - 1}"\ndest = "end"\n'
    return head + states + moves + last + dests


def test_a_large_machine_loads_in_linear_time(tmp_path):
    small, large = _write(tmp_path, _chain(500), "small.toml"), _write(tmp_path, _chain(2000), "large.toml")
    assert len(load_machine(large).leaves()) == 2001
    work = [lines_run(lambda p=p: load_machine(p)) for p in (small, large)]
    # four times the states, about four times the lines (4.0 here); sixteen while each source scanned every state
    assert work[1] < 5 * work[0], work


def test_entries_standing_for_too_many_pairs_are_refused(tmp_path):
    names = ", ".join(f'"s{i}"' for i in range(400))
    path = _write(tmp_path, _chain(400, f'[[transitions]]\ntrigger = "go"\nsource = [{names}]\ndest = [{names}]\n'))
    with pytest.raises(SpecError) as err:
        load_machine(path)
    assert err.value.key == "transitions" and "160400 (state, destination) pairs" in str(err.value)
