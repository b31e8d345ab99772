"""Every event of a run to the MCAP log (fggrl.log), stamped by a deterministic logical clock.

An event's log time is ``step * 1 s + its number within the step`` (ns), so two runs with one seed
write identical message streams; wall time goes only into the /fggrl/run events. The run's specs and
machine definitions go into the file's metadata and attachments, so the file alone reproduces it.
"""

from __future__ import annotations

from pathlib import Path

from fggrl.log import topics

STEP_NS = 1_000_000_000
TOML = "application/toml"


class Recorder:
    """The ``emit(topic, message)`` of a run: writes to ``writer`` (``.write(topic, message, log_time_ns)``).

    The writer may be given later (``recorder.writer = ...``), before the first event.
    """

    def __init__(self, writer=None):
        self.writer = writer
        self.step = self.seq = self.count = 0

    def at(self, step: int) -> None:
        """Events from now on belong to ``step`` (0 before the first step)."""
        if step != self.step:
            self.step, self.seq = step, 0

    def __call__(self, topic: str, message: dict) -> None:
        self.writer.write(topic, message, self.step * STEP_NS + self.seq)
        self.seq += 1
        self.count += 1


class MemoryWriter:
    """A writer that keeps ``(topic, log_time_ns, message)`` in a list (tests, benchmarks)."""

    def __init__(self):
        self.messages: list[tuple[str, int, dict]] = []

    def write(self, topic: str, message: dict, log_time_ns: int) -> None:
        self.messages.append((topic, log_time_ns, message))


def run_texts(setup, machines) -> dict[str, str]:
    """The TOML texts that reproduce a run, by metadata key (``spec.<name>``, fggrl.log.topics)."""
    texts = {f"spec.{name}": text for name, text in setup.texts().items()}
    for spec in machines:
        texts[f"spec.machine.{spec.name}"] = spec.text
    return texts


def machines_from_metadata(metadata: dict[str, str], origin: str = "log"):
    """The leg and supervisor machines a log stores (``spec.machine.leg``, ``spec.machine.supervisor``)."""
    from fggrl.runtime.leg import LEG
    from fggrl.runtime.machines import machine_from_text
    from fggrl.runtime.supervisor import SUPERVISOR

    return tuple(machine_from_text(metadata[f"spec.machine.{r.model}"], f"{origin} spec.machine.{r.model}", r)
                 for r in (LEG, SUPERVISOR))


def open_log(path: Path, setup, machines, *, seed, command: str, backend: str = "sim"):
    """A LogWriter for a run at ``path``, holding the specs, machines, seed, backend and (by the writer) version."""
    from fggrl.log import LogWriter

    texts = run_texts(setup, machines)
    writer = LogWriter(path, metadata={"seed": str(seed), "command": command, "backend": backend, **texts})
    for key, text in texts.items():
        writer.attach(key.removeprefix("spec.") + ".toml", text.encode(), TOML)
    return writer


def run_event(emit, event: str, detail: str) -> None:
    emit(topics.RUN, {"event": event, "detail": detail})


