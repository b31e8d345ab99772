"""The machine compiler and its interpreter (docs/kernel.md): any machine that loads runs compiled, and gives
exactly what the event-driven runtime gives with the same machine: the step records of every episode, and
a study's JSON.

The edited machines are a researcher's edits of the shipped files (tests/edited_machines.py): a renamed state,
no stand-up and retry after a fall, an extra guard, a leg machine's speed guard, alternatives in another order.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import edited_machines as em
from fggrl.batch.montecarlo import run_montecarlo
from fggrl.batch.overrides import setup_with
from fggrl.episode import Setup
from fggrl.errors import MachineLivelock, SpecError
from fggrl.kernel import codes
from fggrl.kernel.run import KernelSetup
from fggrl.rng import episode_seeds
from fggrl.runtime.compile import compile_machines
from fggrl.runtime.models import compiled, machine_from_text, registries
from fggrl.runtime.registry import ACTION, GUARD
from fggrl.runtime.runner import run_episode

# Table 1 in small: every epoch and speed, the failed leg, in 125 steps (the runtime walks it in ~0.2 s)
SHORT = """
name = "short-table1"
robot = "ea308.toml"
learning = "learning.toml"
[[epochs]]
name = "A"
steps = 30
speed = 1
success = { kind = "margin-above", margin_cm = 6.0, last_steps = 10 }
[[epochs]]
name = "B"
steps = 10
speed = 4
[[epochs]]
name = "C"
steps = 20
speed = 2
success = { kind = "margin-above", margin_cm = 6.0, last_steps = 10 }
[[epochs]]
name = "D"
steps = 10
speed = 3
[[epochs]]
name = "E"
steps = 55
speed = 1
deficient_legs = [6]
keep_speed_until_first_fall = true
success = { kind = "five-legged-stable", last_steps = 10 }
"""


@pytest.fixture(scope="module")
def short(tmp_path_factory):
    from fggrl.specs.paths import SPECS_DIR

    path = tmp_path_factory.mktemp("experiment") / "short.toml"
    path.write_text(SHORT.replace('"ea308.toml"', json.dumps(str(SPECS_DIR / "ea308.toml")))
                    .replace('"learning.toml"', json.dumps(str(SPECS_DIR / "learning.toml"))))
    return Setup.load(path)


def test_every_name_of_the_registries_has_one_compiled_form():
    reg = registries()
    sup, leg = reg["supervisor"], reg["leg"]
    assert set(sup.names(GUARD)) == set(codes.GUARDS)
    assert set(sup.names(ACTION)) == set(codes.ACTIONS)
    assert set(leg.names(GUARD)) == set(codes.LEG_GUARDS) and set(leg.names(ACTION)) == set(codes.LEG_ACTIONS)
    assert len(set(codes.GUARDS.values())) == len(codes.GUARDS)
    assert len(set(codes.ACTIONS.values())) == len(codes.ACTIONS)


def test_the_shipped_supervisor_compiles_to_its_alternatives():
    sup = compiled().supervisor
    # every (leaf, trigger) alternative the file stands for: "halt" from each of the 14 leaves, 20 others
    assert len(sup.leaves) == 14 and len(sup.ALT_DEST) == 14 + 20
    judge = sup.leaves.index("iteration.judge")
    settle = sup.triggers.index("settle")
    cell = judge * len(sup.triggers) + settle
    assert sup.ALT_PTR[cell + 1] - sup.ALT_PTR[cell] == 3  # stable on six legs, stable on five, a fall
    # the iteration's nested states: from six.at_speed into iteration.touchdown runs command_touchdown on entry
    at_speed = sup.leaves.index("six.at_speed")
    cell = at_speed * len(sup.triggers) + sup.triggers.index("command")
    (alt,) = range(sup.ALT_PTR[cell], sup.ALT_PTR[cell + 1])
    actions = [name for a in sup.ACT_ID[sup.ACT_PTR[alt]:sup.ACT_PTR[alt + 1]]
               for name, i in codes.ACTIONS.items() if i == a]
    assert actions == ["report_transition", "command_touchdown"]
    assert sup.AUTO[sup.leaves.index("ready")] == -1 and sup.AUTO[judge] == settle


@pytest.mark.parametrize("edit", list(em.EDITS))
@settings(max_examples=5, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1))
def test_compiled_gives_the_runtimes_records(short, edit, seed):
    machines = em.machines(edit)
    want = run_episode(short, seed, machines=machines)
    got = KernelSetup(short, None, compiled(machines)).records(seed)
    assert got == want, next((f"step {a.step}:\n runtime  {a}\n compiled {b}" for a, b in zip(want, got) if a != b),
                             f"{len(want)} runtime records, {len(got)} compiled")


def _study(setup, machines, engine, episodes=6):
    out = run_montecarlo(setup, episodes, 3, jobs=1, progress=False, machines=machines, engine=engine).to_json()
    out.pop("seconds")
    return out


@pytest.mark.parametrize("edit", ["renamed-state", "no-retry", "extra-guard", "leg-speed-guard", "reordered"])
def test_both_engines_give_the_same_study(short, edit):
    machines = em.machines(edit)
    assert _study(short, machines, "compiled") == _study(short, machines, "runtime")


def test_a_renamed_state_gives_the_shipped_counts_at_compiled_speed():
    setup = Setup.load()
    shipped = run_montecarlo(setup, 300, 0, jobs=1, progress=False).tally
    assert run_montecarlo(setup, 300, 0, jobs=1, progress=False, machines=em.machines("renamed-state")).tally == shipped


def test_a_machine_without_the_retry_gives_the_counts_of_one_attempt():
    one = setup_with({"learning.five_legged.attempts": 1})
    want = run_montecarlo(one, 300, 0, jobs=1, progress=False).tally
    got = run_montecarlo(Setup.load(), 300, 0, jobs=1, progress=False, machines=em.machines("no-retry")).tally
    assert got == want
    assert got != run_montecarlo(Setup.load(), 300, 0, jobs=1, progress=False).tally  # the retry matters


def test_the_every_legal_ablation_gives_the_readable_forms_records(short):
    from reference import EveryLegalSuccessor
    from reference import run_episode as reference_episode

    ks = KernelSetup(short, None, compiled(), every_legal=True)
    for i, seed in enumerate(episode_seeds(8, 12)):
        assert ks.records(seed, i) == reference_episode(short, seed, i, selector=EveryLegalSuccessor)


def test_a_livelock_is_stopped_in_one_line_by_both_engines(short):
    machines = machine_from_text(em.LEG, "leg.toml"), machine_from_text(em.livelock(5), "livelock/supervisor.toml")
    with pytest.raises(MachineLivelock) as runtime:
        run_episode(short, 1, machines=machines)
    with pytest.raises(MachineLivelock) as kernel:
        KernelSetup(short, None, compiled(machines)).records(1)
    assert str(kernel.value) == str(runtime.value)
    assert "\n" not in str(runtime.value)
    # step, command, lift, retract, judge: the sixth would be settle
    assert "step 1 fired 5 events" in str(runtime.value) and "'iteration.judge' before trigger 'settle'" in str(runtime.value)


def test_a_machine_the_runner_cannot_drive_is_refused_at_load(tmp_path):
    text = em.SUP.replace('external = ["start", "epoch", "step", "finish", "halt"]',
                          'external = ["start", "epoch", "step", "halt"]')
    sup = machine_from_text(text, "edited/supervisor.toml")  # the loader's proofs accept it
    with pytest.raises(SpecError, match=r"edited/supervisor.toml: machine.external: the episode runner fires 'finish'"):
        compile_machines(machine_from_text(em.LEG, "leg.toml"), sup)
    folder = em.write(tmp_path / "m", "shipped")
    (folder / "supervisor.toml").write_text(text)
    run = subprocess.run([sys.executable, "-m", "fggrl", "montecarlo", "--episodes", "2", "--machines", str(folder)],
                         capture_output=True, text=True)
    assert run.returncode == 2 and "Traceback" not in run.stderr
    assert len(run.stderr.strip().splitlines()) == 1 and "the episode runner fires 'finish'" in run.stderr


def test_a_wrong_kind_of_name_is_refused_at_load_naming_file_state_and_trigger():
    text = em.SUP.replace('conditions = ["has_candidate"]\n', 'conditions = ["choose_five"]\n', 1)
    with pytest.raises(SpecError, match=r"x/supervisor.toml: transitions\[\d+\]\.conditions\[0\]: 'choose_five' is a "
                                        r"registered action, not a guard"):
        machine_from_text(text, "x/supervisor.toml")


def test_montecarlo_on_an_edited_machine_runs_compiled_and_prints_the_shipped_figures(tmp_path):
    folder = em.write(tmp_path / "renamed", "renamed-state")

    def study(*extra):
        run = subprocess.run([sys.executable, "-m", "fggrl", "montecarlo", "--episodes", "40", "--jobs", "1", "--json",
                              *extra], capture_output=True, text=True, check=True)
        out = json.loads(run.stdout)
        out.pop("seconds")
        return out, run.stderr

    edited, said = study("--machines", str(folder))
    shipped, _ = study()
    assert edited == shipped
    assert "runtime" not in said
