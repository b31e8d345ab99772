"""Edited machines, as a researcher edits machines/*.toml, for the tests of the machine compiler.

Each edit is a text change of the shipped files, so it is what ``fggrl init`` then an editor gives.
``EDITS`` maps a name to its (leg text, supervisor text); ``write(folder, name)`` lays one out as a
``--machines`` folder.
"""

from __future__ import annotations

from pathlib import Path

from fggrl.runtime.machines import default_machines
from fggrl.runtime.models import machine_from_text

LEG_PATH, SUP_PATH = default_machines()
LEG, SUP = LEG_PATH.read_text(), SUP_PATH.read_text()


def _replace(text: str, old: str, new: str) -> str:
    assert old in text, f"the shipped machine changed: {old[:60]!r} is gone"
    return text.replace(old, new)


def _block(text: str, start: str, end: str) -> tuple[int, int]:
    i = text.index(start)
    return i, text.index(end, i)


def renamed_state() -> str:
    """``five.attempt`` renamed ``five.trying``, nothing else."""
    return _replace(_replace(SUP, 'name = "attempt"', 'name = "trying"'), "five.attempt", "five.trying")


def no_retry() -> str:
    """No stand-up and retry after a fall: every five-legged fall reinitialises (as ``attempts = 1``)."""
    i, j = _block(SUP, '[[transitions]]\ntrigger = "recover"', '[[transitions]]\ntrigger = "resume"')
    text = SUP[:i] + ('[[transitions]]\ntrigger = "recover"\nsource = "five.fallen"\ndest = "reinitialise"\n'
                      'after = ["stay_down"]\ndoc = "no stand-up: a fall gives up at once"\n\n') + SUP[j:]
    i, j = _block(text, '  [[states.children]]\n  name = "standing_up"', '[[states]]\nname = "iteration"')
    return text[:i] + text[j:]


FIVE_SETTLE = '''[[transitions]]
trigger = "settle"
source = "iteration.judge"
dest = "ready"
conditions = ["stable"]
unless = ["walking_on_six_legs"]
after = ["reward_five"]
doc = "Step 2: Eq. (5), reward 1"
'''


def extra_guard() -> str:
    """The five-legged ``settle`` split by an extra guard (``attempts_left``) into two alternatives that do
    the same: a researcher's first step towards rewarding a retried step otherwise."""
    first = FIVE_SETTLE.replace('conditions = ["stable"]', 'conditions = ["stable", "attempts_left"]')
    second = FIVE_SETTLE.replace('unless = ["walking_on_six_legs"]', 'unless = ["walking_on_six_legs", "attempts_left"]')
    return _replace(SUP, FIVE_SETTLE, first + "\n" + second)


def reordered() -> str:
    """The alternatives of ``step`` and of ``settle`` listed in the other order."""
    steps = [SUP.index('[[transitions]]\ntrigger = "step"', i) for i in (0,)]
    i = steps[0]
    j = SUP.index('[[transitions]]\ntrigger = "finish"')
    blocks = ["[[transitions]]" + b for b in SUP[i:j].split("[[transitions]]")[1:]]
    text = SUP[:i] + "".join(reversed(blocks)) + SUP[j:]
    i = text.index('[[transitions]]\ntrigger = "settle"')
    j = text.index("# --- the five-legged cycle")
    blocks = ["[[transitions]]" + b for b in text[i:j].split("[[transitions]]")[1:]]
    return text[:i] + "".join(reversed(blocks)) + text[j:]


def leg_speed_guard() -> str:
    """The leg machine's ``support`` from leg-state 1 without its speed guard (the supervisor still commands
    only legal moves, so nothing it does changes)."""
    return _replace(LEG, 'conditions = ["reaches_target", "speed_allows"]\nafter = ["report_move"]\n'
                         'doc = "retract v units', 'conditions = ["reaches_target"]\nafter = ["report_move"]\n'
                         'doc = "retract v units')


def livelock(bound: int = 5) -> str:
    """The shipped supervisor with a livelock bound below what one step fires."""
    return _replace(SUP, 'before_state_change = ["report_transition"]',
                    f'before_state_change = ["report_transition"]\nmax_events_per_step = {bound}')


EDITS = {
    "shipped": (LEG, SUP),
    "renamed-state": (LEG, renamed_state()),
    "no-retry": (LEG, no_retry()),
    "extra-guard": (LEG, extra_guard()),
    "leg-speed-guard": (leg_speed_guard(), SUP),
    "reordered": (LEG, reordered()),
}


def machines(name: str) -> tuple:
    leg, sup = EDITS[name]
    return machine_from_text(leg, f"{name}/leg.toml"), machine_from_text(sup, f"{name}/supervisor.toml")


def write(folder: Path, name: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    leg, sup = EDITS[name]
    (folder / "leg.toml").write_text(leg)
    (folder / "supervisor.toml").write_text(sup)
    return folder
