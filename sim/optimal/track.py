"""The optimal push-off tracked by the whole-body controller, the limits as hard rows.

The simulator's push-off runs a contact QP (:class:`wbc.ContactQPController` on the flight
model, the toe held): one soft task, the accelerations box-FDDP's control law gives at the
state (its torques and feedback gains, sampled once a node and held over it, as the OCP's RK4
assumes, through Pinocchio's ABA), beside the efforts, a normal force >= 0 and friction as
limits. Where no limit binds the QP's answer is the control law's, and the simulator's RK4 at
1 ms reproduces the optimum (its COM to 4e-7 m, its apex to 2e-4 m at 4 ms nodes); where one
does, the nearest acceleration within. Where the QP has no answer (ProxSuite stopped at its
iteration limit as the normal force reaches zero at the take-off), the control law's own
torques: the toe is leaving the ground.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

import wbc
from wbc.tasks.base import Task, TaskRows

if TYPE_CHECKING:
    from ..profiles import VerticalProfile

NODE_ROUNDING = 1e-6
"""A time within this fraction of a node's step of its start is in it (``0.012 / 0.004`` is
2.9999999999999996)."""

FRICTION_MARGIN = 1e-6
"""The tracking QP's friction limit is ``mu (1 - margin)``."""


class AccelerationTask(Task):
    """``q̈_i = a_i`` for some coordinates ``i`` of ``v``, ``a`` set at each tick.

    Args:
        indices: the coordinates (indices of ``v``).
        name: the task's name.
    """

    def __init__(self, indices, name: str = "acceleration"):
        self.indices = [int(i) for i in indices]
        self.dim = len(self.indices)
        self.name = name
        self.target = np.zeros(self.dim)
        self._A: np.ndarray | None = None

    def rows(self, state) -> TaskRows:
        """The selection rows and the accelerations asked."""
        nv = state.model.nv
        if self._A is None or self._A.shape[1] != nv:
            self._A = np.zeros((self.dim, nv))
            self._A[np.arange(self.dim), self.indices] = 1.0
        return TaskRows(self._A, self.target.copy())


def _tracking_qp(models, contact: str, effort_scale: float, mu: float):
    """The tracking's contact QP (the toe held) and its one task, the stance's accelerations."""
    task = AccelerationTask(range(2, 2 + models.stance.nv), name="optimal_qdd")
    limits = [
        wbc.TorqueLimit(scale=effort_scale),
        wbc.NormalForceLimit("toe"),
        # inside the simulator's slip check (a ratio above mu), which a custom controller's
        # run makes without the limits runs' 1e-9: the QP meets its rows to its tolerance
        wbc.FrictionLimit("toe", mu * (1.0 - FRICTION_MARGIN)),
    ]
    toe = wbc.PointContact("foot", "toe", moment=contact == "ideal")
    qp = wbc.ContactQPController(models.flight, [toe], [wbc.TaskEntry(task, hard=False)],
                                 limits=limits)  # fmt: skip
    return qp, task


def _tracked(models, qp, task, q, v, fallback):
    """The QP's stance accelerations and torques for ``task``'s target.

    Where the QP has no answer (at the take-off, the normal force at 0): ``fallback``'s torques.
    """
    try:
        res = qp.solve(*wbc.jumper.stance_to_flight(models, q, v))
    except wbc.QPError:
        return task.target.copy(), fallback
    tau = np.array(res.tau[2:])  # (α, β, γ, δ): α's row unactuated, the toe's moment below
    tau[0] = res.toe_torque  # 0 in physical contact (no moment variable)
    return np.asarray(res.qdd[2:]), tau


def tracking_factory(optimum):
    """A controller factory for ``sim.simulate(controller=...)`` tracking ``optimum``.

    Up to the horizon's end the contact QP of :func:`_tracking_qp` asks for the accelerations
    of the optimum's control law, sampled once a node (:meth:`OptimalPushOff.controller`);
    after it, no torque: the optimum's take-off leaves with the ground pulling (its normal
    force with no torque at most zero), so the toe leaves in that step.
    """

    def optimal(models, profile, params):
        stance, data = models.stance, models.stance.createData()
        qp, task = _tracking_qp(models, optimum.contact, optimum.effort_scale, optimum.mu)
        law = optimum.controller()

        end = optimum.duration * (1.0 - NODE_ROUNDING)

        def control(q, v, t):
            tau = law(q, v, t)
            task.target[:] = pin.aba(stance, data, q, v, tau)
            if t >= end:  # the push has stopped: no torque, and the toe leaves the ground
                return task.target.copy(), tau
            return _tracked(models, qp, task, q, v, tau)

        return control

    optimal.name = "optimal"
    # the rise it asks for: the optimum's own (a target missed is a tracking that fell short)
    optimal.requested_jump_height = optimum.apex - optimum.takeoff_com[1]
    return optimal


HOLD_ROUNDING = 1e-6
"""A time within this fraction of the reference's row step before a row is at that row."""

REFERENCE_GAINS = (400.0, 40.0)
"""The reference tracking's PD on the joints [1/s^2], [1/s] (the flight PD's): about 20 rad/s,
fast beside a push-off of 0.1-0.3 s."""

COORDINATES = ("alpha", "beta", "gamma", "delta")
"""The stance's coordinates in a trajectory's columns (``q_alpha``, ``v_alpha``, ...)."""


