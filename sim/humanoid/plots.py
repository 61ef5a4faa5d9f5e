"""Figures of a balance run: COM, CoP in each sole, forces against the pyramid, torques.

The CoP is drawn against its sole's rectangle, the forces against their friction pyramid, the
torques against the URDF's efforts.
"""

from __future__ import annotations

import math

import numpy as np

from sim.viz.figure import _mpl

from .balance import BalanceRun

SIDES = ("left", "right")


def _title(run: BalanceRun, what: str) -> str:
    return f"{run.humanoid.name} {run.scenario}: {what}"


def com_figure(run: BalanceRun):
    """COM x, y, z and their references against time [m]."""
    plt = _mpl()
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 6))
    for i, (ax, axis) in enumerate(zip(axes, "xyz", strict=True)):
        ax.plot(run.t, run.com[:, i], label=f"COM {axis}")
        ax.plot(run.t, run.com_ref[:, i], "--", label="reference")
        ax.set_ylabel(f"{axis} [m]")
        ax.legend(loc="best", fontsize="small")
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(_title(run, "centre of mass"))
    fig.tight_layout()
    return fig


def cop_figure(run: BalanceRun):
    """Each sole's CoP path in its frame, inside its rectangle [m]."""
    plt = _mpl()
    fig, axes = plt.subplots(1, 2, figsize=(8, 4), sharey=True)
    for ax, side, sole in zip(axes, SIDES, run.humanoid.soles, strict=True):
        x, y = sole.length / 2, sole.width / 2
        ax.plot([x, -x, -x, x, x], [y, y, -y, -y, y], "k-", label="sole")
        ax.plot(run.cop[side][:, 0], run.cop[side][:, 1], ".", markersize=2, label="CoP")
        ax.set_aspect("equal")
        ax.set_title(f"{side} sole ({sole.length:.2f} x {sole.width:.2f} m)")
        ax.set_xlabel("x [m]")
        ax.legend(loc="upper right", fontsize="small")
    axes[0].set_ylabel("y [m]")
    fig.suptitle(_title(run, "centre of pressure in each sole"))
    fig.tight_layout()
    return fig


def force_figure(run: BalanceRun):
    """Each sole's normal force and its tangential forces against the pyramid's bound [N]."""
    plt = _mpl()
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    mu = run.mu / math.sqrt(2.0)
    for ax, side in zip(axes, SIDES, strict=True):
        f = run.forces[side]
        ax.plot(run.t, f[:, 2], label="f_z")
        ax.plot(run.t, np.abs(f[:, 0]), label="|f_x|")
        ax.plot(run.t, np.abs(f[:, 1]), label="|f_y|")
        ax.plot(run.t, mu * f[:, 2], "k--", label="μ' f_z (pyramid)")
        ax.set_ylabel(f"{side} [N]")
        ax.legend(loc="best", fontsize="small", ncol=2)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(_title(run, f"contact forces, μ = {run.mu}"))
    fig.tight_layout()
    return fig


def torque_figure(run: BalanceRun, joints: int = 8):
    """The ``joints`` most loaded joints' |τ| as a fraction of their effort limit."""
    plt = _mpl()
    model = run.humanoid.model
    effort = model.effortLimit[6:]
    share = np.abs(run.tau[:, 6:]) / effort
    order = np.argsort(share.max(axis=0))[::-1][:joints]
    names = [model.names[j] for j in range(2, model.njoints)]
    fig, ax = plt.subplots(figsize=(7, 4))
    for i in order:
        ax.plot(run.t, share[:, i], label=f"{names[i]} ({effort[i]:.0f} N m)")
    ax.axhline(1.0, color="k", linestyle="--", label="effort limit")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("|τ| / effort")
    ax.legend(loc="best", fontsize="x-small", ncol=2)
    fig.suptitle(_title(run, "torques against the URDF's efforts"))
    fig.tight_layout()
    return fig


def balance_figures(run: BalanceRun) -> dict:
    """The figures by name: com, cop, forces, torques."""
    return {
        "com": com_figure(run),
        "cop": cop_figure(run),
        "forces": force_figure(run),
        "torques": torque_figure(run),
    }
