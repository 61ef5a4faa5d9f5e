"""The maps of a sweep: each case's status, and the jump height, over two swept parameters."""

from __future__ import annotations

import numpy as np

from .figure import _mpl

STATUS_STYLE = {
    "landed": ("tab:green", "o"),
    "fallen": ("tab:red", "v"),
    "slipped": ("tab:orange", "s"),
    "timed_out": ("tab:purple", "D"),
    "error": ("black", "x"),
}


def map_axes(frame, names: list[str]) -> list[str]:
    """The parameters the maps are drawn over.

    The first two swept ones that take more than one value (one, where only one does; the
    first swept where none does).
    """
    varied = [n for n in names if frame[n].nunique(dropna=False) > 1]
    return (varied or names[:1])[:2]


def _coordinates(frame, name: str):
    """A parameter's values as x or y: numbers as they are, names as positions, their ticks."""
    values = frame[name]
    if values.dtype.kind in "fiu":
        return values.to_numpy(dtype=float), None
    labels = sorted(values.astype(str).unique())
    return values.astype(str).map(labels.index).to_numpy(dtype=float), labels


def _place(ax, frame, axes: list[str]):
    """X and y of every case on ``ax`` (y = 0 with a single parameter), labelled."""
    x, xticks = _coordinates(frame, axes[0])
    ax.set_xlabel(axes[0])
    if xticks is not None:
        ax.set_xticks(range(len(xticks)), xticks)
    if len(axes) > 1:
        y, yticks = _coordinates(frame, axes[1])
        ax.set_ylabel(axes[1])
        if yticks is not None:
            ax.set_yticks(range(len(yticks)), yticks)
    else:
        y = np.zeros(len(frame))
        ax.set_yticks([])
    return x, y


def _others(frame, names: list[str], axes: list[str]) -> str:
    rest = [n for n in names if n not in axes and frame[n].nunique(dropna=False) > 1]
    return f" (overlaid: {', '.join(rest)})" if rest else ""


def _shares(ax, x, y, status) -> None:
    """Where several cases share a point (parameters overlaid), write how many of them landed."""
    points: dict[tuple[float, float], list[str]] = {}
    for key, state in zip(zip(x.tolist(), y.tolist(), strict=True), status, strict=True):
        points.setdefault(key, []).append(state)
    for (px, py), states in points.items():
        if len(states) > 1:
            landed = sum(state == "landed" for state in states)
            ax.annotate(
                f"{landed}/{len(states)} landed",
                (px, py),
                textcoords="offset points",
                xytext=(6, 6),
                fontsize=7,
            )


def status_figure(frame, names: list[str]):
    """Each case a marker at its parameters, coloured by its status."""
    plt = _mpl()
    axes = map_axes(frame, names)
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    x, y = _place(ax, frame, axes)
    status = frame["status"].to_numpy()
    for name, (colour, marker) in STATUS_STYLE.items():
        at = status == name
        if at.any():
            ax.scatter(x[at], y[at], c=colour, marker=marker, s=36, label=f"{name} ({at.sum()})")
    _shares(ax, x, y, status)
    ax.legend(fontsize=8, loc="best")
    ax.set_title(f"Sweep: status of {len(frame)} cases{_others(frame, names, axes)}", fontsize=10)
    fig.tight_layout()
    return fig


def height_figure(frame, names: list[str]):
    """The measured jump height (apex COM minus take-off COM) of every case that took off.

    Landed cases as dots, the others as crosses.
    """
    plt = _mpl()
    axes = map_axes(frame, names)
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    height = frame["measured_jump_height"].to_numpy(dtype=float)
    landed = frame["status"].to_numpy() == "landed"
    flew = np.isfinite(height)
    if len(axes) == 1:  # the height against the one parameter
        x, xticks = _coordinates(frame, axes[0])
        ax.set_xlabel(axes[0])
        if xticks is not None:
            ax.set_xticks(range(len(xticks)), xticks)
        ax.plot(x[flew & landed], height[flew & landed], "o", color="tab:green", label="landed")
        other = flew & ~landed
        ax.plot(x[other], height[other], "o", mfc="none", color="tab:red", label="not landed")
        ax.set_ylabel("jump height [m]")
        ax.legend(fontsize=8)
    else:
        x, y = _place(ax, frame, axes)
        if flew.any():
            lo, hi = np.nanmin(height), np.nanmax(height)
            points = None
            for marker, at, label in (
                ("o", flew & landed, "landed"),
                ("X", flew & ~landed, "not landed"),
            ):
                if at.any():
                    points = ax.scatter(
                        x[at],
                        y[at],
                        c=height[at],
                        vmin=lo,
                        vmax=hi,
                        cmap="viridis",
                        s=60,
                        marker=marker,
                        edgecolors="k",
                        linewidths=0.5,
                        label=label,
                    )
            fig.colorbar(points, ax=ax, label="measured jump height [m]")
        if (~flew).any():
            ax.scatter(x[~flew], y[~flew], c="0.6", marker="x", s=30, label="no take-off")
        ax.legend(fontsize=8, loc="best")
    ax.set_title(f"Sweep: measured jump height{_others(frame, names, axes)}", fontsize=10)
    fig.tight_layout()
    return fig


def sweep_figures(frame, names: list[str]) -> dict:
    """``{file name: figure}``: ``sweep_status.png`` and ``sweep_jump_height.png``."""
    return {
        "sweep_status.png": status_figure(frame, names),
        "sweep_jump_height.png": height_figure(frame, names),
    }
