"""Figures of a humanoid jump: the COM, forces against the cones, CoPs, torques, momentum.

Each figure shades the phases (crouch, push-off, flight, landing) and marks the events; the
forces are the simulator's, drawn against their friction pyramid, the CoPs against their
sole's half-sides, the torques against the URDF's efforts.
"""

from __future__ import annotations

import math

import numpy as np

from sim.viz.figure import _mpl

from .jump import SIDES, JumpRun

SHADES = {"crouch": "#eeeeee", "push-off": "#dde8f5", "flight": "#ffffff", "landing": "#f5eedd"}


def _phases(ax, run: JumpRun) -> None:
    """Shade each phase's time span."""
    start = 0
    for k in range(1, len(run.t) + 1):
        if k == len(run.t) or run.phase[k] != run.phase[start]:
            end = run.t[k] if k < len(run.t) else run.t[-1]
            ax.axvspan(run.t[start], end, color=SHADES.get(run.phase[start], "white"), lw=0)
            start = k


def _title(run: JumpRun, what: str) -> str:
    return f"{run.humanoid.name} jump ({run.status}, COM rise {run.achieved_height:.3f} m): {what}"


def com_figure(run: JumpRun):
    """The COM's height and its reference in stance, and its vertical velocity."""
    plt = _mpl()
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    for ax in (ax1, ax2):
        _phases(ax, run)
    ax1.plot(run.t, run.com[:, 2], label="COM z")
    ax1.plot(run.t, run.com_ref[:, 0], "--", label="reference (stance)")
    ax1.set_ylabel("z [m]")
    ax1.legend(loc="best", fontsize="small")
    ax2.plot(run.t, run.vcom[:, 2], label="COM ż")
    ax2.set_ylabel("ż [m/s]")
    ax2.set_xlabel("t [s]")
    fig.suptitle(_title(run, "centre of mass"))
    fig.tight_layout()
    return fig


def force_figure(run: JumpRun):
    """Each sole's normal force and its tangential force against the pyramid's bound [N]."""
    plt = _mpl()
    mu = run.mu / math.sqrt(2.0)
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    for ax, side in zip(axes, SIDES, strict=True):
        _phases(ax, run)
        f = run.sim_forces[side]
        ax.plot(run.t, f[:, 2], label="f_z")
        ax.plot(run.t, mu * f[:, 2], "k--", lw=0.8, label="μ' f_z (pyramid)")
        ax.plot(run.t, np.abs(f[:, 0]), label="|f_x|")
        ax.plot(run.t, np.abs(f[:, 1]), label="|f_y|")
        ax.set_ylabel(f"{side} [N]")
        ax.legend(loc="best", fontsize="x-small", ncol=2)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(_title(run, "sole forces against the friction pyramid"))
    fig.tight_layout()
    return fig


def cop_figure(run: JumpRun):
    """Each sole's CoP (x, y in its frame) against its half-sides [m], while it is held."""
    plt = _mpl()
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    cop = run.cop
    for ax, side, sole in zip(axes, SIDES, run.humanoid.soles, strict=True):
        _phases(ax, run)
        ax.plot(run.t, cop[side][:, 0], label="CoP x")
        ax.plot(run.t, cop[side][:, 1], label="CoP y")
        for bound, style in ((sole.length / 2, "k--"), (sole.width / 2, "k:")):
            ax.axhline(bound, color="k", ls=style[1:], lw=0.8)
            ax.axhline(-bound, color="k", ls=style[1:], lw=0.8)
        ax.set_ylabel(f"{side} [m]")
        ax.legend(loc="best", fontsize="x-small")
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(_title(run, "CoP in each sole (dashed: half-length, dotted: half-width)"))
    fig.tight_layout()
    return fig


def torque_figure(run: JumpRun, joints: int = 8):
    """The ``joints`` joints nearest their effort: |τ| / effort against time."""
    plt = _mpl()
    m = run.humanoid.model
    ratio = np.abs(run.tau[:, 6:]) / m.effortLimit[6:]
    worst = np.argsort(-ratio.max(axis=0))[:joints]
    fig, ax = plt.subplots(figsize=(7, 4))
    _phases(ax, run)
    for i in worst:
        ax.plot(run.t, ratio[:, i], lw=0.9, label=m.names[int(i) + 2])
    ax.axhline(1.0, color="k", ls="--", lw=0.8)
    ax.set_ylabel("|τ| / effort")
    ax.set_xlabel("t [s]")
    ax.legend(loc="best", fontsize="x-small", ncol=2)
    fig.suptitle(_title(run, "torques against the URDF's efforts"))
    fig.tight_layout()
    return fig


def momentum_figure(run: JumpRun):
    """The centroidal angular momentum (world axes, about the COM) [kg m²/s]."""
    plt = _mpl()
    fig, ax = plt.subplots(figsize=(7, 4))
    _phases(ax, run)
    for i, axis in enumerate("xyz"):
        ax.plot(run.t, run.momentum[:, 3 + i], label=f"L_{axis}")
    ax.set_ylabel("L [kg m²/s]")
    ax.set_xlabel("t [s]")
    ax.legend(loc="best", fontsize="small")
    fig.suptitle(_title(run, "angular momentum about the COM (constant in flight)"))
    fig.tight_layout()
    return fig


def jump_figures(run: JumpRun) -> dict:
    """The figures by file name."""
    return {
        "com.png": com_figure(run),
        "forces.png": force_figure(run),
        "cop.png": cop_figure(run),
        "torques.png": torque_figure(run),
        "momentum.png": momentum_figure(run),
    }
