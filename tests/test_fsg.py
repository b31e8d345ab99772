"""Free state generation (section 3.2): always a legal successor, good at the speed; never a dead end."""

from hypothesis import given, settings
from hypothesis import strategies as st

from reference import NotGood, free_state_generation
from fggrl.model.state import INITIAL_STATE, N_STATES, encode
from fggrl.model.stepping import is_successor
from fggrl.rng import uniforms_for
from fggrl.specs.learning import FsgRestore, load_learning

import numpy as np
import pytest

FSG = load_learning().fsg


@settings(max_examples=300, deadline=None)
@given(st.integers(0, N_STATES - 1), st.sampled_from([1, 2, 3, 4]), st.integers(0, 2**32 - 1),
       st.sampled_from(list(FsgRestore)))
def test_fsg_returns_a_legal_successor_that_is_good_at_the_speed(tables, code, v, seed, restore):
    # under every reading of Step 3 (fsg_restore)
    if not tables.is_good(code, v):
        with pytest.raises(NotGood):
            free_state_generation(code, v, tables, FSG, uniforms_for(seed), restore)
        return
    q, cycles = free_state_generation(code, v, tables, FSG, uniforms_for(seed), restore)
    assert is_successor(code, q, v, tables.rule)
    assert tables.ssrn[q] and tables.is_good(q, v)
    assert cycles >= 1


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.sampled_from([1, 2, 3, 4]), st.integers(1, 40)), min_size=1, max_size=8),
       st.integers(0, 2**32 - 1))
def test_random_walks_with_speed_changes_never_dead_end(tables, schedule, seed):
    # section 4.3: slow to v = 1 while the state is not good at the commanded speed
    u = uniforms_for(seed)
    p = encode(INITIAL_STATE)
    for v_cmd, steps in schedule:
        for _ in range(steps):
            v = v_cmd if tables.is_good(p, v_cmd) else 1
            assert tables.is_good(p, v)  # never stuck: every visited state is good at v = 1
            q, _ = free_state_generation(p, v, tables, FSG, u)
            assert tables.margin[q] >= tables.robot.theorem1_bound_cm
            p = q


def test_fsg_is_seeded(tables):
    def walk(seed):
        u, p, out = uniforms_for(seed), encode(INITIAL_STATE), []
        for _ in range(50):
            p, _ = free_state_generation(p, 2, tables, FSG, u)
            out.append(p)
        return out

    assert walk(7) == walk(7) != walk(8)


def test_lift_probabilities_shape_the_gait(tables):
    # Step 2: legs are more likely to lift at rear positions; with zero lift probabilities at v = 1
    # only forced lifts (position 5) happen
    from dataclasses import replace

    no_lift = replace(FSG, lift_probability=(0.0,) * 5)
    u, p = uniforms_for(3), encode((1, 2, 3, 4, 1, 2))
    q, _ = free_state_generation(p, 1, tables, no_lift, u)
    assert q == encode((2, 3, 4, 5, 2, 3))
    assert np.isfinite(tables.margin[q])
