"""The maps of a sweep: each case's status, and a summary number, over the swept parameters.

A map's layout (:class:`MapLayout`) puts one swept parameter on x, one on y, one across facets
(a panel per value) and colours the value map by a summary column; by default the first
three swept parameters that vary, and the measured jump height. What still varies beyond
them is overlaid (a point then holds several cases: "k/n landed" says how they ended).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from ..exceptions import SweepError
from .figure import _mpl, legend

STATUS_STYLE = {
    "landed": ("tab:green", "o"),
    "fallen": ("tab:red", "v"),
    "slipped": ("tab:orange", "s"),
    "timed_out": ("tab:purple", "D"),
    "range_exceeded": ("tab:brown", "^"),
    "limits_infeasible": ("tab:pink", "P"),
    "solver_failed": ("tab:gray", "X"),
    "error": ("black", "x"),
}

MAX_FACETS = 8
"""The most panels a map has: a parameter with more values is overlaid, not faceted."""

COLOR_UNITS = {"time": "s", "com_v": "m/s", "com_z": "m", "height": "m", "tau": "N m"}
"""Units of the summary columns a map can be coloured by, by a part of their name."""


@dataclass(frozen=True)
class MapLayout:
    """A map's layout: the swept parameters on x, y and across the facets, and its colour.

    ``y`` None: one row; ``facet`` None: one panel; ``color``: the summary column the value
    map is coloured by.
    """

    x: str
    y: str | None = None
    facet: str | None = None
    color: str = "measured_jump_height"


def _varied(frame, names: list[str]) -> list[str]:
    return [n for n in names if frame[n].nunique(dropna=False) > 1]


def map_layout(frame, names: list[str], x=None, y=None, facet=None, color=None) -> MapLayout:
    """The layout asked for, its gaps filled with the swept parameters that vary, in order.

    Raises:
        SweepError: x, y or facet not a swept parameter (or one given twice), a facet with
            more than :data:`MAX_FACETS` values, or ``color`` not a numeric summary column.
    """
    asked = [a for a in (x, y, facet) if a is not None]
    for name in asked:
        if name not in names:
            raise SweepError(f"{name!r} is not swept here: a map's axes are one of {names}")
    if len(set(asked)) < len(asked):
        raise SweepError(f"a parameter is on two of the map's axes: {asked}")
    if facet is not None and frame[facet].nunique(dropna=False) > MAX_FACETS:
        raise SweepError(f"facet {facet!r} has more than {MAX_FACETS} values")
    free = [n for n in (_varied(frame, names) or names[:1]) if n not in asked]
    x = x if x is not None else free.pop(0) if free else names[0]
    y = y if y is not None else free.pop(0) if free else None
    if facet is None and free and frame[free[0]].nunique(dropna=False) <= MAX_FACETS:
        facet = free.pop(0)
    color = color or "measured_jump_height"
    if color not in frame.columns or frame[color].dtype.kind not in "fiu":
        numeric = [c for c in frame.columns if frame[c].dtype.kind in "fiu" and c not in names]
        raise SweepError(f"--color {color!r}: expected a numeric summary column ({numeric})")
    return MapLayout(x, y if y != x else None, facet, color)


def axis_label(name: str) -> str:
    """A swept parameter's axis label with its unit, as its range says it (``dt [s]``)."""
    from ..sweeps.spec import parameter_ranges

    expected = {n: e for n, _, e in parameter_ranges()}.get(name, "")
    unit = re.search(r"[\])]\s+(\S+)$|\[([a-z/^0-9]+)\]$", expected)
    return f"{name} [{unit[1] or unit[2]}]" if unit else name


def _color_label(column: str) -> str:
    unit = next((u for part, u in COLOR_UNITS.items() if part in column), None)
    return f"{column.replace('_', ' ')} [{unit}]" if unit else column.replace("_", " ")


def _coordinates(frame, name: str):
    """A parameter's values as x or y: numbers as they are, names as positions, their ticks."""
    values = frame[name]
    if values.dtype.kind in "fiu":
        return values.to_numpy(dtype=float), None
    labels = sorted(values.astype(str).unique())
    return values.astype(str).map(labels.index).to_numpy(dtype=float), labels


def _place(ax, frame, layout: MapLayout, whole):
    """X and y of every case on ``ax`` (y = 0 without a y), labelled with units."""
    x, xticks = _coordinates(frame, layout.x)
    ax.set_xlabel(axis_label(layout.x))
    if xticks is not None:
        labels = sorted(whole[layout.x].astype(str).unique())
        x = frame[layout.x].astype(str).map(labels.index).to_numpy(dtype=float)
        ax.set_xticks(range(len(labels)), labels)
    if layout.y is not None:
        y, yticks = _coordinates(frame, layout.y)
        ax.set_ylabel(axis_label(layout.y))
        if yticks is not None:
            labels = sorted(whole[layout.y].astype(str).unique())
            y = frame[layout.y].astype(str).map(labels.index).to_numpy(dtype=float)
            ax.set_yticks(range(len(labels)), labels)
    else:
        y = np.zeros(len(frame))
        ax.set_yticks([])
    return x, y


