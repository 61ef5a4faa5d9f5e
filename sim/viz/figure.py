"""What every figure shares: Agg, a legend outside the axes, fixed margins, the run's title."""

from __future__ import annotations

from ..result import JumpResult


def _mpl():
    import os
    import sys

    if "matplotlib" not in sys.modules and "MPLBACKEND" in os.environ:
        # the figures are files, drawn by Agg whatever MPLBACKEND asks: a value matplotlib
        # refuses at import (a typo) must not stop a run that only writes PNGs
        saved = os.environ.pop("MPLBACKEND")
        try:
            import matplotlib
        finally:
            os.environ["MPLBACKEND"] = saved
    import matplotlib

    # files only (CLI, tests): the Agg backend; where pyplot is in use already (a notebook's
    # inline backend) its figures show there
    if "matplotlib.pyplot" not in sys.modules:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def close(fig) -> None:
    """Close a figure."""
    _mpl().close(fig)


def legend(fig) -> None:
    """One legend for the figure, outside every axes (right of them): it hides no data.

    Each label once (the phases' shading and the events repeat in every axes).
    """
    handles: dict[str, object] = {}
    for ax in fig.axes:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(label, handle)
    if handles:
        fig.legend(handles.values(), handles.keys(), fontsize=7, loc="outside right upper")


HSPACE = 0.12
"""The gap between two rows of axes [in] (they share the time axis: no tick labels between)."""


def place(
    fig, *, top: float = 0.35, right: float = 0.0, left: float = 0.8, wspace: float = 0.85
) -> None:
    """Lay the axes out by margins in inches, the right one the legend's measured width.

    Where matplotlib's constrained layout lays a figure out at every draw, and ``savefig``
    draws twice (docs/performance.md: half the figures' time). ``top`` holds the titles,
    ``right`` a second y axis's ticks and label beside the legend, ``left`` and ``wspace`` the y
    tick labels and label of the first and of every other column.
    """
    width, height = fig.get_size_inches()
    margin = right + 0.1
    if fig.legends:  # at the figure's upper right ("outside right upper" needs the layout)
        renderer = fig.canvas.get_renderer()
        margin += max(each.get_window_extent(renderer).width for each in fig.legends) / fig.dpi
        margin += 0.1
    rows, cols = fig.axes[0].get_subplotspec().get_gridspec().get_geometry()
    bottom = 0.5
    cell_w = (width - left - margin - (cols - 1) * wspace) / cols
    cell_h = (height - top - bottom - (rows - 1) * HSPACE) / rows
    fig.subplots_adjust(
        left=left / width,
        right=1.0 - margin / width,
        bottom=bottom / height,
        top=1.0 - top / height,
        wspace=wspace / cell_w,
        hspace=HSPACE / cell_h,
    )


def _title(result: JumpResult, what: str) -> str:
    s = result.summary
    return f"{what}: {s['controller']}, {s['contact']} contact, {s['solver']}: {s['status']}"
