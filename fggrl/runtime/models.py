"""The machines' models and their registries, and the machines a run or a study is given: loaded,
proved (fggrl.runtime.machines) and compiled (fggrl.runtime.compile) in one call.

This module sits on top of the runtime: it knows the leg and supervisor models (fggrl.runtime.leg,
fggrl.runtime.supervisor) and the loader, which know nothing of it.
"""

from __future__ import annotations

from pathlib import Path

from fggrl.errors import SpecError, UsageError
from fggrl.runtime.compile import CompiledMachines, compile_machines
from fggrl.runtime.leg import LEG
from fggrl.runtime.machines import MachineSpec, default_machines
from fggrl.runtime.machines import load_machine as _load_machine
from fggrl.runtime.machines import machine_from_text as _machine_from_text
from fggrl.runtime.registry import Registry
from fggrl.runtime.supervisor import SUPERVISOR
from fggrl.specs.paths import user_path


def registries() -> dict[str, Registry]:
    """Every machine model's registry, by model name."""
    return {r.model: r for r in (LEG, SUPERVISOR)}


def load_machine(path, registry: Registry | None = None) -> MachineSpec:
    """A machine file, loaded and proved against ``registry`` or the one its ``machine.model`` names."""
    return _load_machine(path, registry or registries())


def machine_from_text(text: str, where: str, registry: Registry | None = None) -> MachineSpec:
    """A machine definition that is not a file (one stored in a log); ``where`` names it."""
    return _machine_from_text(text, where, registry or registries())


def load_machines(leg=None, supervisor=None) -> tuple[MachineSpec, MachineSpec]:
    """The leg and supervisor machines (default: machines/leg.toml, machines/supervisor.toml), loaded,
    proved and compiled: a machine the compiled interpreter cannot run is refused here, at load."""
    leg_path, sup_path = default_machines()
    machines = load_machine(leg or leg_path, LEG), load_machine(supervisor or sup_path, SUPERVISOR)
    compiled(machines)
    return machines


def load_machine_folder(folder) -> tuple[MachineSpec, MachineSpec]:
    """The machines of a ``--machines`` folder (it holds leg.toml and supervisor.toml)."""
    path = user_path(folder)
    if not path.exists():
        raise UsageError(f"--machines {folder}: no such folder")
    if not path.is_dir():
        raise SpecError(path, "", "is a file: --machines names a folder holding leg.toml and supervisor.toml")
    return load_machines(Path(path) / "leg.toml", Path(path) / "supervisor.toml")


_COMPILED: dict[tuple, CompiledMachines] = {}


def compiled(machines: tuple[MachineSpec, MachineSpec] | None = None) -> CompiledMachines:
    """``machines`` (default: the shipped ones) compiled for the interpreter, once per process and text."""
    if machines is None:
        machines = load_machines()
    key = tuple((m.path, m.text) for m in machines)
    out = _COMPILED.get(key)
    if out is None:
        out = _COMPILED[key] = compile_machines(*machines)
    return out
