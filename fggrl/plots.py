"""Figure of one episode in the style of the paper's Fig. 4, panels (a)-(g) (matplotlib, Agg, imported lazily).

(a) reward per step, (b) its average over the last ten steps, (c) stability margin, (d) its average,
(e) memorized states, (f) average utilization of memorized transitions or states (the fraction of the
last ten steps taken from the table), (g) the speed actually used. Attempts after a fall are not
steps (section 6), so the margin panels mark them instead: a cross on each step that had falls, a
triangle on each reset to the initialisation state (Step 6 of section 5). Beside the margins go the
robot's minimum (2 cm on the Robot-EA308, section 5.1) and, over the epochs judged by their margin,
the success threshold (6 cm for A and C, section 6). The x axis spans the steps the run took.
"""

from __future__ import annotations

from pathlib import Path

from fggrl.episode import StepRecord
from fggrl.outputs import write_replacing
from fggrl.runtime.summary import WINDOW, rolling_mean

MEMORIZED = ("memorized-transition", "memorized-state")


def fig4(records: list[StepRecord], epochs, path: Path | str, title: str = "",
         min_margin_cm: float | None = None) -> Path:
    """Write the figure of ``records`` to ``path`` (PNG); ``epochs`` mark the epoch boundaries."""
    path = Path(path)
    figure = fig4_figure(records, epochs, title, min_margin_cm)
    write_replacing(path, lambda where: figure.savefig(where, dpi=100))  # never a half-written plot
    return path


def fig4_figure(records: list[StepRecord], epochs, title: str = "", min_margin_cm: float | None = None):
    """The matplotlib Figure of ``fig4``: seven panels sharing the step axis, (c) the margin."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    steps = [r.step for r in records]
    used = [1.0 if r.source in MEMORIZED else 0.0 for r in records]
    margins = [r.margin for r in records]
    panels = [
        ("(a) reward", [r.reward for r in records]),
        (f"(b) avg reward, last {WINDOW}", rolling_mean([r.reward for r in records])),
        ("(c) margin (cm)", margins),
        (f"(d) avg margin, last {WINDOW} (cm)", rolling_mean(margins)),
        ("(e) memorized states", [r.memorized_states for r in records]),
        (f"(f) avg utilization, last {WINDOW}", rolling_mean(used)),
        ("(g) speed (units/iteration)", [r.v_used for r in records]),
    ]
    first, last = (steps[0], steps[-1]) if steps else (1, 1)
    shown = [e for e in epochs if e.first_step <= last and e.last_step >= first]
    fig = Figure(figsize=(8, 13))  # a fixed layout: the constrained one would double the time
    FigureCanvasAgg(fig)
    axes = fig.subplots(len(panels), 1, sharex=True)
    fig.subplots_adjust(left=0.1, right=0.98, top=0.95, bottom=0.06, hspace=0.12)
    for ax, (label, ys) in zip(axes, panels):
        ax.plot(steps, [float("nan") if y is None else y for y in ys], linewidth=0.8,
                drawstyle="steps-post" if ax is axes[-1] else "default")
        ax.set_ylabel(label, fontsize=8)
        ax.tick_params(labelsize=7)
        for e in shown[1:]:
            ax.axvline(e.first_step - 0.5, color="0.7", linewidth=0.6)
    for ax in axes[2:4]:
        _margin_lines(ax, shown, first, last, min_margin_cm)
    _falls(axes[2], records)
    handles, labels = axes[2].get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=7, frameon=False)
    for e in shown:
        lo, hi = max(e.first_step, first), min(e.last_step, last)
        axes[0].text((lo + hi) / 2, 1.02, e.name, transform=axes[0].get_xaxis_transform(), ha="center", fontsize=8)
    axes[-1].set_xlim(first - 0.5, last + 0.5)
    axes[-1].set_xlabel("step")
    if title:
        fig.suptitle(title, fontsize=9)
    return fig


def _margin_lines(ax, epochs, first: int, last: int, min_margin_cm: float | None) -> None:
    """The robot's minimum margin across the run; each margin criterion over its epoch."""
    if min_margin_cm is not None:
        ax.axhline(min_margin_cm, color="tab:red", linewidth=0.7, linestyle=":",
                   label=f"minimum {min_margin_cm:g} cm")
    labelled = set()
    for e in epochs:
        if e.success is None or e.success.margin_cm is None:
            continue
        m = e.success.margin_cm
        ax.hlines(m, max(e.first_step, first) - 0.5, min(e.last_step, last) + 0.5, color="tab:green",
                  linewidth=0.7, linestyle="--", label=None if m in labelled else f"success {m:g} cm")
        labelled.add(m)


def _falls(ax, records: list[StepRecord]) -> None:
    """A cross on each step with falls (at its margin), a triangle on each reset."""
    fell = [r for r in records if r.falls and r.source != "reset"]
    resets = [r for r in records if r.source == "reset"]
    if fell:
        ax.scatter([r.step for r in fell], [r.margin if r.margin is not None else 0.0 for r in fell], marker="x",
                   s=14, color="tab:red", linewidths=0.8, zorder=3,
                   label=f"fell and retried ({sum(r.falls for r in fell)} falls)")
    if resets:
        ax.scatter([r.step for r in resets], [r.margin if r.margin is not None else 0.0 for r in resets],
                   marker="v", s=16, color="tab:purple", zorder=3,
                   label=f"reset to the initialisation state ({len(resets)})")
