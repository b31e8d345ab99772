"""How every PNG of fggrl is saved: a title, and the command that made it, in a footnote and in the PNG's
metadata (``Command``, beside ``Title`` and ``Software``), so that a figure found in a folder says where it came
from and how to make it again."""

from __future__ import annotations

from pathlib import Path

from fggrl import __version__
from fggrl.commands import command_line
from fggrl.outputs import write_replacing


def save_png(fig, path: str | Path, title: str, dpi: int = 100, command: str | None = None) -> Path:
    """Write ``fig`` to ``path`` with ``title`` on top and ``command`` (default: the running one) at the foot."""
    command = command_line() if command is None else command
    if fig.get_suptitle() != title:
        fig.suptitle(title, fontsize=10)
    if command:
        fig.text(0.005, 0.003, command, fontsize=6, color="0.4", ha="left", va="bottom")
    metadata = {"Title": title, "Software": f"fggrl {__version__}"}
    if command:
        metadata["Command"] = command
    path = Path(path)
    write_replacing(path, lambda where: fig.savefig(where, dpi=dpi, metadata=metadata))  # never a half-written plot
    return path



def legend_below(fig, handles, labels, columns: int = 4, fontsize: float = 8) -> float:
    """A legend of every entry in rows of at most ``columns``, centred below the axes and above the command's
    footnote; returns the fraction of the figure's height it takes from the bottom (the ``rect`` bottom to give
    ``tight_layout``), so that neither the legend nor the axes' labels are cut off."""
    legend = fig.legend(handles, labels, loc="lower center", bbox_to_anchor=(0.5, 0.025),
                        ncol=max(1, min(columns, len(labels))), fontsize=fontsize, frameon=False)
    height = legend.get_window_extent(fig.canvas.get_renderer()).height / fig.bbox.height
    return 0.025 + height + 0.01
