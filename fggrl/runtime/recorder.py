"""Every event of a run to the MCAP log (fggrl.log), stamped by a logical or a wall clock.

On the logical clock (simulated runs) an event's log time is ``step * 1 s + its number within the
step`` (ns), so two runs with one seed write identical message streams; wall time goes only into the
/fggrl/run events. A robot driven in real time is logged on the wall clock instead: ns since the Unix
epoch, strictly increasing. A robot with a simulated clock (the physics robot) is logged on it (the
``simulated`` clock): ns of simulated time since the run began, as the backend reads it when the event
is emitted, strictly increasing. The log's ``clock`` metadata says which. The run's specs and machine
definitions go into the file's metadata and attachments, so the file alone reproduces it. A ``view``
(fggrl.view.scene) sees every event and adds its Foxglove messages at the event's log time.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from fggrl.log import topics

STEP_NS = 1_000_000_000
TOML = "application/toml"
RUN_CHUNK_SIZE = 1024 * 1024  # a run's log: the 3D scene repeats itself, and zstd finds it again within a chunk
CLOCKS = ("logical", "wall", "simulated")


class Recorder:
    """The ``emit(topic, message)`` of a run: writes to ``writer`` (``.write(topic, message, log_time_ns)``).

    The writer may be given later (``recorder.writer = ...``), before the first event. ``clock`` is
    "logical" or "wall"; ``view(topic, message, ns)`` returns more ``(topic, message)`` to log at ``ns``.
    """

    def __init__(self, writer=None, *, clock: str = "logical", view=None, simulated=None):
        if clock not in CLOCKS:
            raise ValueError(f"clock must be one of {CLOCKS}, not {clock!r}")
        self.writer, self.clock, self.view = writer, clock, view
        self.simulated = simulated  # () -> ns: the backend's simulated clock, for clock = "simulated"
        self.step = self.seq = self.count = 0
        self._last_ns = 0

    def at(self, step: int) -> None:
        """Events from now on belong to ``step`` (0 before the first step)."""
        if step != self.step:
            self.step, self.seq = step, 0

    def __call__(self, topic: str, message: dict) -> None:
        if self.clock == "wall":
            ns = self._last_ns = max(time.time_ns(), self._last_ns + 1)
        elif self.clock == "simulated":
            ns = self._last_ns = max(self.simulated(), self._last_ns + 1)
        else:
            ns = self.step * STEP_NS + self.seq
        drawn = self._draw(topic, message, ns)
        if topic == topics.RUN and message.get("event") != "start":  # end, interrupted, fault: the log's last
            self._write_drawn(drawn, ns)
            self.writer.write(topic, message, ns)
        else:
            self.writer.write(topic, message, ns)
            self._write_drawn(drawn, ns)
        self.seq += 1
        self.count += 1

    def _draw(self, topic: str, message: dict, ns: int) -> list:
        if self.view is None:
            return []
        try:
            return list(self.view(topic, message, ns))
        except Exception as e:  # the scene is for the eyes only: it must never stop a robot
            self.view = None
            print(f"warning: the 3D scene stopped at step {self.step} ({type(e).__name__}: {e}); "
                  "the run goes on without it", file=sys.stderr)
            return []

    def _write_drawn(self, drawn: list, ns: int) -> None:
        for view_topic, view_message in drawn:
            self.writer.write(view_topic, view_message, ns)
            self.count += 1  # every message of the log, as check and replay count them


class MemoryWriter:
    """A writer that keeps ``(topic, log_time_ns, message)`` in a list (tests, benchmarks).

    Messages given encoded (the 3D scene's) are kept decoded, as a log reader would give them.
    """

    def __init__(self):
        self.messages: list[tuple[str, int, dict]] = []

    def write(self, topic: str, message: dict, log_time_ns: int) -> None:
        self.messages.append((topic, log_time_ns, json.loads(message) if isinstance(message, str) else message))


def run_texts(setup, machines) -> dict[str, str]:
    """The TOML texts that reproduce a run, by metadata key (``spec.<name>``, fggrl.log.topics)."""
    texts = {f"spec.{name}": text for name, text in setup.texts().items()}
    for spec in machines:
        texts[f"spec.machine.{spec.name}"] = spec.text
    return texts


def machines_from_metadata(metadata: dict[str, str], origin: str = "log"):
    """The leg and supervisor machines a log stores (``spec.machine.leg``, ``spec.machine.supervisor``)."""
    from fggrl.runtime.leg import LEG
    from fggrl.runtime.models import machine_from_text
    from fggrl.runtime.supervisor import SUPERVISOR

    return tuple(machine_from_text(metadata[f"spec.machine.{r.model}"], f"{origin} spec.machine.{r.model}", r)
                 for r in (LEG, SUPERVISOR))


def open_log(path: Path, setup, machines, *, seed, command: str, backend: str = "sim", clock: str = "logical",
             chunk_size: int = RUN_CHUNK_SIZE):
    """A LogWriter for a run at ``path``: specs, machines, seed, backend, clock and (by the writer) version."""
    from fggrl.log import LogWriter

    texts = run_texts(setup, machines)
    writer = LogWriter(path, metadata={"seed": str(seed), "command": command, "backend": backend, "clock": clock,
                                       **texts}, chunk_size=chunk_size)
    for key, text in texts.items():
        writer.attach(key.removeprefix("spec.") + ".toml", text.encode(), TOML)
    return writer


def run_event(emit, event: str, detail: str) -> None:
    emit(topics.RUN, {"event": event, "detail": detail})


