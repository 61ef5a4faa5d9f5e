"""Figures of the paper (Figs. 1-6) and more; matplotlib is imported here, not in the core."""

from __future__ import annotations

import numpy as np

from ..model_error import body_of
from ..result import JumpResult
from ..schema import Status
from .figure import _mpl, _title, close, legend, place
from .stick import stick_figure

__all__ = [
    "FIGURES",
    "ZMP_CLIP_MM",
    "case_figures",
    "close",
    "com_figure",
    "ground_figure",
    "joints_figure",
    "side_by_side",
    "stick_figure",
    "torque_figure",
]

_PHASE_SHADE = {"push_off": "tab:blue", "flight": "tab:orange", "landing": "tab:green"}
_STANCE = ("push_off", "landing", "rest")


def _events(ax, result: JumpResult) -> None:
    """Phases shaded (push-off, flight, landing) and the events marked.

    Take-off, touchdown, and the end of a run that failed (fallen, slipped) or was cut (timed
    out).
    """
    t = result.column("t")
    phase = result.column("phase")
    start = 0
    shaded = set()
    for k in range(1, len(t) + 1):
        if k == len(t) or phase[k] != phase[start]:
            name = str(phase[start])
            colour = _PHASE_SHADE.get(name)
            if colour is not None:
                end = t[k] if k < len(t) else t[-1]
                label = None if name in shaded else name.replace("_", "-")
                ax.axvspan(t[start], end, color=colour, alpha=0.08, lw=0, label=label)
                shaded.add(name)
            start = k
    s = result.summary
    if s.get("takeoff_time") is not None:
        ax.axvline(s["takeoff_time"], color="k", ls=":", lw=1, label="take-off")
    if s.get("touchdown_time") is not None:
        ax.axvline(s["touchdown_time"], color="k", ls="-.", lw=1, label="touchdown")
    for key, style, label in (
        ("heel_off_time", "--", "heel-off"),
        ("heel_strike_time", "-", "heel strike"),
    ):
        if s.get(key) is not None:  # a --foot human run's
            ax.axvline(s[key], color="tab:purple", ls=style, lw=1, label=label)
    if s["status"] in _UNLANDED:  # (an optimum's summary has an OCP's status: no mark)
        ax.axvline(t[-1], color="tab:red", lw=1.5, label=f"{s['status']}")


def com_figure(result: JumpResult):
    """The COM against time: horizontal [mm] (world, and from the toe in stance), vertical [m]."""
    plt = _mpl()
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.6, 5.2), sharex=True)
    t = result.column("t")
    stance = result.phase_mask(*_STANCE)
    offset = np.where(stance, result.column("com_x") - result.column("q_xF"), np.nan)
    top.plot(t, 1e3 * result.column("com_x"), "-", color="C0", label="x_com (world)")
    top.plot(t, 1e3 * offset, "--", color="C3", label="x_com - x_toe (stance only)")
    top.set_ylabel("COM x [mm]")
    bottom.plot(t, result.column("com_z"), "-", color="C2", label="z_com")
    bottom.set_ylabel("COM z [m]")
    bottom.set_xlabel("t [s]")
    for ax in (top, bottom):
        _events(ax, result)
        ax.grid(alpha=0.3)
    legend(fig)
    top.set_title(_title(result, "COM"), fontsize=10)
    place(fig)
    return fig


def torque_figure(result: JumpResult):
    """The virtual toe torque in push-off (the paper's Figs. 2, 4, 6).

    On a scale of at least ±1 N m: a torque of zero to rounding reads as zero, not as noise.
    """
    plt = _mpl()
    fig, ax = plt.subplots(figsize=(7.6, 3.6))
    t = result.column("t")
    push = result.phase_mask("push_off")
    required, applied = result.column("tau_alpha_required"), result.column("tau_alpha")
    ax.plot(t[push], required[push], label="required tau_alpha")
    ax.plot(t[push], applied[push], "--", label="applied tau_alpha")
    _events(ax, result)
    peak = float(np.nanmax(np.abs(np.r_[required[push], applied[push], 0.0])))
    span = max(1.0, 1.1 * peak)
    ax.set_ylim(-span, span)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("toe torque [N m]")
    ax.set_title(_title(result, "Toe torque"), fontsize=10)
    legend(fig)
    ax.grid(alpha=0.3)
    place(fig)
    return fig


