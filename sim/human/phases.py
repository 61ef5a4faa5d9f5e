"""The human foot's phases (:mod:`sim.human`).

Flat support, the toe push-off after heel-off, the flight, the forefoot landing, the heel
strike, the flat landing.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

import wbc
from wbc.robot import HEEL_FRAME, JOINT_NAMES, TOE_FRAME, JumperModels

from ..controllers import toe_jacobian_xz
from ..hybrid import Context, Controls, End, HybridPhase, Transition
from ..limit_controllers import PushOffLimitsController
from ..phases import FZ_TOLERANCE, RANGE_MARGIN, Flight, ToeStance
from ..schema import Phase, Status
from .controllers import (
    ABSORB_KD,
    ABSORB_KP,
    LANDING_ANKLE_WEIGHT,
    REST_KD,
    REST_KP,
    CapturePoint,
    LandingPreparation,
    ToeLandingController,
    WeightShift,
)
from .foot import EPS_ABS, PITCH, flat_crouch, heel_distance, split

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
        self.range_lo = [float(x) - RANGE_MARGIN for x in models.lower_limit]
        self.range_hi = [float(x) + RANGE_MARGIN for x in models.upper_limit]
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
        return self.failure(q, com, controls) or self.settled(t, v, vcom)

    def settled(self, t: float, v, vcom: list) -> End | None:
        """The end this stance reaches at time ``t`` [s] on its own, or None."""
        return None

    def failure(self, q, com, controls: Controls) -> End | None:
        """Why the flat stance cannot go on."""
        grf = controls.grf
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
        for name, value, lo, hi in zip(
            JOINT_NAMES, q.tolist(), self.range_lo, self.range_hi, strict=True
        ):
            if value < lo or value > hi:
                return End(Status.FALLEN, f"{name} at {value:.3f} rad, outside its range")
        return None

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


class FlatPushOff(FlatStance):
    """The flat push-off: the weight shifted onto the forefoot until heel-off."""

    name = Phase.PUSH_OFF

    def __init__(self, context: Context, q0: np.ndarray):
        h = context.params.human
        controller = WeightShift(context.models, context.params, q0)
        super().__init__(context, context.body, controller)
        self.deadline = h.shift

    def settled(self, t: float, v, vcom: list) -> End | None:
        """No heel-off within ``human_shift``."""
        if t > self.deadline:
            return End(Status.FALLEN, f"no heel-off within human_shift = {self.deadline} s")
        return None

    def heel_off(self, q, v, t: float) -> Transition:
        """The map to the toe push-off: the same state, α = α̇ = 0 (no impact)."""
        context = self.context
        context.recorder.heel_off(t)
        q4, v4 = np.concatenate(([0.0], q)), np.concatenate(([0.0], v))
        data = self.stance.createData()
        z = pin.centerOfMass(self.stance, data, q4)[2]
        return Transition(HumanPushOff(context, t, float(z)), q4, v4, t)


class _ShiftedProfile:
    """A vertical profile started at ``t0`` [s] (its time is ``t - t0``)."""

    def __init__(self, profile, t0: float):
        self.profile, self.t0 = profile, t0
        self.duration = t0 + profile.duration

    def acceleration(self, t: float) -> float:
        return self.profile.acceleration(t - self.t0)


class _HumanToe:
    """What the toe phases of a human-foot run add: the human columns."""

    support = "toe"

    def contact_columns(self, q, controls: Controls) -> list:
        grf = controls.grf
        return ["toe", float(grf[0]), float(grf[1]), 0.0, 0.0, *self._heel_xz(q)]

    def _heel_xz(self, q) -> tuple[float, float]:
        pin.framesForwardKinematics(self.model, self.data, q)
        p = self.heel.position
        return float(p[0]), float(p[2])


class HumanPushOff(_HumanToe, ToeStance):
    """The paper's toe push-off after heel-off, on its controller (``--limits``, physical).

    The vertical profile starts at heel-off, from the COM height there. One limit is added:
    the heel stays above the ground (:class:`wbc.CoordinateBarrier` on α >= 0): at heel-off
    the paper's tasks alone can ask for α̈ < 0, the heel pushing into the ground.
    """

    name = Phase.PUSH_OFF
    pushoff = True
    heel_tolerance = HEEL_TOLERANCE

    def __init__(self, context: Context, t0: float, z0: float):
        profile = _ShiftedProfile(context.params.profile(z0), t0)
        self.profile = profile
        h = context.params.human
        params = context.params.replace(kp_x=h.kp_x, kd_x=h.kd_x)
        heel_up = wbc.CoordinateBarrier(PITCH, 0.0, params.qp_limits.range_rate, "heel_up")
        controller = PushOffLimitsController(
            context.models,
            context.controller,
            profile,
            params,
            True,
            context.priorities,
            extra_limits=[heel_up],
            eps_abs=EPS_ABS,
        )
        super().__init__(context, context.body, controller)
        self.deadline = profile.duration + 0.2

    def settled(self, t: float, v, vcom: list) -> End | None:
        """No take-off within 0.2 s after the profile."""
        if t > self.deadline:
            return End(Status.FALLEN, "no take-off within 0.2 s after the push-off")
        return None

    def take_off(self, q, v, t: float) -> Transition:
        """The map to :class:`HumanFlight` (as the toe stance's)."""
        context = self.context
        q_flight, v_flight = wbc.jumper.stance_to_flight(self.models, q, v)
        data = context.body.flight.createData()
        pin.centerOfMass(context.body.flight, data, q_flight, v_flight)
        context.recorder.take_off(t, data.com[0], data.vcom[0])
        flight = HumanFlight(context, self.models, q_flight[3:].copy(), t)
        return Transition(flight, q_flight, v_flight, t)


class HumanFlight(Flight):
    """Flight of a human-foot run, prepared for a forefoot landing.

    The flight controller's references turn with :class:`LandingPreparation`: the foot's
    pitch to ``human_touchdown_pitch``, the toe ahead of the COM; the touchdown is the toe's
    impact (:func:`toe_impact`).
    """

    support = "none"

    def __init__(self, context: Context, models: JumperModels, posture, start: float):
        super().__init__(context, models, posture, start)
        inner = self.controller
        flight = getattr(inner, "flight", inner)  # SaturatedFlight wraps it under the limits
        pitch = LandingPreparation(flight, context.models, context.params.human.touchdown_pitch)
        if inner is flight:
            self.controller = pitch
        else:
            inner.flight = pitch

    def contact_columns(self, q, controls: Controls) -> list:
        """The human columns in flight: no support, no forces, the heel's position."""
        pin.framesForwardKinematics(self.model, self.data, q)
        p = self.heel.position
        return ["none", 0.0, 0.0, 0.0, 0.0, float(p[0]), float(p[2])]

    def touch_down(self, q, v, t: float) -> Transition | End:
        """The toe's impact, then :class:`ToeLanding` towards the landing crouch's height."""
        context = self.context
        failure, stance_models, q_stance, v_stance = toe_impact(context, self.data, q, v)
        context.recorder.touch_down(t)
        if failure is not None:
            return failure
        h = context.params.human
        crouch = flat_crouch(context.models, h.landing_knee, h.landing_hip)
        stance = context.models.stance
        rest = float(pin.centerOfMass(stance, stance.createData(), crouch)[2])
        landing = ToeLanding(context, stance_models, rest, t)
        return Transition(landing, q_stance, v_stance, t)


def _locked(context: Context, J: np.ndarray) -> np.ndarray:
    """The impact's constraint rows, with the joints' rows too where they are locked."""
    if context.params.landing.impact_joints == "locked":
        return np.vstack((J, np.eye(J.shape[1])[3:]))
    return J


def toe_impact(context: Context, data, q, v):
    """The forefoot touchdown: an inelastic impact at the toe, the joints free.

    Returns (failure or None, stance models at the touchdown point, q, v).
    """
    models = context.body
    J = _locked(context, toe_jacobian_xz(models, data, q))
    v_after = pin.impulseDynamics(models.flight, data, q, v, J, 0.0, 0.0).copy()
    normal, tangent = float(data.impulse_c[1]), float(data.impulse_c[0])
    context.recorder.impact("toe", q, v, v_after, {"toe": (tangent, normal)}, models)
    if normal < 0.0:
        return End(Status.FALLEN, f"touchdown impulse {normal:.3f} N s would pull"), None, q, v
    if abs(tangent) > context.params.mu * normal:
        reason = f"touchdown impulse ratio {abs(tangent) / normal:.3f} > mu"
        return End(Status.SLIPPED, reason), None, q, v
    v_after[:2] = 0.0  # the toe at rest after the impact (to ~1e-15)
    stance_models, q_stance, v_stance = wbc.jumper.flight_to_stance(models, q, v_after)
    return None, stance_models, q_stance, v_stance


class ToeLanding(_HumanToe, ToeStance):
    """On the forefoot after touchdown: the heel lowered until it strikes the ground.

    The toe stance's checks, but the heel reaching the ground is this phase's event (the heel
    strike), not a fall.
    """

    name = Phase.LANDING
    heel_ends_stance = False

    def __init__(
        self, context: Context, models: JumperModels, com_z_rest: float, touchdown_time: float
    ):
        nominal = models if context.plant is None else context.models.with_toe_at(models.toe_x)
        h = context.params.human
        posture = flat_crouch(nominal, h.landing_knee, h.landing_hip)[1:]
        controller = ToeLandingController(nominal, context.params, com_z_rest, posture)
        super().__init__(context, models, controller)
        self.com_z_rest = com_z_rest
        self.touchdown_time = touchdown_time

    def event(self, q, v, t: float, tau, q_next, t_next: float, controls_next: Controls):
        """Heel strike (the pitch reaches zero), else take-off as the toe stance's."""
        if q_next[0] <= 0.0:
            q_s, v_s, t_s = self.locate(q, v, tau, t, lambda q, v, t: q[0])
            return self.heel_strike(q_s, v_s, t_s)
        return super().event(q, v, t, tau, q_next, t_next, controls_next)

    def take_off(self, q, v, t: float) -> End:
        """The toe lifting before the heel strikes: a bounce, which this model does not follow."""
        return End(Status.FALLEN, f"the toe lifted again at t = {t:.4f} s (a bounce)")

    def heel_strike(self, q, v, t: float) -> Transition | End:
        """The heel impact: toe and heel closed, the joints free; then the flat landing."""
        context = self.context
        context.recorder.heel_strike(t)
        models = self.models  # the plant's, with the toe where it touched down
        q_f, v_f = wbc.jumper.stance_to_flight(self.models, q, v)
        q_f[PITCH] = 0.0  # the heel on the ground (located to dt / 2^48)
        flight = models.flight
        data = flight.createData()
        J = np.zeros((3, 6))
        pin.computeJointJacobians(flight, data, q_f)
        pin.framesForwardKinematics(flight, data, q_f)
        for row, (frame, axis) in enumerate(((TOE_FRAME, 0), (TOE_FRAME, 2), (HEEL_FRAME, 2))):
            fid = flight.getFrameId(frame)
            J[row] = pin.getFrameJacobian(flight, data, fid, pin.LOCAL_WORLD_ALIGNED)[axis]
        v_after = pin.impulseDynamics(flight, data, q_f, v_f, _locked(context, J), 0.0, 0.0)
        v_after = v_after.copy()
        impulse = np.array(data.impulse_c).copy()
        toe = (float(impulse[0]), float(impulse[1]))
        heel = (0.0, float(impulse[2]))
        context.recorder.impact("heel", q_f, v_f, v_after, {"toe": toe, "heel": heel}, models)
        if heel[1] < 0.0:
            return End(Status.FALLEN, f"heel-strike impulse {heel[1]:.3f} N s would pull")
        if toe[1] < 0.0:
            return End(
                Status.FALLEN,
                f"the toe's impulse at heel strike {toe[1]:.3f} N s would pull: the toe opens "
                "and the foot rocks back onto the heel",
            )
        if abs(toe[0]) > context.params.mu * (toe[1] + heel[1]):
            return End(Status.SLIPPED, "heel-strike impulse outside the friction cone")
        joints, rates = q_f[3:].copy(), v_after[3:].copy()
        landing = FlatLanding(context, self.models, self.com_z_rest, t)
        return Transition(landing, joints, rates, t)


class FlatLanding(FlatStance):
    """Flat-footed after heel strike: the COM brought to rest above the middle of the foot.

    The CoP may rest at the toe (the QP's CoP limit there, the heel unloaded and the foot still
    held flat): the heel lifts only when its force would pull, below :data:`PULL_N`.
    """

    name = Phase.LANDING
    lift = -PULL_N

    def __init__(self, context: Context, models: JumperModels, com_z_rest: float, strike: float):
        nominal = models if context.plant is None else context.models.with_toe_at(models.toe_x)
        h = context.params.human
        posture = flat_crouch(nominal, h.landing_knee, h.landing_hip)[1:]
        middle = nominal.toe_x - 0.5 * heel_distance(nominal)
        controller = CapturePoint(
            nominal,
            context.params,
            middle,
            com_z_rest,
            (ABSORB_KP, ABSORB_KD),
            posture,
            hard=False,
            ankle_weight=LANDING_ANKLE_WEIGHT,
            posture_gains=(REST_KP, REST_KD),
        )
        super().__init__(context, models, controller)
        self.strike = strike

    def settled(self, t: float, v, vcom: list) -> End | None:
        """At rest: 0.2 s after the strike, COM speed and joint rates below the thresholds."""
        if t - self.strike > 0.2:
            if math.hypot(*vcom) < REST_SPEED and np.abs(v).max() < REST_RATE:
                return End(Status.LANDED, "came to rest flat-footed")
        return None

    def heel_off(self, q, v, t: float) -> End:
        """The heel lifting after its strike: the landing tips forward (not followed)."""
        return End(Status.FALLEN, f"the heel lifted again in the landing at t = {t:.4f} s")
