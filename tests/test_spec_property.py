"""Property (issue 11): whatever TOML every loader is fed -- random documents, random mutations of the
shipped specs -- it returns a valid spec or raises a one-line SpecError naming the file, within a bounded amount of work
(counted in lines run, tests/work.py: a loaded machine slows a load, never lengthens it); never another
exception, never a hang."""

import functools
import json
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fggrl.errors import SpecError
from fggrl.specs.paths import MACHINES_DIR, SPECS_DIR
from fggrl.specs.schema import read_toml
from work import lines_run


def _loaders():
    from fggrl.batch.sweep import load_sweep
    from fggrl.hardware import load_hardware
    from fggrl.hardware.spec import load_physics
    from fggrl.runtime.models import load_machine
    from fggrl.specs.experiment import load_experiment
    from fggrl.specs.learning import load_learning
    from fggrl.specs.robot import load_robot

    return {"robot": (load_robot, SPECS_DIR / "ea308.toml"),
            "learning": (load_learning, SPECS_DIR / "learning.toml"),
            "experiment": (load_experiment, SPECS_DIR / "experiments" / "paper-table1.toml"),
            "hardware": (load_hardware, SPECS_DIR / "ea308-hardware.toml"),
            "physics": (load_physics, SPECS_DIR / "ea308-hardware.toml"),
            "sweep": (load_sweep, SPECS_DIR / "sweeps" / "paper-readings.toml"),
            "leg-machine": (load_machine, MACHINES_DIR / "leg.toml"),
            "supervisor-machine": (load_machine, MACHINES_DIR / "supervisor.toml")}


LOADERS = _loaders()

# --- TOML values and a writer for them -------------------------------------------------------------

KEYS = st.sampled_from(["name", "steps", "speed", "legs", "number", "x_cm", "history", "trigger", "source", "dest",
                        "machine", "epochs", "fsg", "A", "", "é", "a.b"]) | st.text(max_size=6)
SCALARS = (st.booleans() | st.integers(-2**70, 2**70) | st.sampled_from([10 ** 400, -(10 ** 400), 2 ** 63])
           | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=12)
           | st.sampled_from(["*", "ready", "idle", "0", "five.attempt", "halt", "step", "/dev/zero", "..", "nan"]))
VALUES = st.recursive(SCALARS, lambda inner: st.lists(inner, max_size=4) | st.dictionaries(KEYS, inner, max_size=4),
                      max_leaves=12)
DOCS = st.dictionaries(KEYS, VALUES, max_size=6)


def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return "{" + ", ".join(f"{json.dumps(k)} = {toml_value(x)}" for k, x in v.items()) + "}"


def toml_doc(doc: dict) -> str:
    return "".join(f"{json.dumps(k)} = {toml_value(v)}\n" for k, v in doc.items())


# --- mutations of a valid spec -----------------------------------------------------------------------

def _paths(node, prefix=()):
    yield prefix
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for k, v in items:
        yield from _paths(v, prefix + (k,))


@st.composite
def mutated(draw, original: dict):
    doc = json.loads(json.dumps(original, allow_nan=True))
    for _ in range(draw(st.integers(1, 3))):
        paths = [p for p in _paths(doc) if p]
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = doc
        for k in path[:-1]:
            parent = parent[k]
        key = path[-1]
        how = draw(st.sampled_from(["replace", "delete", "add", "duplicate"]))
        if how == "replace":
            parent[key] = draw(VALUES)
        elif how == "delete":
            del parent[key]
        elif how == "add" and isinstance(parent, dict):
            parent[draw(KEYS)] = draw(VALUES)
        elif how == "duplicate" and isinstance(parent, list):
            parent.append(json.loads(json.dumps(parent[key], allow_nan=True)))
    return doc


ORIGINALS = {kind: read_toml(path) for kind, (_, path) in LOADERS.items()}


BUDGET = 20  # times the lines the shipped spec of the kind takes to load, at least 100,000


def load_within_a_budget(kind: str, folder, text: str):
    """Write ``text`` where the shipped spec of ``kind`` would sit beside its neighbours, and load it."""
    load, shipped = LOADERS[kind]
    path = folder / shipped.name
    path.write_text(text)

    def attempt():
        try:
            load(path)
        except SpecError as exc:
            msg = str(exc)
            assert msg.startswith(str(path)) and "\n" not in msg, msg

    lines_run(attempt, limit=max(100_000, BUDGET * shipped_lines(kind)))


@functools.cache
def shipped_lines(kind: str) -> int:
    load, path = LOADERS[kind]
    return lines_run(lambda: load(path))


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("specs")


SETTINGS = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@pytest.mark.parametrize("kind", sorted(LOADERS))
@SETTINGS
@given(data=st.data())
def test_random_documents_load_or_fail_in_one_line(folder, kind, data):
    text = toml_doc(data.draw(DOCS)) if data.draw(st.booleans()) else data.draw(st.text(max_size=60))
    load_within_a_budget(kind, folder, text)


@pytest.mark.parametrize("kind", sorted(LOADERS))
@SETTINGS
@given(data=st.data())
def test_mutated_specs_load_or_fail_in_one_line(folder, kind, data):
    load_within_a_budget(kind, folder, toml_doc(data.draw(mutated(ORIGINALS[kind]))))


@pytest.mark.parametrize("kind", sorted(LOADERS))
def test_the_writer_round_trips_the_shipped_specs(folder, kind):
    """The property's writer is faithful: a shipped spec written back loads as the same spec."""
    load, shipped = LOADERS[kind]
    path = folder / f"roundtrip-{shipped.name}"
    path.write_text(toml_doc(ORIGINALS[kind]))
    assert read_toml(path) == ORIGINALS[kind]
    load(path)


def test_undotted_sweep_key_is_one_line(tmp_path):
    from fggrl.batch.sweep import load_sweep

    p = tmp_path / "sweep.toml"
    p.write_text('name = "x"\n[[vary]]\nkey = "history"\nvalues = [1]\n')
    with pytest.raises(SpecError, match="vary"):
        load_sweep(p)
