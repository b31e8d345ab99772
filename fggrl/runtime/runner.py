"""One episode of an experiment on a backend, through the supervisor (docs/design.md section 5).

The runner walks the experiment's steps: at each epoch change it tells the backend which legs are
deficient (a simulated failure) and the supervisor the epoch's commands; then the supervisor takes
the step. On Ctrl-C, SIGTERM, SIGHUP (fggrl.signals) or a fault it halts the supervisor (the robot's
safe stop) and re-raises.
"""

from __future__ import annotations

from typing import Callable

from fggrl.backends.base import RobotBackend
from fggrl.episode import Setup, StepRecord
from fggrl.runtime.recorder import Recorder
from fggrl.runtime.supervisor import Supervisor
from fggrl.signals import describe, raise_if_stopped


def run_episode(setup: Setup, seed, *, backend: RobotBackend | None = None, recorder: Recorder | None = None,
                steps: int | None = None, episode: int = 0, machines=None,
                progress: Callable[[int, int], None] | None = None) -> list[StepRecord]:
    """The StepRecords of one episode; every event goes to ``recorder`` when one is given."""
    if backend is None:
        from fggrl.backends.sim import SimBackend

        backend = SimBackend(setup.tables, events=recorder)
    clock = recorder.at if recorder is not None else (lambda step: None)
    if machines is None:
        from fggrl.runtime.models import load_machines

        machines = load_machines()
    sup = Supervisor(setup, backend, seed, episode=episode, emit=recorder, machines=machines)
    exp = setup.experiment
    n = steps or exp.total_steps
    try:
        sup.begin()
        current = None
        for step in range(1, n + 1):
            raise_if_stopped()  # a stop signal that a library swallowed is taken here, at the latest
            clock(step)
            epoch = exp.epoch_at(step)
            if epoch is not current:
                current = epoch
                backend.set_deficient(epoch.deficient_legs)  # only a simulated robot can fail a leg
                sup.new_epoch(epoch)
            sup.take_step(step)
            if progress is not None:
                progress(step, n)
        clock(n + 1)
        sup.end()
    except BaseException as exc:
        if sup.state not in sup.spec.final:
            reason = f"stopped by {describe(exc)[0]}" if isinstance(exc, KeyboardInterrupt) \
                else f"{type(exc).__name__}: {exc}"
            try:
                sup.abort(reason)
            except Exception:  # the halt is best effort: the original error is what matters
                pass
        raise
    return sup.records