def joints_figure(result: JumpResult):
    """Joint torques against their effort limits, and joint angles against their ranges."""
    import wbc

    plt = _mpl()
    models = wbc.jumper.load_models()
    fig, axes = plt.subplots(3, 2, figsize=(10, 6.4), sharex=True)
    t = result.column("t")
    for i, (name, coord) in enumerate(
        zip(wbc.robot.JOINT_NAMES, ("beta", "gamma", "delta"), strict=True)
    ):
        tau_ax, q_ax = axes[i]
        limit = models.effort_limit[i]
        tau = result.column(f"tau_{coord}")
        over = np.abs(tau) > limit
        tau_ax.plot(t, tau, color="C0", label=f"{name} torque")
        if over.any():
            tau_ax.plot(t[over], tau[over], ".", color="tab:red", ms=3, label="above the limit")
        for sign in (1, -1):
            tau_ax.axhline(sign * limit, color="k", ls="--", lw=0.8)
        span = max(1.2 * limit, min(3 * limit, float(np.nanmax(np.abs(tau))) * 1.05))
        tau_ax.set_ylim(-span, span)
        tau_ax.set_ylabel(f"{name} [N m]")
        q = result.column(f"q_{coord}")
        q_ax.plot(t, q, color="C1", label=f"{name} angle")
        for bound in (models.lower_limit[i], models.upper_limit[i]):
            q_ax.axhline(bound, color="k", ls="--", lw=0.8)
        q_ax.set_ylabel(f"{name} [rad]")
        for ax in (tau_ax, q_ax):
            _events(ax, result)
            ax.grid(alpha=0.3)
    legend(fig)
    axes[-1][0].set_xlabel("t [s]")
    axes[-1][1].set_xlabel("t [s]")
    axes[0][0].set_title("torques (dashed: effort limits)", fontsize=9)
    axes[0][1].set_title("angles (dashed: joint ranges)", fontsize=9)
    fig.suptitle(_title(result, "Joints"), fontsize=10)
    place(fig, top=0.6)
    return fig


def ground_figure(result: JumpResult):
    """The ground's force (stance only) and the ZMP's distance from the toe [mm].

    A ``--foot human`` run's has the toe's and the heel's normal forces too, and its CoP
    against the foot (heel to toe) in the flat rows.
    """
    if "support" in result.columns:
        return _human_ground_figure(result)
    plt = _mpl()
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.6, 5.0), sharex=True)
    t = result.column("t")
    stance = result.phase_mask(*_STANCE)
    fx = np.where(stance, result.column("grf_x"), np.nan)
    fz = np.where(stance, result.column("grf_z"), np.nan)
    top.plot(t, fz, color="C2", label="normal force f_z")
    top.plot(t, fx, color="C1", label="tangential force f_x")
    mu = result.summary["mu"]
    if result.summary["contact"] == "physical":
        top.plot(t, mu * fz, "k:", lw=0.8, label=f"mu f_z (mu = {mu})")
        top.plot(t, -mu * fz, "k:", lw=0.8)
    top.axhline(0.0, color="k", lw=0.6)
    top.set_ylabel("ground force [N]")
    _body_weights(top, _weight(result))
    zmp = 1e3 * np.where(stance, result.column("zmp_x") - result.column("q_xF"), np.nan)
    bottom.plot(t, zmp, color="C3", label="x_zmp - x_toe")
    peak = float(np.nanmax(np.abs(np.r_[zmp[np.isfinite(zmp)], 0.0])))
    span = max(1.0, 1.1 * min(peak, ZMP_CLIP_MM))
    bottom.set_ylim(-span, span)
    if peak > ZMP_CLIP_MM:  # the ZMP of a vanishing normal force: off any support, clipped
        out = np.abs(zmp) > span
        edge = np.sign(zmp[out]) * span * 0.97
        bottom.plot(t[out], edge, "^", color="C3", ms=3, label="ZMP beyond the axis (clipped)")
        bottom.text(
            0.01,
            0.03,
            f"clipped at ±{ZMP_CLIP_MM:.0f} mm: the ZMP reaches {peak:,.0f} mm",
            transform=bottom.transAxes,
            fontsize=7,
            color="C3",
        )
    bottom.set_ylabel("ZMP from the toe [mm]")
    return _finish_ground(fig, top, bottom, result, "Ground force and ZMP")


