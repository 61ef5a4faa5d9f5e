"""The phases of the paper's toe-only jump: push-off, flight, landing.

``PushOff`` --take-off--> ``Flight`` --touchdown--> ``Landing`` --rest--> end, and from
``Landing`` a take-off again leads to ``Flight``: the graph :data:`TOE_JUMP`, its phases made by
:func:`toe_phases`. Push-off and landing are :class:`ToeStance`
phases (the stance model: the virtual toe hinge α at F, then the joints); flight integrates the
floating model under gravity. Take-off: the normal ground force that the stance dynamics needs
falls below :data:`FZ_TOLERANCE`. Touchdown: the toe height reaches zero, then an inelastic
impact at the toe (Pinocchio's impulse dynamics). Both are located inside the step by
bisection.

Contact modes: ``ideal`` - the toe hinge holds whatever torque the controller asks for (the
paper's "required torque", recorded as ``tau_alpha``); ``physical`` - the hinge is passive
(``tau_alpha`` = 0 is applied; the request is kept as ``tau_alpha_required``), the contact is
unilateral with Coulomb friction μ.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import ClassVar, cast

import numpy as np
import pinocchio as pin

import wbc

from ..custom import build as build_custom
from ..hybrid import Context, Controls, End, HybridPhase
from ..scenario import Scenario, Transition
from ..schema import Phase, Status
from .controllers import FlightController, LandingController, PushOffController, toe_jacobian_xz
from .limit_controllers import LandingLimitsController, PushOffLimitsController, SaturatedFlight

Control = Callable[[np.ndarray, np.ndarray, float], tuple[np.ndarray, np.ndarray]]
"""A phase's controller: ``(q, v, t) -> (q̈, τ)``."""

FZ_TOLERANCE = 1e-6
"""Take-off when the normal force falls below this [N]: a force that is zero to rounding at a
step boundary is found in the same step by every solver."""

_AIRBORNE = (math.nan, 0.0, 0.0, 0.0)  # no ZMP, no ground force, no toe torque


