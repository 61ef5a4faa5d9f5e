"""The motion as a strip of stick figures (``stick.png``)."""

from __future__ import annotations

import numpy as np

from ..model_error import body_of
from ..result import JumpResult
from ..schema import Q_COLUMNS
from .figure import _mpl, _title, place

_LINKS = ("foot", "shank", "thigh", "trunk")


def stick_points(result: JumpResult, rows=None):
    """World (x, z) of toe, ankle, knee, hip and head for each row (stick figure)."""
    import pinocchio as pin

    models = body_of(result.summary)  # the plant's, where the run scaled it
    model = models.flight
    data = model.createData()
    names = ["foot", "ankle", "knee", "hip"]
    ids = [model.getFrameId(n) for n in names]
    trunk = model.getFrameId("trunk")
    idx = [result.columns.index(name) for name in Q_COLUMNS]
    rows = range(len(result.rows)) if rows is None else rows
    out = []
    for k in rows:
        q = np.array([result.rows[k][i] for i in idx])
        pin.framesForwardKinematics(model, data, q)
        pts = [data.oMf[i].translation[[0, 2]] for i in ids]
        pts.append(data.oMf[trunk].act(np.array([0.0, 0.0, 0.8]))[[0, 2]])
        heel = data.oMf[model.getFrameId("heel")].translation[[0, 2]]
        out.append(np.array([heel, *pts]))
    return out


def stick_figure(result: JumpResult, frames: int = 12):
    """A strip of stick figures along the motion."""
    plt = _mpl()
    n = len(result.rows)
    rows = np.unique(np.linspace(0, n - 1, frames).astype(int))
    human = "support" in result.columns
    if human:  # the events too: heel-off, take-off, touchdown, heel strike
        t = result.column("t")
        events = [
            result.summary.get(k)
            for k in ("heel_off_time", "takeoff_time", "touchdown_time", "heel_strike_time")
        ]
        extra = [int(np.searchsorted(t, e)) for e in events if e is not None]
        # row indices, integers also where the run ended before any event (extra empty)
        base = np.linspace(0, n - 1, frames - len(extra)).astype(int)
        rows = np.unique(np.r_[base, np.asarray(extra, dtype=int)]).clip(0, n - 1)
    figs = stick_points(result, rows)
    fig, ax = plt.subplots(figsize=(10, 3.4))
    spacing = 0.6
    for j, (k, pts) in enumerate(zip(rows, figs, strict=True)):
        shift = np.array([j * spacing - pts[1, 0], 0.0])
        p = pts + shift
        phase = result.rows[k][1]
        color = {"push_off": "C0", "flight": "C1", "landing": "C2", "rest": "C2"}.get(phase, "C3")
        ax.plot(p[:, 0], p[:, 1], "-o", color=color, markersize=2.5, linewidth=2)
        ax.text(j * spacing, -0.12, f"{result.rows[k][0]:.2f}s", ha="center", fontsize=7)
        if human:
            row = dict(zip(result.columns, result.rows[k], strict=True))
            if row["support"] != "none":  # the CoP on the ground; the heel when it is loaded
                cop = row["zmp_x"] + shift[0]
                ax.plot([cop], [0.0], "^", color="tab:red", markersize=5)
            if row["f_heel_z"] > 0.0:
                ax.plot([p[0, 0]], [p[0, 1]], "s", color="tab:purple", markersize=4)
    ax.axhline(0.0, color="k", linewidth=0.8)
    ax.set_aspect("equal")
    ax.set_axis_off()
    from matplotlib.lines import Line2D

    seen = {str(result.rows[k][1]) for k in rows}
    handles = [
        Line2D([], [], color=colour, lw=2, label=label)
        for label, colour, phases in (
            ("push-off", "C0", {"push_off"}),
            ("flight", "C1", {"flight"}),
            ("landing, rest", "C2", {"landing", "rest"}),
            ("fallen", "C3", {"fallen"}),
        )
        if phases & seen
    ]
    if human:
        handles += [
            Line2D([], [], color="tab:red", marker="^", ls="", label="CoP"),
            Line2D([], [], color="tab:purple", marker="s", ls="", label="heel loaded"),
        ]
    fig.legend(handles=handles, fontsize=7, loc="outside right upper")
    ax.set_title(_title(result, "Motion"), fontsize=10)
    place(fig, left=0.1)
    return fig
