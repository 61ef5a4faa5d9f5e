"""Figures of the paper (Figs. 1-6) and more; matplotlib is imported here, not in the core."""

from __future__ import annotations

import numpy as np

from ..result import JumpResult
from ..schema import Q_COLUMNS

_LINKS = ("foot", "shank", "thigh", "trunk")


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


def _takeoff(ax, result: JumpResult) -> None:
    t0 = result.summary.get("takeoff_time")
    if t0 is not None:
        ax.axvline(t0, color="k", linestyle=":", label="take-off")


def com_figure(result: JumpResult):
    """COM position against time, take-off marked (the paper's Figs. 1, 3, 5)."""
    plt = _mpl()
    fig, ax = plt.subplots(figsize=(6, 3.6))
    t = result.column("t")
    x_f = result.column("q_xF")
    ax.plot(t, result.column("com_x") - x_f, "-", label="x_com - x_toe (horizontal)")
    ax.plot(t, result.column("com_z"), "--", label="z_com (vertical)")
    _takeoff(ax, result)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("COM position [m]")
    s = result.summary
    ax.set_title(f"COM, controller {s['controller']} ({s['contact']}): {s['status']}")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def torque_figure(result: JumpResult):
    """Virtual toe torque against time (the paper's Figs. 2, 4, 6)."""
    plt = _mpl()
    fig, ax = plt.subplots(figsize=(6, 3.6))
    t = result.column("t")
    stance = result.phase_mask("push_off")
    ax.plot(t[stance], result.column("tau_alpha_required")[stance], label="required tau_alpha")
    ax.plot(t[stance], result.column("tau_alpha")[stance], "--", label="applied tau_alpha")
    _takeoff(ax, result)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("toe torque [N m]")
    ax.set_title(f"Virtual toe torque in push-off, controller {result.summary['controller']}")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def stick_points(result: JumpResult, rows=None):
    """World (x, z) of toe, ankle, knee, hip and head for each row (stick figure)."""
    import pinocchio as pin

    import wbc

    models = wbc.load_models()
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
    figs = stick_points(result, rows)
    fig, ax = plt.subplots(figsize=(10, 3.2))
    spacing = 0.6
    for j, (k, pts) in enumerate(zip(rows, figs, strict=True)):
        shift = np.array([j * spacing - pts[1, 0], 0.0])
        p = pts + shift
        phase = result.rows[k][1]
        color = {"push_off": "C0", "flight": "C1", "landing": "C2", "rest": "C2"}.get(phase, "C3")
        ax.plot(p[:, 0], p[:, 1], "-o", color=color, markersize=2.5, linewidth=2)
        ax.text(j * spacing, -0.12, f"{result.rows[k][0]:.2f}s", ha="center", fontsize=7)
    ax.axhline(0.0, color="k", linewidth=0.8)
    ax.set_aspect("equal")
    ax.set_axis_off()
    ax.set_title(f"Motion, controller {result.summary['controller']} ({result.summary['contact']})")
    fig.tight_layout()
    return fig


def case_figures(result: JumpResult) -> dict:
    """The figures of one case, by file name."""
    return {
        "com.png": com_figure(result),
        "toe_torque.png": torque_figure(result),
        "stick.png": stick_figure(result),
    }


def side_by_side(results: dict) -> object:
    """The three controllers side by side: COM offset, COM height, toe torque (push-off)."""
    plt = _mpl()
    fig, axes = plt.subplots(3, 1, figsize=(7, 7.5), sharex=True)
    for (controller, contact), result in results.items():
        t = result.column("t")
        mask = result.phase_mask("push_off", "flight")
        label = f"{controller} ({contact})"
        style = "-" if contact == "ideal" else ":"
        axes[0].plot(
            t[mask], (result.column("com_x") - result.column("q_xF"))[mask], style, label=label
        )
        axes[1].plot(t[mask], result.column("com_z")[mask], style, label=label)
        push = result.phase_mask("push_off")
        axes[2].plot(t[push], result.column("tau_alpha_required")[push], style, label=label)
    axes[0].set_ylabel("x_com - x_toe [m]")
    axes[1].set_ylabel("z_com [m]")
    axes[2].set_ylabel("required toe torque [N m]")
    axes[2].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=2)
    axes[0].set_title("The paper's three controllers (push-off and flight)")
    fig.tight_layout()
    return fig
