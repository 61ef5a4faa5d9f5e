"""What every figure shares: matplotlib on Agg, one legend outside the axes, the run's title."""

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


def _title(result: JumpResult, what: str) -> str:
    s = result.summary
    return f"{what}: {s['controller']}, {s['contact']} contact, {s['solver']}: {s['status']}"