def _others(frame, names: list[str], layout: MapLayout) -> str:
    shown = (layout.x, layout.y, layout.facet)
    rest = [n for n in _varied(frame, names) if n not in shown]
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


def _panels(frame, layout: MapLayout, title: str):
    """The figure and one (axes, sub-frame) per facet value (one panel without a facet)."""
    plt = _mpl()
    groups = [(None, frame)]
    if layout.facet is not None:
        groups = [(value, part) for value, part in frame.groupby(layout.facet, sort=True)]
    n = len(groups)
    fig, axes = plt.subplots(
        1, n, figsize=(1.0 + 5.2 * n, 4.4), sharex=True, sharey=True, layout="constrained"
    )
    axes = np.atleast_1d(axes)
    for ax, (value, _) in zip(axes, groups, strict=True):
        if layout.facet is not None:
            ax.set_title(f"{axis_label(layout.facet)} = {value}", fontsize=9)
    fig.suptitle(title, fontsize=10)
    return fig, [(ax, part) for ax, (_, part) in zip(axes, groups, strict=True)]


def status_figure(frame, names: list[str], layout: MapLayout | None = None):
    """Each case a marker at its parameters, coloured by its status; a panel per facet."""
    layout = layout or map_layout(frame, names)
    title = f"Sweep: status of {len(frame)} cases{_others(frame, names, layout)}"
    fig, panels = _panels(frame, layout, title)
    counts = frame["status"].value_counts()
    for ax, part in panels:
        x, y = _place(ax, part, layout, frame)
        status = part["status"].to_numpy()
        for name, (colour, marker) in STATUS_STYLE.items():
            at = status == name
            if at.any():
                label = f"{name} ({counts.get(name, 0)})"
                ax.scatter(x[at], y[at], c=colour, marker=marker, s=36, label=label)
        _shares(ax, x, y, status)
    legend(fig)
    return fig


def height_figure(frame, names: list[str], layout: MapLayout | None = None):
    """The map coloured by ``layout.color`` (the measured jump height unless asked otherwise).

    Landed cases as dots, the others as crosses; cases without the value (no take-off) grey.
    With one parameter, the value against it; a panel per facet, one colour scale for all.
    """
    layout = layout or map_layout(frame, names)
    what = _color_label(layout.color)
    fig, panels = _panels(frame, layout, f"Sweep: {what}{_others(frame, names, layout)}")
    value = frame[layout.color].to_numpy(dtype=float)
    finite = value[np.isfinite(value)]
    lo, hi = (finite.min(), finite.max()) if len(finite) else (0.0, 1.0)
    points = None
    for ax, part in panels:
        v = part[layout.color].to_numpy(dtype=float)
        landed = part["status"].to_numpy() == "landed"
        flew = np.isfinite(v)
        if layout.y is None:  # the value against the one parameter
            x, _ = _place(ax, part, layout, frame)
            ax.plot(x[flew & landed], v[flew & landed], "o", color="tab:green", label="landed")
            other = flew & ~landed
            ax.plot(x[other], v[other], "o", mfc="none", color="tab:red", label="not landed")
            ax.set_ylabel(what)
            continue
        x, y = _place(ax, part, layout, frame)
        for marker, at, label in (
            ("o", flew & landed, "landed"),
            ("X", flew & ~landed, "not landed"),
        ):
            if at.any():
                points = ax.scatter(
                    x[at],
                    y[at],
                    c=v[at],
                    vmin=lo,
                    vmax=hi,
                    cmap="viridis",
                    s=60,
                    marker=marker,
                    edgecolors="k",
                    linewidths=0.5,
                    label=label,
                )
        if (~flew).any():
            ax.scatter(x[~flew], y[~flew], c="0.6", marker="x", s=30, label="no value")
    if points is not None:
        fig.colorbar(points, ax=[ax for ax, _ in panels], label=what)
    legend(fig)
    return fig


def sweep_figures(frame, names: list[str], layout: MapLayout | None = None) -> dict:
    """``{file name: figure}``: ``sweep_status.png`` and ``sweep_jump_height.png``."""
    layout = layout or map_layout(frame, names)
    return {
        "sweep_status.png": status_figure(frame, names, layout),
        "sweep_jump_height.png": height_figure(frame, names, layout),
    }