def _human_ground_figure(result: JumpResult):
    """:func:`ground_figure` of a ``--foot human`` run: per-contact forces, the CoP in the foot."""
    plt = _mpl()
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.6, 5.0), sharex=True)
    t = result.column("t")
    support = result.column("support")
    stance = support != "none"
    weight = _weight(result)

    def stance_only(name):
        return np.where(stance, result.column(name), np.nan)

    top.plot(t, stance_only("grf_z"), color="C2", label="normal force (total)")
    top.plot(t, stance_only("f_toe_z"), color="C0", lw=1, label="toe")
    top.plot(t, stance_only("f_heel_z"), color="tab:purple", lw=1, label="heel")
    top.plot(t, stance_only("grf_x"), color="C1", lw=1, label="tangential (total)")
    top.axhline(0.0, color="k", lw=0.6)
    top.set_ylabel("ground force [N]")
    _body_weights(top, weight)
    toe = result.column("q_xF")
    cop = np.where(stance, result.column("zmp_x") - toe, np.nan)
    heel = np.where(stance, result.column("heel_x") - toe, np.nan)
    flat = support == "flat"
    bottom.fill_between(
        t, np.where(flat, heel, np.nan) * 1e3, 0.0, color="0.85", label="the foot (flat)"
    )
    bottom.plot(t, 1e3 * cop, color="C3", label="x_cop - x_toe")
    bottom.set_ylabel("CoP from the toe [mm]")
    return _finish_ground(fig, top, bottom, result, "Ground force and CoP, human foot")


def _finish_ground(fig, top, bottom, result: JumpResult, what: str):
    """The ground figures' events, grids, legends and title."""
    bottom.set_xlabel("t [s]")
    for ax in (top, bottom):
        _events(ax, result)
        ax.grid(alpha=0.3)
    legend(fig)
    top.set_title(_title(result, what), fontsize=10)
    place(fig, right=0.6)  # the body weights' axis
    return fig


ZMP_CLIP_MM = 300.0
"""The ZMP axis shows at most this far from the toe [mm]: beyond, a normal force near zero
puts it off any support (com-ideal's reaches 13,000 mm), drawn at the edge with a note."""


def _body_weights(ax, weight: float) -> None:
    """A second axis, right, in body weights, on an axis in newtons (one unit: N)."""
    ax.secondary_yaxis("right", functions=(lambda f: f / weight, lambda b: b * weight)).set_ylabel(
        "[body weights]"
    )


def _weight(result: JumpResult) -> float:
    """The body's weight [N] (the plant's)."""
    import wbc

    return body_of(result.summary).mass * wbc.robot.GRAVITY


_UNLANDED = frozenset(Status) - {Status.LANDED}
"""The statuses of a jump that did not come to rest (the last row marked in red)."""

FIGURES = {
    "com": "com_figure",
    "toe_torque": "torque_figure",
    "joints": "joints_figure",
    "ground": "ground_figure",
    "stick": "stick_figure",
}
"""A case's figures: file name (without its suffix) -> the function of this module that draws
it (looked up when drawn)."""


def case_figures(result: JumpResult, figure_format: str = "png") -> dict:
    """The figures of one case, by file name (``com.png``, or ``com.svg`` for ``"svg"``)."""
    return {f"{name}.{figure_format}": globals()[draw](result) for name, draw in FIGURES.items()}


def side_by_side(results: dict) -> object:
    """The three controllers side by side: COM offset, COM height, toe torque (push-off)."""
    plt = _mpl()
    fig, axes = plt.subplots(3, 1, figsize=(8.4, 7.5), sharex=True)
    for (controller, contact), result in results.items():
        t = result.column("t")
        mask = result.phase_mask("push_off", "flight")
        label = f"{controller} ({contact}): {result.summary['status']}"
        style = "-" if contact == "ideal" else ":"
        push = result.phase_mask("push_off")
        offset = 1e3 * (result.column("com_x") - result.column("q_xF"))
        axes[0].plot(t[push], offset[push], style, label=label)  # stance only: the toe is F
        axes[1].plot(t[mask], result.column("com_z")[mask], style, label=label)
        axes[2].plot(t[push], result.column("tau_alpha_required")[push], style, label=label)
    axes[0].set_ylabel("x_com - x_toe, push-off [mm]")
    axes[1].set_ylabel("z_com [m]")
    axes[2].set_ylabel("required toe torque [N m]")
    axes[2].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
    legend(fig)
    axes[0].set_title("The paper's three controllers (push-off; COM height also in flight)")
    place(fig, top=0.4)
    return fig
