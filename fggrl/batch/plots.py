"""The figures a researcher would otherwise draw by hand from a Monte Carlo run or a sweep.

- success rate per epoch with 95% Wilson bars, the paper's rate beside it (section 6);
- the distribution of the step at which a five-legged cycle is established (fggrl.batch.summary);
- a sweep: success per point and epoch, with bars, against the paper.
matplotlib is imported lazily with the Agg backend, so nothing here needs a display.
"""

from __future__ import annotations

from pathlib import Path

from fggrl.figures import save_png


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _bars(ax, names, rates, cis, paper, label):
    import numpy as np

    x = np.arange(len(names))
    lo = [max(0.0, r - c[0]) for r, c in zip(rates, cis)]
    hi = [max(0.0, c[1] - r) for r, c in zip(rates, cis)]
    ax.bar(x - 0.2, rates, 0.4, yerr=[lo, hi], capsize=4, label=label, color="tab:blue")
    if paper:
        ax.bar(x + 0.2, [paper.get(n, float("nan")) for n in names], 0.4, label="paper (section 6)",
               color="tab:gray")
    ax.set_xticks(x, names)
    ax.set_ylim(0, 1.25)
    ax.set_yticks([0, 0.2, 0.4, 0.6, 0.8, 1.0])
    ax.set_xlabel("epoch judged by section 6 (all: A, C and E together)")
    ax.set_ylabel("success rate (fraction of episodes)")
    ax.legend(loc="upper center", ncol=2, fontsize=8)


def success_plot(mc, path: str | Path) -> Path:
    """Success rate per epoch (and all) with 95% Wilson intervals, beside the paper's rates."""
    plt = _pyplot()
    counts, ci = mc.counts(), mc.intervals()
    names = mc.names
    fig, ax = plt.subplots(figsize=(6, 4))
    _bars(ax, names, [counts[k] / mc.episodes for k in names], [ci[k] for k in names], mc.paper_rates(),
          f"{mc.episodes} episodes, seed {mc.seed}")
    title = f"{mc.setup.experiment.name}: success per epoch, {mc.episodes} episodes (bars: 95% Wilson)"
    fig.tight_layout(rect=(0, 0.03, 1, 0.95))
    save_png(fig, path, title, dpi=120)
    plt.close(fig)
    return Path(path)


def cycle_step_plot(mc, path: str | Path) -> Path:
    """Histogram of the step (within the five-legged epoch) at which a cycle is established."""
    plt = _pyplot()
    five = [e for e in mc.setup.experiment.criteria if e.success.kind != "margin-above"]
    fig, axes = plt.subplots(1, max(1, len(five)), figsize=(6 * max(1, len(five)), 4), squeeze=False)
    for ax, e in zip(axes[0], five):
        cyc = sorted(mc.tally.epochs[e.name].cycle_steps.elements())
        run = sorted(mc.tally.epochs[e.name].clean_run_steps.elements())
        bins = range(1, e.steps + 2, max(1, e.steps // 25))
        ax.hist(run, bins=bins, histtype="step", color="tab:gray",
                label=f"first of ten clean steps: {len(run)} of {mc.episodes} episodes "
                      f"({mc.episodes - len(run)} never)")
        ax.hist(cyc, bins=bins, alpha=0.7, color="tab:blue",
                label=f"a cycle kept to the end: {len(cyc)} of {mc.episodes} episodes "
                      f"({mc.episodes - len(cyc)} never)")
        ax.set_xlabel(f"step of epoch {e.name} at which it is established (1 = step {e.first_step} of the run)")
        ax.set_ylabel("episodes (count)")
        ax.yaxis.get_major_locator().set_params(integer=True)
        ax.set_title(f"epoch {e.name}: when the five-legged walk is established", fontsize=10)
        ax.legend(fontsize=8)
    title = f"{mc.setup.experiment.name}: {mc.episodes} episodes, seed {mc.seed}"
    fig.tight_layout(rect=(0, 0.03, 1, 0.95))
    save_png(fig, path, title, dpi=120)
    plt.close(fig)
    return Path(path)


def sweep_plot(rows: list[dict], names: list[str], paper: dict, path: str | Path, title: str = "sweep") -> Path:
    """One row per sweep point: success rate per epoch with 95% bars; the paper as vertical lines.

    Each row is named by what it changes from the shipped specs (``key=value``, or the point's name)."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(names), figsize=(3.2 * len(names), 0.32 * len(rows) + 1.5),
                             sharey=True, squeeze=False)
    y = list(range(len(rows)))[::-1]
    for ax, k in zip(axes[0], names):
        rates = [r[f"{k}_rate"] for r in rows]
        err = [[max(0.0, r[f"{k}_rate"] - r[f"{k}_lo"]) for r in rows],
               [max(0.0, r[f"{k}_hi"] - r[f"{k}_rate"]) for r in rows]]
        ax.errorbar(rates, y, xerr=err, fmt="o", ms=3, capsize=2)
        if k in paper:
            ax.axvline(paper[k], color="tab:red", lw=1, label="paper")
            ax.legend(loc="lower right", fontsize=7)
        ax.set_xlim(-0.04, 1.04)  # a rate of 0 or 1 drawn whole, its marker and bar not cut at the edge
        ax.set_xticks([0, 0.25, 0.5, 0.75, 1], ["0", "0.25", "0.5", "0.75", "1"], fontsize=7)
        ax.set_title(f"epoch {k}" if k != "all" else "A, C and E together", fontsize=9)
        ax.set_xlabel("success rate (95% Wilson)", fontsize=8)
    axes[0][0].set_yticks(y, [r["point"] for r in rows], fontsize=7)
    axes[0][0].set_ylabel("sweep point: the spec value it changes", fontsize=8)
    # margins from the widest label: what tight_layout finds, at a quarter of its cost for 36 rows
    renderer = fig.canvas.get_renderer()
    left = max((t.get_window_extent(renderer).width for t in axes[0][0].get_yticklabels()), default=0) / fig.dpi + 0.3
    width, height = fig.get_size_inches()
    fig.subplots_adjust(left=(left + 0.25) / width, right=1 - 0.2 / width, bottom=0.75 / height,
                        top=1 - 0.6 / height, wspace=0.15)
    save_png(fig, path, title, dpi=100)
    plt.close(fig)
    return Path(path)