def reference_factory(reference, contact: str = "physical", effort_scale: float = 1.0,
                      mu: float = 0.8, gains=REFERENCE_GAINS):  # fmt: skip
    """A controller factory tracking a jump's push-off, read from its trajectory.

    The push-off's rows of ``reference`` (a :class:`~sim.result.JumpResult` or the path of a
    ``trajectory.csv``, e.g. ``jumper optimize``'s) give, at each time, the stance's
    coordinates and velocities (linearly interpolated; held at the last row after it) and the
    torques of the row at or before it (held, as the reference's controller held them: the
    optimum's nodes hold theirs over 4 ms); the contact QP of :func:`tracking_factory` asks for
    ``ABA(q, q̇, τ_ref) + kp (q_ref - q) + kd (v_ref - v)`` (at the reference's state, its own
    accelerations), the efforts (times ``effort_scale``), a normal force >= 0 and friction
    (``mu``) as hard rows, and falls back on the reference's torques where it has no answer.
    From the reference's take-off (its first row after the push-off) on, no torque: the push
    stops where the reference's did.

    Raises:
        InvalidParameter: a reference without a push-off of two rows or more, or bad gains.
        TrajectoryFileError: a path that is not a readable trajectory.
    """
    from ..exceptions import InvalidParameter
    from ..result import JumpResult
    from ..schema import Phase
    from ..trajectory import load_trajectory

    run = reference if isinstance(reference, JumpResult) else load_trajectory(reference)
    push = np.flatnonzero(np.asarray(run.column("phase")) == Phase.PUSH_OFF)
    if len(push) < 2:
        raise InvalidParameter("reference", reference, "a trajectory with a push-off (2+ rows)")
    kp, kd = gains
    for name, gain in (("kp", kp), ("kd", kd)):
        if not (isinstance(gain, int | float) and np.isfinite(gain) and gain >= 0):
            raise InvalidParameter(f"reference {name}", gain, "a finite gain >= 0")
    times = np.asarray(run.column("t"))[push]
    tables = {
        kind: np.column_stack([np.asarray(run.column(f"{kind}_{c}"))[push] for c in COORDINATES])
        for kind in ("q", "v", "tau")
    }

    def at(kind: str, t: float) -> np.ndarray:
        table = tables[kind]
        return np.array([np.interp(t, times, table[:, j]) for j in range(table.shape[1])])

    def held(t: float) -> np.ndarray:
        """The torques of the reference's row at or before ``t``: held, as its controller did."""
        k = int(np.searchsorted(times, t + HOLD_ROUNDING * (times[1] - times[0]), "right"))
        return tables["tau"][max(k - 1, 0)]

    # the reference's take-off: its first row after the push-off (where it has one)
    after = push[-1] + 1
    takeoff = float(run.column("t")[after]) if after < len(run.rows) else math.inf

    def reference_push_off(models, profile, params):
        qp, task = _tracking_qp(models, contact, effort_scale, mu)
        stance, data = models.stance, models.stance.createData()
        none = np.zeros(stance.nv)

        def control(q, v, t):
            if t >= takeoff:  # the reference is in the air: the push has stopped
                return pin.aba(stance, data, q, v, none), none
            tau = held(t)
            target = pin.aba(stance, data, q, v, tau) + kp * (at("q", t) - q)
            task.target[:] = target + kd * (at("v", t) - v)
            return _tracked(models, qp, task, q, v, tau)

        return control

    # a factory's name and duration, as attributes of the function (mypy does not model those)
    reference_push_off.name = "reference"  # type: ignore[attr-defined]
    reference_push_off.duration = float(times[-1] - times[0])  # type: ignore[attr-defined]
    # the rise it asks for: the reference's own, where its summary says it (else none)
    rise = run.summary.get("measured_jump_height")
    reference_push_off.requested_jump_height = rise  # type: ignore[attr-defined]
    return reference_push_off


def paper_profile(duration: float, z0: float) -> VerticalProfile:
    """A valid paper profile of this duration (the warm start's and the simulator's).

    The paper's 0.38 m stroke first (the profiles before: the same ones at 0.18-0.3 s), then
    shorter and longer strokes: every duration in :data:`DURATIONS` has one.
    """
    from ..exceptions import InvalidParameter
    from ..profiles import VerticalProfile

    for stroke in (0.38, 0.2, 0.5):
        for height in (0.35, 0.45, 0.55, 0.3, 0.25, 0.2, 0.7, 0.15, 0.1, 0.05, 1.0):
            try:
                return VerticalProfile(height, duration, stroke, z0=z0)
            except InvalidParameter:
                continue
    raise InvalidParameter("duration", duration, "a push-off duration of the paper's profiles")


DURATIONS = (0.1, 0.6)
"""The push-off durations [s] an optimum can have: a paper profile (the warm start's, the
tracked run's) exists for each (its COM rising throughout: at 0.8 s none does)."""


TRACKED_T_MAX = 6.0
"""A tracked run's ``t_max`` [s]: the optimum flies about 1 s and its landing comes to rest
about 2 s after its touchdown (the paper's runs: 3 s in all)."""


def tracking_params(duration: float, effort_scale: float = 1.0):
    """The simulator's parameters of a tracked push-off of this duration (its profile valid).

    The limits on: the flight and the landing within the efforts times ``effort_scale``, as
    the tracked push-off is.
    """
    from ..parameters import JumpParameters

    profile = paper_profile(duration, 0.0)
    return JumpParameters(
        pushoff_duration=duration,
        jump_height=profile.jump_height,
        stroke=profile.stroke,
        t_max=TRACKED_T_MAX,
        limits=True,
        effort_scale=effort_scale,
    )
