"""The fall-rate curve of ``fggrl physics compare --plot``: fall rate by model margin, with its 95 % band.

One line per comparison (standing still, transitions), its 95 % Wilson interval shaded, the 50 % level
and the model's minimum margin (section 2) marked; the rows with no support on one side are left out
(they have no margin). Matplotlib (Agg), imported lazily.
"""

from __future__ import annotations

from pathlib import Path


def fall_rate_plot(curves: dict, path: Path | str, title: str = "") -> Path:
    """Write the curves ``{label: Comparison}`` to ``path`` (PNG)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 4.5))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    min_margin = None
    for label, comparison in curves.items():
        rows = sorted((r for r in comparison.rows if r.margin is not None), key=lambda r: r.margin)
        ms = [r.margin for r in rows]
        line, = ax.plot(ms, [100 * r.rate for r in rows], marker="o", markersize=3, label=label)
        ax.fill_between(ms, [100 * r.ci95[0] for r in rows], [100 * r.ci95[1] for r in rows],
                        color=line.get_color(), alpha=0.2, linewidth=0)
        cross = comparison.crossing(0.5)["margin_cm"]
        if cross is not None:
            ax.axvline(cross, color=line.get_color(), linestyle=":", linewidth=1,
                       label=f"{label}: 50 % fell at {cross:.2f} cm")
        min_margin = comparison.min_margin_cm
    ax.axhline(50, color="grey", linewidth=0.8, linestyle="--", label="50 % fell")
    if min_margin is not None:
        ax.axvline(min_margin, color="black", linewidth=0.8, label=f"model's minimum margin ({min_margin:g} cm)")
    ax.set_xlim(-4, 8)
    ax.set_ylim(-2, 102)
    ax.set_xlabel("model stability margin (cm, section 2)")
    ax.set_ylabel("fell in physics (%), 95 % Wilson band")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout(rect=(0, 0.03, 1, 0.95))
    from fggrl.figures import save_png

    return save_png(fig, path, title, dpi=100)  # title, the command that made it, written whole or not at all


def gaits_plot(rows: list[dict], path: Path | str, title: str = "") -> Path:
    """``physics gaits --plot``: speed, cost of transport and fall rate by gait, each with its 95 % interval."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 6.5))
    FigureCanvasAgg(fig)
    names = [f"{r['gait']} (v={r['speed']})" for r in rows]
    ys = range(len(rows))
    panels = (("cm_per_s", "speed (cm/s)", 1), ("cost_of_transport", "cost of transport (work / m g d)", 1),
              ("fall_rate", "fell (% of iterations), 95 % Wilson", 100))
    for k, (key, label, scale) in enumerate(panels, start=1):
        ax = fig.add_subplot(3, 1, k)
        for y, r in zip(ys, rows):
            d = r[key]
            m = d["rate"] if key == "fall_rate" else d["mean"]
            if m is None:
                continue
            lo, hi = d["ci95"]
            ax.barh(y, m * scale, color="C0" if key != "fall_rate" else "C3", alpha=0.7)
            ax.errorbar(m * scale, y, xerr=[[max(0.0, (m - lo) * scale)], [max(0.0, (hi - m) * scale)]],
                        color="black", capsize=2, linewidth=0.8)
        ax.set_yticks(list(ys), names, fontsize=7)
        ax.invert_yaxis()
        ax.set_xlabel(label, fontsize=8)
        ax.grid(alpha=0.3, axis="x")
    fig.tight_layout(rect=(0, 0.03, 1, 0.95))
    from fggrl.figures import save_png

    return save_png(fig, path, title, dpi=100)


__all__ = ["fall_rate_plot", "gaits_plot"]
