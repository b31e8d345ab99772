"""Figure of one episode in the style of the paper's Fig. 4, panels (a)-(g) (matplotlib, Agg, imported lazily).

(a) reward per step (Eq. 1 on six legs, Eq. 5 on five: each epoch's label says which it used), (b) its
average over the last ten steps, (c) stability margin, (d) its average,
(e) memorized states, (f) average utilization of memorized transitions or states (the fraction of the
last ten steps taken from the table), (g) the speed actually used. Attempts after a fall are not
steps (section 6), so the margin panels mark them instead: a cross on each step that had falls, a
triangle on each reset to the initialisation state (Step 6 of section 5), counted as the summary table
counts them (falls = retries + resets). A panel whose value never changes gets a range of its own around
it, not matplotlib's +-4 %; counts and speeds get whole-number ticks. Beside the margins go the
robot's minimum (2 cm on the Robot-EA308, section 5.1) and, over the epochs judged by their margin,
the success threshold (6 cm for A and C, section 6). The x axis spans the steps the run took.
"""

from __future__ import annotations

from pathlib import Path

from fggrl.episode import StepRecord
from fggrl.runtime.summary import WINDOW, rolling_mean

MEMORIZED = ("memorized-transition", "memorized-state")


REWARDS = {"six": "Eq. 1", "five": "Eq. 5"}  # the reward of a step walked on six legs (4.1), on five (5)


def fig4(records: list[StepRecord], epochs, path: Path | str, title: str = "",
         min_margin_cm: float | None = None, five_reward: str = REWARDS["five"]) -> Path:
    """Write the figure of ``records`` to ``path`` (PNG); ``epochs`` mark the epoch boundaries; ``five_reward``
    names the reward of a five-legged step (the reading ``five_legged_reward``)."""
    from fggrl.figures import save_png

    fig = fig4_figure(records, epochs, title, min_margin_cm, five_reward)
    return save_png(fig, path, fig.get_suptitle(), dpi=100)


def fig4_figure(records: list[StepRecord], epochs, title: str = "", min_margin_cm: float | None = None,
                five_reward: str = REWARDS["five"]):
    """The matplotlib Figure of ``fig4``: seven panels sharing the step axis, (c) the margin."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    steps = [r.step for r in records]
    used = [1.0 if r.source in MEMORIZED else 0.0 for r in records]
    margins = [r.margin for r in records]
    panels = [
        ("(a) reward\n(equation above)", [r.reward for r in records]),
        (f"(b) avg reward, last {WINDOW}", rolling_mean([r.reward for r in records])),
        ("(c) margin (cm)", margins),
        (f"(d) avg margin, last {WINDOW} (cm)", rolling_mean(margins)),
        ("(e) memorized states\n(count)", [r.memorized_states for r in records]),
        (f"(f) avg utilization,\nlast {WINDOW} (fraction)", rolling_mean(used)),
        ("(g) speed\n(units/iteration)", [r.v_used for r in records]),
    ]
    first, last = (steps[0], steps[-1]) if steps else (1, 1)
    shown = [e for e in epochs if e.first_step <= last and e.last_step >= first]
    fig = Figure(figsize=(8, 13))  # a fixed layout: the constrained one would double the time
    FigureCanvasAgg(fig)
    axes = fig.subplots(len(panels), 1, sharex=True)
    fig.subplots_adjust(left=0.1, right=0.98, top=0.95, bottom=0.06, hspace=0.12)
    for ax, (label, ys) in zip(axes, panels):
        values = [float("nan") if y is None else y for y in ys]
        ax.plot(steps, values, linewidth=0.8, drawstyle="steps-post" if ax is axes[-1] else "default")
        ax.set_ylabel(label, fontsize=8)
        ax.tick_params(labelsize=7)
        _range(ax, values, whole=ax in (axes[4], axes[6]))
        for e in shown[1:]:
            ax.axvline(e.first_step - 0.5, color="0.7", linewidth=0.6)
    for ax in axes[2:4]:
        _margin_lines(ax, shown, first, last, min_margin_cm)
    _falls(axes[2], records)
    handles, labels = axes[2].get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="lower center", bbox_to_anchor=(0.5, 0.008), ncol=2, fontsize=7,
                   frameon=False, title=_fall_totals(records), title_fontsize=7)  # clear of the command at the foot
    names = {**REWARDS, "five": five_reward}
    for e in shown:
        lo, hi = max(e.first_step, first), min(e.last_step, last)
        used = [names[legs] for legs in ("six", "five") if any(r.legs == legs for r in records if r.epoch == e.name)]
        axes[0].text((lo + hi) / 2, 1.02, f"{e.name}: {', then '.join(used)}" if used else e.name,
                     transform=axes[0].get_xaxis_transform(), ha="center", fontsize=8)
    axes[-1].set_xlim(first - 0.5, last + 0.5)
    fig.subplots_adjust(bottom=0.085 if handles else 0.06)
    axes[-1].set_xlabel("step (one iteration of the robot, section 5)")
    fig.suptitle(f"One episode, as the paper's Fig. 4{': ' + title if title else ''}", fontsize=9)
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


def _range(ax, values: list[float], whole: bool) -> None:
    """A constant panel gets a range around its value (matplotlib's own would be +-4 %, e.g. 0.96 to 1.04)."""
    from matplotlib.ticker import MaxNLocator

    seen = [v for v in values if v == v]
    if whole:
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    if seen and max(seen) == min(seen):
        v = seen[0]
        ax.set_ylim(v - 1, v + 1)


def _fall_totals(records: list[StepRecord]) -> str:
    """The summary table's three columns over the run: each fall was retried or ended the step in a reset."""
    falls = sum(r.falls for r in records)
    retries = sum(r.attempts - 1 for r in records)
    resets = sum(r.source == "reset" for r in records)
    return f"over the run, as the summary: {falls} falls = {retries} retries + {resets} resets"


def _falls(ax, records: list[StepRecord]) -> None:
    """A cross on each step walked after falls (at its margin), a triangle on each reset."""
    fell = [r for r in records if r.falls and r.source != "reset"]
    resets = [r for r in records if r.source == "reset"]
    if fell:
        ax.scatter([r.step for r in fell], [r.margin if r.margin is not None else 0.0 for r in fell], marker="x",
                   s=14, color="tab:red", linewidths=0.8, zorder=3,
                   label=f"walked at a retry: {len(fell)} steps ({sum(r.falls for r in fell)} falls before them)")
    if resets:
        ax.scatter([r.step for r in resets], [r.margin if r.margin is not None else 0.0 for r in resets],
                   marker="v", s=16, color="tab:purple", zorder=3,
                   label=f"reset to the initialisation state after its falls: {len(resets)} "
                         f"({sum(r.falls for r in resets)} falls)")
