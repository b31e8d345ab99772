"""What one episode shows, epoch by epoch (section 6): margins, success, memory, falls, the learned cycle.

Success is the judge's (fggrl.episode.epoch_succeeded), and the margin column averages the same
steps the judge counts: steps walked without a fall. An epoch the run stopped inside (``--steps``)
is not judged: its last ten steps were never taken.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from fggrl.batch.summary import cycle_start
from fggrl.episode import Setup, StepRecord, epoch_records, epoch_succeeded, walked, walked_without_falling
from fggrl.model.state import fmt
from fggrl.specs.experiment import Epoch

WINDOW = 10  # Fig. 4: "the averages ... are calculated using the results of preceding ten steps"


@dataclass
class EpochSummary:
    epoch: Epoch
    steps: int  # steps taken in the epoch (fewer than planned if the run was cut short)
    mean_margin: float | None  # over the steps walked without a fall among the last WINDOW (as the judge counts)
    success: bool | None  # None when the epoch has no success criterion or the run stopped inside it
    memorized_states: int
    falls: int
    retries: int  # attempts after a fall, as the paper counts them ("the number of these attempts ... is 23")
    resets: int  # steps that ended at the initialisation state after failed attempts (section 5, Step 6)
    cycle: list[tuple[int, float | None]] | None  # the learned gait at the end of a five-legged epoch

    @property
    def cut_short(self) -> bool:
        """The epoch has a criterion but the run stopped before its end."""
        return self.epoch.success is not None and self.steps < self.epoch.steps


def rolling_mean(values, window: int = WINDOW) -> list[float | None]:
    """At each index, the mean of the values of the last ``window`` indices (None values skipped)."""
    out = []
    for i in range(len(values)):
        chunk = [v for v in values[max(0, i - window + 1):i + 1] if v is not None]
        out.append(sum(chunk) / len(chunk) if chunk else None)
    return out


def learned_cycle(records: list[StepRecord], margins) -> list[tuple[int, float | None]] | None:
    """The cycle of states the records end in, [(state, margin), ...], or None.

    The cycle is fggrl.batch.summary's (the one definition): clean five-legged steps to the end of the
    records, repeating one cycle at least twice; ``margins`` are the margins with the deficient legs removed.
    """
    found = cycle_start(records)
    return None if found is None else [(s, margins[s]) for s in found[1]]


def summarize(records: list[StepRecord], setup: Setup) -> list[EpochSummary]:
    """One row per epoch walked; steps past the experiment's end (``fggrl run --steps`` beyond it walk on
    under its last epoch) get a row of their own, ``E+``, never judged (no epoch of the experiment ends there)."""
    out = []
    epochs = list(setup.experiment.epochs)
    last = epochs[-1]
    beyond = sum(r.step > last.last_step for r in records)
    if beyond:
        epochs.append(replace(last, name=f"{last.name}+", first_step=last.last_step + 1, steps=beyond, success=None))
    for e in epochs:
        recs = epoch_records(records, e)
        if not recs:
            break
        margins = [r.margin for r in recs[-WINDOW:] if walked_without_falling(r) and r.margin is not None]
        out.append(EpochSummary(
            e, len(recs), sum(margins) / len(margins) if margins else None,
            epoch_succeeded(records, e, setup.learning) if e.success is not None and len(recs) == e.steps else None,
            recs[-1].memorized_states, sum(r.falls for r in recs), sum(r.attempts - 1 for r in recs),
            sum(not walked(r) for r in recs),
            learned_cycle(recs, setup.tables.margins_with_deficient(e.deficient_legs)[1]) if e.deficient_legs
            else None))
    return out


def _cm(m) -> str:
    return "-" if m is None else f"{m:g} cm"


def format_cycle(cycle, deficient) -> str:
    """``[4 3 0 4 0 X] 2 cm -> [5 4 0 5 2 X] 5.5 cm -> ... -> [4 3 0 4 0 X] 2 cm`` (the first state again)."""
    items = [f"{fmt(s, deficient=deficient)} {_cm(m)}" for s, m in cycle + cycle[:1]]
    return " -> ".join(items)


def format_summary(summaries: list[EpochSummary]) -> str:
    lines = [f"{'epoch':<6}{'steps':>10}{'v':>3}  {'margin (last ' + str(WINDOW) + ')':>18}  {'success':<8}"
             f"{'memorized':>10}{'falls':>7}{'retries':>9}{'resets':>8}"]
    for s in summaries:
        e = s.epoch
        verdict = ("cut" if s.cut_short else "-") if s.success is None else ("yes" if s.success else "no")
        margin = "-" if s.mean_margin is None else f"{s.mean_margin:.2f} cm"
        span = f"{e.first_step}-{e.first_step + s.steps - 1}"
        lines.append(f"{e.name:<6}{span:>10}{e.speed:>3}  {margin:>18}  {verdict:<8}{s.memorized_states:>10}"
                     f"{s.falls:>7}{s.retries:>9}{s.resets:>8}")
    for s in summaries:
        if s.epoch.deficient_legs:
            gait = format_cycle(s.cycle, s.epoch.deficient_legs) if s.cycle else "none (the epoch ends in no cycle)"
            lines.append(f"epoch {s.epoch.name} learned gait: {gait}")
    judged = [s for s in summaries if s.success is not None]
    if judged:
        names = ", ".join(s.epoch.name for s in judged)
        lines.append(f"success in all of {names}: {'yes' if all(s.success for s in judged) else 'no'}")
    for s in summaries:
        if s.cut_short:
            e = s.epoch
            lines.append(f"epoch {e.name} not judged: the run stopped at step {e.first_step + s.steps - 1}, "
                         f"before the epoch's end at step {e.last_step}")
    return "\n".join(lines)
