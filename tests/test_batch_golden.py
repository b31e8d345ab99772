"""Golden trajectories: the batch engine's episodes must not change, bit for bit, while it is optimised.

The event-driven runtime and the interpreter mirror tests/reference.py draw for draw, so any change here
would break the differential test too. Each case digests the full StepRecord list (floats by
repr, so bit-exact); a few also digest every utility update and every candidate considered.

Re-record (only after a deliberate behaviour change, and say why in the commit):
    .venv/bin/python tests/test_batch_golden.py --record
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import sys
from functools import lru_cache
from pathlib import Path

import pytest

from reference import run_episode
from fggrl.batch.overrides import setup_with
from fggrl.rng import episode_seeds

GOLDEN = Path(__file__).parent / "golden" / "batch_trajectories.json"
RUN_SEED = 20240601  # episode seeds are spawned from this

# name -> (overrides, number of episodes, how many of them also digest utility events and candidates)
CASES: dict[str, tuple[dict, int, int]] = {
    "table1": ({}, 30, 3),
    "evaporation=all-but-taken": ({"learning.readings.evaporation": "all-but-taken"}, 3, 1),
    "evaporation=all-but-rewarded": ({"learning.readings.evaporation": "all-but-rewarded"}, 3, 1),
    "evaporation=none": ({"learning.readings.evaporation": "none"}, 3, 1),
    "evaporation_order=after-reward": ({"learning.readings.evaporation_order": "after-reward"}, 3, 1),
    "eq3_weight=gamma^(i-n)": ({"learning.readings.eq3_weight": "gamma^(i-n)"}, 3, 1),
    "eq3_weight=one": ({"learning.readings.eq3_weight": "one"}, 3, 1),
    "negative_reward_scale=u": ({"learning.readings.negative_reward_scale": "u"}, 3, 1),
    "negative_reward_scale=none": ({"learning.readings.negative_reward_scale": "none"}, 3, 1),
    "new_transition_init=after-reward": ({"learning.readings.new_transition_init": "after-reward"}, 3, 1),
    "init-after+evaporation-after": ({"learning.readings.new_transition_init": "after-reward",
                                      "learning.readings.evaporation_order": "after-reward",
                                      "learning.readings.evaporation": "all-but-taken"}, 3, 1),
    "p_u=sum-capped": ({"learning.readings.p_u": "sum-capped"}, 3, 1),
    "p_u=max": ({"learning.readings.p_u": "max"}, 3, 1),
    "draw=greedy": ({"learning.readings.draw": "greedy"}, 3, 1),
    "memorized_states=transition-targets": ({"learning.readings.memorized_states": "transition-targets"}, 3, 1),
    "memorized_state_weight=incoming": ({"learning.readings.memorized_state_weight": "incoming"}, 3, 1),
    "own_transitions_six=true": ({"learning.readings.own_transitions_six": True}, 3, 1),
    "own_transitions_five=false": ({"learning.readings.own_transitions_five": False}, 3, 1),
    "five_legged_start=from-initial": ({"learning.readings.five_legged_start": "from-initial"}, 3, 1),
    "fall_distributes_reward=true": ({"learning.readings.fall_distributes_reward": True}, 3, 1),
    "history_at_reset=keep": ({"learning.readings.history_at_reset": "keep"}, 3, 1),
    "landing_rule=touchdown-only": ({"robot.landing_rule": "touchdown-only"}, 3, 1),
    "landing_rule=section2-sentence": ({"robot.landing_rule": "section2-sentence"}, 3, 1),
    "deficient leg 1": ({"experiment.epochs.E.deficient_legs": [1]}, 3, 1),
    "constants": ({"learning.utilities.evaporation": 0.8, "learning.utilities.learning_rate": 0.9,
                   "learning.selection.memorized_state_probability": 0.7,
                   "learning.fsg.lift_probability": [0.1, 0.2, 0.3, 0.4, 0.5]}, 3, 1),
}


def _digest(lines) -> str:
    h = hashlib.sha256()
    for line in lines:
        h.update(repr(line).encode())
        h.update(b"\n")
    return h.hexdigest()


@lru_cache(maxsize=None)
def _setup(name):
    return setup_with(CASES[name][0])


def compute(name: str) -> dict:
    overrides, n, n_events = CASES[name]
    setup = _setup(name)
    out = []
    for i, seed in enumerate(episode_seeds(RUN_SEED, n)):
        events, trace = ([], []) if i < n_events else (None, None)
        sink = (lambda kind, **f: events.append((kind, sorted(f.items())))) if events is not None else None
        records = run_episode(setup, seed, i, sink=sink, trace=trace)
        entry = {"steps": len(records), "last": records[-1].next,
                 "records": _digest(dataclasses.astuple(r) for r in records)}
        if events is not None:
            entry["events"] = _digest(events)
            entry["trace"] = _digest(trace)
        out.append(entry)
    return {"overrides": overrides, "episodes": out}


def load_golden() -> dict:
    return json.loads(GOLDEN.read_text())


@pytest.mark.parametrize("name", list(CASES))
def test_trajectories_match_the_golden_record(name):
    golden = load_golden()
    assert name in golden, f"no golden record for {name!r}: run {Path(__file__).name} --record"
    want = golden[name]
    got = compute(name)
    assert got["overrides"] == want["overrides"]
    for i, (g, w) in enumerate(zip(got["episodes"], want["episodes"], strict=True)):
        assert g == w, f"{name}: episode {i} differs from the golden trajectory"


def test_the_golden_record_is_not_trivial():
    # the episodes really differ from each other, so a digest would notice a change
    golden = load_golden()["table1"]["episodes"]
    assert len({e["records"] for e in golden}) == len(golden)


if __name__ == "__main__":
    if "--record" not in sys.argv:
        sys.exit("usage: test_batch_golden.py --record")
    GOLDEN.parent.mkdir(exist_ok=True)
    GOLDEN.write_text(json.dumps({name: compute(name) for name in CASES}, indent=1) + "\n")
    print(f"wrote {GOLDEN}")