class _HeelFrame:
    """The heel frame's world position in a phase's data (bound once: Pinocchio updates it)."""

    def __init__(self, phase: HybridPhase):
        self.model, self.data = phase.model, phase.data
        frame = phase.model.getFrameId(wbc.robot.HEEL_FRAME)
        self.position = phase.data.oMf[frame].translation

    def height(self, q) -> float:
        """Heel height above the ground at ``q`` [m] (updates the frames)."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.position[2]


class ToeStance(HybridPhase):
    """Stance on the toe: the stance model, its toe hinge α at the contact point F.

    Events: take-off (normal force reaches zero) to :class:`Flight`. Checks at every step: the
    heel on the ground, the foot over the toe, the COM toppled or collapsed, a joint out of its
    range (:data:`sim.hybrid.RANGE_TOLERANCE`), and in physical contact a slip (|f_x| > μ f_z).
    Subclasses add :meth:`settled`.
    """

    contacts = ("toe",)
    heel_tolerance: float = 0.0
    """How far below the ground the heel may be before it has hit it [m] (0: not at all)."""
    heel_ends_stance: ClassVar[bool] = True
    """The heel reaching the ground ends the stance as fallen (False: a phase whose event it
    is, the human foot's heel strike)."""

    def __init__(self, context: Context, models: wbc.jumper.JumperModels, controller):
        stance_substeps = context.params.integration.stance_substeps
        super().__init__(context, models, models.stance, controller, stance_substeps)
        self.toe_x = models.toe_x
        self.passive_toe = context.physical
        self.mu = context.params.mu
        # with the friction cone in the QP (--limits) a ratio at mu is the limit held, to rounding
        self.mu_slip = self.mu * (1.0 + 1e-9 if context.params.qp_limits.enabled else 1.0)
        self.ground_reaction = wbc.paper.GroundReaction(self.model, self.data)
        self.heel = _HeelFrame(self)

    def evaluate(self, q, v, t: float) -> Controls:
        """The controls and the ground force at a stance state.

        The actual acceleration is ABA's under the applied torques; when nothing is withheld
        (ideal contact) the applied torques are the controller's Eq. 18 torques ``H q̈ + C + g``
        of its own q̈, so ABA would return that q̈ (to rounding) and is skipped. With the contact
        QP (``--limits``) nothing is withheld either (a passive toe has no moment variable) and
        the QP's q̈ and toe force satisfy the floating dynamics with the applied torques (its
        ``dynamics_residual``, ~1e-12): they are the acceleration and the ground force, ABA and
        the RNEA skipped (ABA's would agree to rounding: docs/tolerances.md). With a model
        error (a plant unlike the model, noisy sensors) neither stands: the plant's ABA and
        ground force always run.
        """
        qdd, tau = self.controller(q, v, t)
        qp = getattr(self.controller, "last", None)
        if not self.exact:  # model error: the plant's own response to the torques applied
            applied = tau.copy()
            if self.passive_toe:
                applied[0] = 0.0
            a = pin.aba(self.model, self.data, q, v, applied)
            grf, _ = self.ground_reaction(q, v, a)
            return Controls(qdd, tau, applied, a, grf, qp)
        if qp is not None:  # the contact QP's own dynamics (above)
            return Controls(qdd, tau, tau, qdd, qp.forces["toe"][:2], qp)
        if self.passive_toe:
            applied = tau.copy()
            applied[0] = 0.0
            a = pin.aba(self.model, self.data, q, v, applied)
        else:
            applied, a = tau, qdd
        grf, _ = self.ground_reaction(q, v, a)
        return Controls(qdd, tau, applied, a, grf)

    def coordinates(self, q, v, a, tau) -> list[float]:
        """The stance state in flight coordinates: the toe at ``(x_F, 0)``, at rest."""
        x_f = self.toe_x
        return [x_f, 0.0, *q.tolist(), 0.0, 0.0, *v.tolist(), 0.0, 0.0, *a.tolist(), *tau.tolist()]

    def ground(self, tau, tau_requested, grf) -> tuple[float, float, float, float]:
        """ZMP ``x_F - τ_α / f_z``, the ground force and the toe torque asked for."""
        fz = float(grf[1])
        zmp = self.toe_x - float(tau[0]) / fz if fz != 0.0 else math.nan
        return zmp, float(grf[0]), fz, float(tau_requested[0])

    def check(self, t: float, q, v, com: list, vcom: list, controls: Controls) -> End | None:
        """A failure of the stance (:meth:`failure`), else :meth:`settled`."""
        return self.failure(q, com, controls.grf, t) or self.settled(t, v, vcom)

    def settled(self, t: float, v, vcom: list) -> End | None:
        """The end this stance reaches at time ``t`` [s] on its own, or None."""
        return None

    def failure(self, q, com, grf, t: float) -> End | None:
        """Why the stance cannot go on at ``q`` (COM ``com`` [m], ground force ``grf`` [N])."""
        if self.heel_ends_stance and self.heel.height(q) < -self.heel_tolerance:
            return End(
                Status.FALLEN, f"heel hit the ground (foot rotated flat, alpha = {q[0]:.3f} rad)"
            )
        if q[0] > math.pi / 2:
            return End(Status.FALLEN, f"foot rotated over the toe (alpha = {q[0]:.3f} rad)")
        if abs(com[0] - self.toe_x) > 0.4:
            return End(Status.FALLEN, f"COM {com[0] - self.toe_x:+.3f} m from the toe: toppled")
        if com[2] < 0.35:
            return End(Status.FALLEN, f"COM height {com[2]:.3f} m: collapsed")
        out = self.out_of_range(q, t)
        if out is not None:
            return out
        if self.passive_toe and grf[1] > 0 and abs(grf[0]) > self.mu_slip * grf[1]:
            ratio = abs(grf[0]) / grf[1]
            return End(
                Status.SLIPPED, f"friction ratio |grf_x|/grf_z = {ratio:.3f} > mu = {self.mu}"
            )
        return None

    def event(self, q, v, t: float, tau, q_next, t_next: float, controls_next: Controls):
        """Take-off: the normal force at the step's end is below :data:`FZ_TOLERANCE`."""
        grf = cast(np.ndarray, controls_next.grf)  # in stance: the ground's force, never None
        if not grf[1] < FZ_TOLERANCE:
            return None
        q_off, v_off, t_off = self.locate(q, v, tau, t, self._lift)
        return self.take_off(q_off, v_off, t_off)

    def _lift(self, q, v, t: float) -> float:
        """Normal force above the take-off tolerance [N]: positive while in contact."""
        grf = cast(np.ndarray, self.evaluate(q, v, t).grf)  # in stance: never None
        return grf[1] - FZ_TOLERANCE

    def take_off(self, q, v, t: float) -> Transition | End:
        """The map to flight: the floating state, the take-off COM recorded, joints to rest."""
        context = self.context
        flight_model = context.body.flight
        q_flight, v_flight = wbc.jumper.stance_to_flight(self.models, q, v)
        data = flight_model.createData()
        pin.centerOfMass(flight_model, data, q_flight, v_flight)
        context.recorder.take_off(t, data.com[0], data.vcom[0])
        return Transition("take-off", q_flight, v_flight, t, {"models": self.models})


class PushOff(ToeStance):
    """The push-off: one of the paper's controllers (Eq. 11, 14, 17) on the toe.

    Ends as fallen when there is no take-off within 0.2 s after the profile's end.
    """

    name = Phase.PUSH_OFF
    pushoff = True

    def __init__(self, context: Context):
        controller: Control
        if context.factory is not None:  # your own (sim.custom)
            controller = build_custom(
                context.factory, context.controller, context.models, context.profile, context.params
            )
        elif context.params.qp_limits.enabled:
            controller = PushOffLimitsController(
                context.models,
                context.controller,
                context.profile,
                context.params,
                context.physical,
                context.priorities,
            )
        else:
            controller = PushOffController.from_parameters(
                context.models, context.controller, context.solver, context.profile, context.params
            )
        super().__init__(context, context.body, controller)
        self.deadline = context.profile.duration + 0.2

    def settled(self, t: float, v, vcom: list) -> End | None:
        """No take-off within 0.2 s after the push-off."""
        if t > self.deadline:
            return End(Status.FALLEN, "no take-off within 0.2 s after the push-off")
        return None


class Landing(ToeStance):
    """Landing on the toe after touchdown: ZMP at F, the COM brought to rest over it.

    Args:
        com_z_rest: the COM height to come to rest at [m].
        touchdown_time: when the toe touched down [s].
    """

    name = Phase.LANDING

    def __init__(
        self,
        context: Context,
        models: wbc.jumper.JumperModels,
        com_z_rest: float,
        touchdown_time: float,
    ):
        # the controller's model of the stance where the plant touched down
        nominal = models if context.plant is None else context.models.with_toe_at(models.toe_x)
        controller: Control
        if context.params.qp_limits.enabled:
            controller = LandingLimitsController(
                nominal, context.params, com_z_rest, context.physical, context.priorities
            )
        else:
            controller = LandingController.from_parameters(
                nominal, context.solver, context.params, com_z_rest
            )
        super().__init__(context, models, controller)
        self.touchdown_time = touchdown_time

    def settled(self, t: float, v, vcom: list) -> End | None:
        """At rest balanced: 0.2 s after touchdown, COM speed < 1 mm/s and joints < 0.01 rad/s."""
        if t - self.touchdown_time > 0.2:
            if math.hypot(*vcom) < 1e-3 and np.abs(v).max() < 1e-2:
                return End(Status.LANDED, "came to rest balanced on the toe")
        return None


def _toe_height(q, v, t: float) -> float:
    return q[1]


class Flight(HybridPhase):
    """Flight: the floating model under gravity alone, joints brought to rest and to a posture.

    Events: touchdown (the toe height reaches zero, armed once the toe is 0.1 mm up or 20 ms
    after take-off) to :class:`Landing` through the toe impact; the heel reaching the ground
    before the toe ends the jump as fallen.

    Args:
        landing_posture: joint angles the flight controller holds [rad] (the take-off posture).
        start: the take-off time [s].
    """

    name = Phase.FLIGHT

    def __init__(
        self,
        context: Context,
        models: wbc.jumper.JumperModels,
        landing_posture: np.ndarray,
        start: float,
    ):
        p = context.params
        # the joints within their ranges and the torques within the efforts, with the limits on
        # or not: the URDF's efforts, scaled as the limits are (--effort-scale) when they are on
        flight: Control = SaturatedFlight(
            FlightController(
                context.models, landing_posture, p.flight.kp, p.flight.kd, p.qp_limits.range_rate
            ),
            context.models,
            p.qp_limits.effort_scale if p.qp_limits.enabled else 1.0,
        )
        model = context.body.flight
        super().__init__(context, models, model, flight, p.integration.flight_substeps)
        self.start = start
        self.armed = False
        self.heel = _HeelFrame(self)

    def evaluate(self, q, v, t: float) -> Controls:
        """The flight controls: nothing withheld, no ground force.

        The controller's q̈ is the forward dynamics of its torques on its model: the plant's
        ABA runs only when the plant differs from that model, or the controller read noise.
        """
        qdd, tau = self.controller(q, v, t)
        if not self.exact:
            return Controls(qdd, tau, tau, pin.aba(self.model, self.data, q, v, tau), None)
        return Controls(qdd, tau, tau, qdd, None)

    def coordinates(self, q, v, a, tau) -> list[float]:
        """The floating state as it is; ``tau_alpha`` is 0 (no toe torque in the air)."""
        return [*q.tolist(), *v.tolist(), *a.tolist(), 0.0, *tau.tolist()[3:]]

    def ground(self, tau, tau_requested, grf) -> tuple[float, float, float, float]:
        """No ZMP (NaN), no ground force, no toe torque."""
        return _AIRBORNE

    def event(self, q, v, t: float, tau, q_next, t_next: float, controls_next: Controls):
        """Touchdown of the toe, or the heel reaching the ground first."""
        if q_next[1] > 1e-4 or t_next - self.start > 0.02:
            self.armed = True
        if self.armed and q_next[1] <= 0.0:
            q_touch, v_touch, t_touch = self.locate(q, v, tau, t, _toe_height)
            q_touch[1] = 0.0
            return self.touch_down(q_touch, v_touch, t_touch)
        if self.heel.height(q_next) < 0.0 and q_next[1] > 0.0:
            return End(Status.FALLEN, "heel reached the ground before the toe")
        return None

    def touch_down(self, q, v, t: float) -> Transition | End:
        """The map to landing: the toe impact, then stance on the toe where it touched down."""
        context = self.context
        failure, stance_models, q_stance, v_stance = self.impact(q, v)
        context.recorder.touch_down(t)
        if failure is not None:
            return failure
        flight_model = context.models.flight  # the controller's estimate of its COM height
        z_touch = pin.centerOfMass(flight_model, flight_model.createData(), q)[2]
        rest = z_touch - context.params.landing.depth
        data = {"models": stance_models, "rest": rest}
        return Transition("touchdown", q_stance, v_stance, t, data)

    def impact(self, q, v):
        """Inelastic impact at the toe; returns (failure or None, stance models, q, v)."""
        context = self.context
        models, data = context.body, self.data
        J = toe_jacobian_xz(models, data, q)
        if context.params.landing.impact_joints == "locked":
            # the joint servos are stiff over the impact's few milliseconds: impulsive joint
            # torques stop the joints together with the toe (a plastic impact of the whole body)
            J = np.vstack((J, np.eye(6)[3:]))
        v_after = pin.impulseDynamics(models.flight, data, q, v, J, 0.0, 0.0).copy()
        impulse = np.array(data.impulse_c).copy()[:2]
        # Pinocchio's impulse is the one the constraint applies (world x, z at the toe)
        normal, tangent = impulse[1], impulse[0]
        if normal <= 0.0:
            reason = f"touchdown impulse {normal:.3f} N s is not compressive"
            return End(Status.FALLEN, reason), None, q, v
        mu = context.params.mu
        if context.physical and abs(tangent) > mu * normal:
            reason = f"touchdown impulse ratio {abs(tangent) / normal:.3f} > mu"
            return End(Status.SLIPPED, reason), None, q, v
        v_after[:2] = 0.0  # the toe velocity after impact is zero (to ~1e-15)
        stance_models, q_stance, v_stance = wbc.jumper.flight_to_stance(models, q, v_after)
        return None, stance_models, q_stance, v_stance


TOE_JUMP = Scenario(
    "toe",
    (
        ("push-off", "take-off", "flight"),
        ("flight", "touchdown", "landing"),
        ("landing", "take-off", "flight"),
        ("landing", "at rest", None),
    ),
)
"""The paper's jump on its toe, from the crouch at rest."""


def toe_phases(context: Context, q0: np.ndarray) -> tuple[dict, Transition]:
    """:data:`TOE_JUMP`'s phase builders for one run, and the transition into its first phase."""
    build = {
        "push-off": lambda into: PushOff(context),
        "flight": lambda into: Flight(context, into.data["models"], into.q[3:].copy(), into.t),
        "landing": lambda into: Landing(context, into.data["models"], into.data["rest"], into.t),
    }
    return build, Transition("start", q0.copy(), np.zeros(4), 0.0)
