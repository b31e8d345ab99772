"""Figure of one episode in the style of the paper's Fig. 4, panels (a)-(g) (matplotlib, Agg, imported lazily).

(a) reward per step, (b) its average over the last ten steps, (c) stability margin, (d) its average,
(e) memorized states, (f) average utilization of memorized transitions or states (the fraction of the
last ten steps taken from the table), (g) the speed actually used. Attempts after a fall are not
steps and do not appear (section 6).
"""

from __future__ import annotations

from pathlib import Path

from fggrl.episode import StepRecord
from fggrl.runtime.summary import WINDOW, rolling_mean

MEMORIZED = ("memorized-transition", "memorized-state")


def fig4(records: list[StepRecord], epochs, path: Path | str, title: str = "") -> Path:
    """Write the figure of ``records`` to ``path`` (PNG); ``epochs`` mark the epoch boundaries."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    steps = [r.step for r in records]
    used = [1.0 if r.source in MEMORIZED else 0.0 for r in records]
    panels = [
        ("(a) reward", [r.reward for r in records]),
        (f"(b) avg reward, last {WINDOW}", rolling_mean([r.reward for r in records])),
        ("(c) margin (cm)", [r.margin for r in records]),
        (f"(d) avg margin, last {WINDOW} (cm)", rolling_mean([r.margin for r in records])),
        ("(e) memorized states", [r.memorized_states for r in records]),
        (f"(f) avg utilization, last {WINDOW}", rolling_mean(used)),
        ("(g) speed (units/iteration)", [r.v_used for r in records]),
    ]
    fig = Figure(figsize=(8, 13))  # a fixed layout: the constrained one would double the time
    FigureCanvasAgg(fig)
    axes = fig.subplots(len(panels), 1, sharex=True)
    fig.subplots_adjust(left=0.1, right=0.98, top=0.95, bottom=0.04, hspace=0.12)
    for ax, (label, ys) in zip(axes, panels):
        ax.plot(steps, [float("nan") if y is None else y for y in ys], linewidth=0.8,
                drawstyle="steps-post" if ax is axes[-1] else "default")
        ax.set_ylabel(label, fontsize=8)
        ax.tick_params(labelsize=7)
        for e in epochs:
            ax.axvline(e.first_step - 0.5, color="0.7", linewidth=0.6)
    for e in epochs:
        axes[0].text(e.first_step + e.steps / 2, 1.02, e.name, transform=axes[0].get_xaxis_transform(),
                     ha="center", fontsize=8)
    axes[-1].set_xlabel("step")
    if title:
        fig.suptitle(title, fontsize=9)
    path = Path(path)
    fig.savefig(path, dpi=100)
    return path
