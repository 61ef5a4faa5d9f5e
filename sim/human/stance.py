"""What the human foot's phases share: the heel, the flat stance and the toe phases' columns."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

import wbc
from wbc.robot import HEEL_FRAME, JumperModels

from ..hybrid import Context, Controls, End, HybridPhase, Transition
from ..schema import Status
from ..toe.phases import FZ_TOLERANCE, _HeelFrame
from .foot import heel_distance, split

PULL_N = 1.0
"""In the flat landing the heel lifts when its normal force falls below minus this [N] (the
QP holds the CoP within the foot to its tolerance; the heel unloaded at the toe's limit is
still flat)."""

HEEL_TOLERANCE = 1e-6
"""Just after heel-off the heel may dip this far below the ground within a step [m] (the
heel-up barrier holds at the control instants, the torques are held between them)."""

REST_SPEED, REST_RATE = 1e-3, 1e-2
"""At rest: COM speed below [m/s] and every joint rate below [rad/s] (as the toe landing)."""


class _Heel:
    """The heel's world (x, z) in a phase's data at a state (the frames updated)."""

    def __init__(self, model, data):
        self.model, self.data = model, data
        self.position = data.oMf[model.getFrameId(HEEL_FRAME)].translation

    def __call__(self, q) -> tuple[float, float]:
        pin.framesForwardKinematics(self.model, self.data, q)
        return float(self.position[0]), float(self.position[2])


class FlatStance(HybridPhase):
    """Both contacts closed, the foot flat: the stance model with α locked at 0.

    The phase's state is the three joints ``(β, γ, δ)`` and their rates; its rows are the
    stance's with α = α̇ = α̈ = 0 and ``tau_alpha`` the ground's moment at the toe (the heel's
    force times L). Events: heel-off (:meth:`heel_off`, the heel's normal force reaches
    zero). Checks: the toe's normal force < 0 (rocking back onto the heel), a slip, the
    COM toppled or collapsed, a joint out of its range; subclasses add :meth:`settled`.
    """

    contacts = ("toe", "heel")
    support = "flat"

    def __init__(self, context: Context, models: JumperModels, controller):
        body = models
        reduced = pin.buildReducedModel(body.stance, [1], np.zeros(body.stance.nq))
        super().__init__(
            context, models, reduced, controller, context.params.integration.stance_substeps
        )
        self.toe_x = models.toe_x
        self.length = heel_distance(models)
        self.mu = context.params.mu
        self.mu_slip = self.mu * (1.0 + 1e-9)
        self.stance = body.stance
        self.stance_data = self.stance.createData()
        self.ground_reaction = wbc.paper.GroundReaction(self.stance, self.stance_data)
        self.heel = _Heel(self.model, self.data)
        self.zero_v = np.zeros(4)
        step = self.integrator.step
        self.step = lambda q, v, tau, h, a=None: step(
            q, v, tau[1:], h, None if a is None else a[1:]
        )

    def evaluate(self, q, v, t: float) -> Controls:
        """The joints' forward dynamics under the controller's torques, the ground's wrench."""
        qdd, tau = self.controller(q, v, t)
        a = np.zeros(4)
        a[1:] = pin.aba(self.model, self.data, q, v, tau[1:])
        q4, v4 = np.concatenate(([0.0], q)), np.concatenate(([0.0], v))
        grf, tau_alpha = self.ground_reaction(q4, v4, a)
        applied = tau.copy()
        applied[0] = tau_alpha
        return Controls(qdd, tau, applied, a, grf, getattr(self.controller, "last", None))

    def coordinates(self, q, v, a, tau) -> list[float]:
        """The flat state in flight coordinates: the toe at ``(x_F, 0)``, α = 0, at rest."""
        x_f = self.toe_x
        row = [x_f, 0.0, 0.0, *q.tolist(), 0.0, 0.0, 0.0, *v.tolist(), 0.0, 0.0]
        return row + [*a.tolist(), *tau.tolist()]

    def ground(self, tau, tau_requested, grf) -> tuple[float, float, float, float]:
        """The CoP ``x_F - τ_α / f_z``, the ground force and the moment the QP asked for."""
        fz = float(grf[1])
        zmp = self.toe_x - float(tau[0]) / fz if fz != 0.0 else math.nan
        return zmp, float(grf[0]), fz, float(tau_requested[0])

    def contact_columns(self, q, controls: Controls) -> list:
        """The human columns: support, the toe's and heel's forces, the heel's position."""
        toe, heel = split(controls.grf, float(controls.tau[0]), self.length)
        return ["flat", *toe, *heel, *self.heel(q)]

    def check(self, t: float, q, v, com: list, vcom: list, controls: Controls) -> End | None:
        """A failure of the flat stance (:meth:`failure`), else :meth:`settled`."""
        return self.failure(q, com, controls, t) or self.settled(t, v, vcom)

    def settled(self, t: float, v, vcom: list) -> End | None:
        """The end this stance reaches at time ``t`` [s] on its own, or None."""
        return None

    def failure(self, q, com, controls: Controls, t: float) -> End | None:
        """Why the flat stance cannot go on."""
        grf = controls.stance_grf
        (_, toe_z), _ = split(grf, float(controls.tau[0]), self.length)
        if grf[1] <= 0.0:
            return End(Status.FALLEN, f"both contacts open at once (f_z = {grf[1]:.1f} N)")
        if toe_z < -FZ_TOLERANCE:
            return End(
                Status.FALLEN, f"the toe lifts (its normal force {toe_z:.1f} N): rocked back"
            )
        if abs(grf[0]) > self.mu_slip * grf[1]:
            ratio = abs(grf[0]) / grf[1]
            return End(
                Status.SLIPPED, f"friction ratio |grf_x|/grf_z = {ratio:.3f} > mu = {self.mu}"
            )
        if abs(com[0] - self.toe_x) > 0.4:
            return End(Status.FALLEN, f"COM {com[0] - self.toe_x:+.3f} m from the toe: toppled")
        if com[2] < 0.35:
            return End(Status.FALLEN, f"COM height {com[2]:.3f} m: collapsed")
        return self.out_of_range(q, t)

    def _heel_force(self, q, v, t: float) -> float:
        """The heel's normal force above :attr:`lift` [N]: positive while it is loaded."""
        c = self.evaluate(q, v, t)
        return float(c.tau[0]) / self.length - self.lift

    lift = FZ_TOLERANCE
    """Heel-off when the heel's normal force falls below this [N]."""

    def event(self, q, v, t: float, tau, q_next, t_next: float, controls_next: Controls):
        """Heel-off: the heel's normal force at the step's end is below :attr:`lift`."""
        if float(controls_next.tau[0]) / self.length >= self.lift:
            return None
        q_off, v_off, t_off = self.locate(q, v, tau, t, self._heel_force)
        return self.heel_off(q_off, v_off, t_off)

    def heel_off(self, q, v, t: float) -> Transition | End:
        """The map to toe support (subclasses)."""
        return End(Status.FALLEN, f"heel-off at t = {t:.4f} s with no toe phase to follow")


class _HumanToe:
    """What the toe phases of a human-foot run add: the human columns."""

    support = "toe"
    model: pin.Model
    data: pin.Data
    heel: _HeelFrame  # the toe phase's, set in its __init__

    def contact_columns(self, q, controls: Controls) -> list:
        grf = controls.stance_grf
        return ["toe", float(grf[0]), float(grf[1]), 0.0, 0.0, *self._heel_xz(q)]

    def _heel_xz(self, q) -> tuple[float, float]:
        pin.framesForwardKinematics(self.model, self.data, q)
        p = self.heel.position
        return float(p[0]), float(p[2])
