"""Hybrid simulation of the whole jump, driven by contact events.

Phases: ``push_off`` (stance model, one of the paper's controllers) -> take-off (the normal
ground force that the stance dynamics needs turns negative, located inside the step by
bisection) -> ``flight`` (floating model, gravity only, joints brought to rest and to a landing
posture) -> touchdown (toe height reaches zero, located by bisection; inelastic impact at the
toe with Pinocchio's impulse dynamics) -> ``landing`` (stance model, ZMP at the toe, COM brought
to rest over it) -> ``rest``; or ``fallen`` / ``slipped`` with a reason.

Integrator: classical fourth-order Runge-Kutta (RK4) on the forward dynamics (Pinocchio's
ABA), with the torques held over each control step (zero-order hold, as a digital controller
does); each control step dt is integrated in ``JumpParameters.substeps`` RK4 steps in flight
(default 4) and ``JumpParameters.stance_substeps`` in stance (default 1). RK4 rather than
semi-implicit Euler: flight must conserve angular momentum about the COM to 1e-8 relative and
keep the COM acceleration at -g; RK4's local error is O(dt^5), semi-implicit Euler's O(dt^2).
Flight needs the 4 substeps for that (at dt = 1 ms: 6e-10 relative with 4, 1e-8 with 2, 2e-7
with 1). The stance phases have no such invariant and one RK4 step per 1 ms changes the
default jump by < 6e-5 in any CSV state column and its height by 5e-8 m against 4 substeps,
for a quarter of the ABA calls (each RK4 step is four ABA calls, three where the first stage
reuses the acceleration the step already has, and ~20 small numpy operations: see
``docs/performance.md``).

Contact modes: ``ideal`` - the toe hinge holds whatever torque the controller asks for (the
paper's "required torque", recorded as ``tau_alpha``); ``physical`` - the hinge is passive
(``tau_alpha`` = 0 is applied; the request is kept as ``tau_alpha_required``), the contact is
unilateral with Coulomb friction μ.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

import wbc
from wbc.robot import JumperModels

from .controllers import (
    CONTACTS,
    FlightController,
    LandingController,
    PushOffController,
    check_choice,
    toe_jacobian_xz,
)
from .exceptions import InvalidParameter, UnreachableJump
from .parameters import JumpParameters
from .profiles import VerticalProfile
from .result import JumpResult
from .schema import COLUMNS

FZ_TOLERANCE = 1e-6
"""Take-off when the normal force falls below this [N]: a force that is zero to rounding at a
step boundary is found in the same step by every solver."""

RANGE_MARGIN = 0.05
"""A stance ends as fallen when a joint leaves its URDF range by more than this [rad]."""


def initial_crouch(models: JumperModels, crouch) -> np.ndarray:
    """Stance q at rest with the COM above F: solve α for the given (β, γ, δ) by bisection."""
    model = models.stance
    data = model.createData()
    joints = np.asarray(crouch, dtype=float)

    def offset(alpha):
        pin.centerOfMass(model, data, np.concatenate(([alpha], joints)))
        return data.com[0][0] - models.toe_x

    lo, hi = -1.5, 1.5
    if offset(lo) * offset(hi) > 0:
        raise InvalidParameter("crouch", tuple(joints), "a posture whose COM can be put above F")
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if offset(lo) * offset(mid) <= 0:
            hi = mid
        else:
            lo = mid
    return np.concatenate(([0.5 * (lo + hi)], joints))


class _Phase:
    """A phase's model, data, controller and torque mask."""

    def __init__(self, name, models, model, controller, passive_toe, substeps=4):
        self.substeps = substeps
        self.name = name
        self.models = models
        self.model = model
        self.data = model.createData()
        self.controller = controller
        self.passive_toe = passive_toe
        self.stance = model.nv == 4
        self.zero_v = np.zeros(model.nv)  # a · 0 is NaN iff a has a NaN or an infinity
        self.heel_id = model.getFrameId(wbc.robot.HEEL_FRAME)
        # bound once: Pinocchio overwrites these in place
        self.heel_position = self.data.oMf[self.heel_id].translation
        self.com_position = self.data.com[0]
        self.com_velocity = self.data.vcom[0]
        # the stance failure check's joint ranges, widened by RANGE_MARGIN
        self.range_lo = [float(x) - RANGE_MARGIN for x in models.lower_limit]
        self.range_hi = [float(x) + RANGE_MARGIN for x in models.upper_limit]
        self.ground_reaction = wbc.GroundReaction(model, self.data) if self.stance else None
        # the compiled RK4 (wbc._core) where built, unless JUMPER_BACKEND=python
        self._integrator = wbc._compiled.integrator(model)

    def controls(self, q, v, t):
        """Return (qdd_cmd, tau_requested, tau_applied, a_actual).

        The actual acceleration is ABA's under the applied torques; when nothing is withheld
        (ideal contact, or flight) the applied torques are the controller's Eq. 18 torques
        ``H q̈ + C + g`` of its own q̈, so ABA would return that q̈ (to rounding) and is skipped.
        """
        qdd, tau = self.controller(q, v, t)
        if self.stance and self.passive_toe:
            applied = tau.copy()
            applied[0] = 0.0
            a = pin.aba(self.model, self.data, q, v, applied)
        else:
            applied, a = tau, qdd
        return qdd, tau, applied, a

    def step(self, q, v, tau, h, a=None):
        """Integrate over h with the torque held: ``substeps`` RK4 steps of h / substeps.

        ``a``: the forward dynamics' answer at ``(q, v, τ)`` where the caller already has it
        (:meth:`controls` returns it): the first RK4 stage uses it instead of one more ABA.
        """
        n = self.substeps
        if self._integrator is not None:
            return self._integrator.step(q, v, tau, h, n, a)
        x = np.concatenate((q, v))
        for _ in range(n):
            x = self._rk4(x, tau, h / n, a)
            a = None
        nq = self.model.nq
        return x[:nq], x[nq:]

    def _rk4(self, x, tau, h, a=None):
        """One classical RK4 step of ``ẋ = (v, ABA(q, v, τ))`` on the stacked ``x = (q, v)``."""
        model, data, nq = self.model, self.data, self.model.nq
        aba, cat = pin.aba, np.concatenate
        if a is None:
            a = aba(model, data, x[:nq], x[nq:], tau)
        k1 = cat((x[nq:], a))
        y = x + (0.5 * h) * k1
        k2 = cat((y[nq:], aba(model, data, y[:nq], y[nq:], tau)))
        y = x + (0.5 * h) * k2
        k3 = cat((y[nq:], aba(model, data, y[:nq], y[nq:], tau)))
        y = x + h * k3
        k4 = cat((y[nq:], aba(model, data, y[:nq], y[nq:], tau)))
        k2 += k3
        k2 *= 2.0
        k2 += k1
        k2 += k4
        k2 *= h / 6.0
        k2 += x
        return k2


class Simulator:
    """Simulate one jump; see the module docstring. Build once, :meth:`run` returns the result.

    Args:
        controller: "com" (Eq. 11), "zmp" (Eq. 14) or "com-zmp" (Eq. 17).
        solver: "closed-form" or "qp".
        contact: "ideal" or "physical".
        params: :class:`JumpParameters`.
        models: the jumper's models (loaded from ``urdf/jumper.urdf`` by default).
    """

    def __init__(
        self,
        controller: str = "com-zmp",
        solver: str = "qp",
        contact: str = "ideal",
        params: JumpParameters | None = None,
        models: JumperModels | None = None,
    ):
        from .controllers import CONTROLLERS, SOLVERS

        self.controller = check_choice("controller", controller, CONTROLLERS)
        self.solver = check_choice("solver", solver, SOLVERS)
        self.contact = check_choice("contact", contact, CONTACTS)
        self.params = params or JumpParameters()
        self.models = models or wbc.load_models()
        self.q0 = initial_crouch(self.models, self.params.crouch)
        data = self.models.stance.createData()
        z0 = pin.centerOfMass(self.models.stance, data, self.q0)[2]
        self.profile = self.params.profile(z0)
        self.rows: list[list] = []

    # -- per-row quantities -------------------------------------------------------------
    def _row(self, phase, t, q, v, a, tau_applied, tau_req, grf=None):
        """One CSV row and (com, com velocity, ground force); ``grf`` if already computed."""
        models = phase.models
        model, data = phase.model, phase.data
        pin.centerOfMass(model, data, q, v)
        com, vcom = phase.com_position.tolist(), phase.com_velocity.tolist()
        if phase.stance:
            if grf is None:
                grf, _ = phase.ground_reaction(q, v, a)
            torques = tau_applied.tolist()
            fz = float(grf[1])
            zmp = models.toe_x - torques[0] / fz if fz != 0.0 else math.nan
            req = float(tau_req[0])
            row = [t, phase.name, models.toe_x, 0.0, *q.tolist(), 0.0, 0.0, *v.tolist()]
            row += [0.0, 0.0, *a.tolist(), *torques]
        else:
            grf = np.zeros(2)
            zmp = math.nan
            req = 0.0
            row = [t, phase.name, *q.tolist(), *v.tolist(), *a.tolist(), 0.0]
            row += tau_applied.tolist()[3:]
        row += [com[0], com[2], vcom[0], vcom[2], zmp, float(grf[0]), float(grf[1]), req]
        return row, com, vcom, grf

    # -- events -----------------------------------------------------------------------------
    def _normal_force(self, phase, q, v, t):
        _, _, applied, a = phase.controls(q, v, t)
        grf, _ = phase.ground_reaction(q, v, a)
        return grf[1]

    def _bisect(self, phase, q, v, tau, t, dt, event):
        """Largest s in [0, 1] with event(s) > 0 (event(0) > 0 >= event(1)); returns state."""
        lo, hi = 0.0, 1.0
        for _ in range(48):
            mid = 0.5 * (lo + hi)
            qm, vm = phase.step(q, v, tau, mid * dt)
            if event(qm, vm, t + mid * dt) > 0.0:
                lo = mid
            else:
                hi = mid
        qe, ve = phase.step(q, v, tau, hi * dt)
        return qe, ve, t + hi * dt

    def _stance_failure(self, phase, q, v, com, grf):
        """Reason the stance cannot go on (status, reason), or None."""
        models = phase.models
        model, data = phase.model, phase.data
        pin.framesForwardKinematics(model, data, q)
        heel = phase.heel_position
        joints = q.tolist()[1:]
        if heel[2] < 0.0:
            return "fallen", f"heel hit the ground (foot rotated flat, alpha = {q[0]:.3f} rad)"
        if q[0] > math.pi / 2:
            return "fallen", f"foot rotated over the toe (alpha = {q[0]:.3f} rad)"
        if abs(com[0] - models.toe_x) > 0.4:
            return "fallen", f"COM {com[0] - models.toe_x:+.3f} m from the toe: toppled"
        if com[2] < 0.35:
            return "fallen", f"COM height {com[2]:.3f} m: collapsed"
        # the joint ranges widened by the margin, as floats bound once per phase
        for value, lo, hi in zip(joints, phase.range_lo, phase.range_hi, strict=True):
            if value < lo or value > hi:
                return self._out_of_range(models, joints)
        if self.contact == "physical" and grf[1] > 0 and abs(grf[0]) > self.params.mu * grf[1]:
            return "slipped", (
                f"friction ratio |grf_x|/grf_z = {abs(grf[0]) / grf[1]:.3f} > mu = {self.params.mu}"
            )
        return None

    @staticmethod
    def _out_of_range(models, joints):
        for name, value, lo, hi in zip(
            wbc.robot.JOINT_NAMES, joints, models.lower_limit, models.upper_limit, strict=True
        ):
            if value < lo - RANGE_MARGIN or value > hi + RANGE_MARGIN:
                return "fallen", f"{name} at {value:.3f} rad, outside its range [{lo}, {hi}]"
        raise AssertionError("no joint out of range")  # only called when one is

    # -- run ------------------------------------------------------------------------------
    def run(self) -> JumpResult:
        """Simulate the whole jump and return its trajectory and summary."""
        p = self.params
        dt = p.dt
        models = self.models
        physical = self.contact == "physical"
        push = PushOffController.from_parameters(
            models, self.controller, self.solver, self.profile, p
        )
        phase = _Phase("push_off", models, models.stance, push, physical, p.stance_substeps)
        q, v, t = self.q0.copy(), np.zeros(4), 0.0
        rows = []
        summary = dict(
            controller=self.controller,
            solver=self.solver,
            contact=self.contact,
            dt=dt,
            mu=p.mu,
            parameters=p.flat(),
            takeoff_time=None,
            takeoff_com_velocity=None,
            takeoff_com_z=None,
            touchdown_time=None,
            apex_com_z=None,
            jump_height=None,
        )
        status, reason = None, None
        takeoff_state = None
        apex = -math.inf
        armed = False
        flight_start = 0.0
        stats = dict(
            max_com=0.0, max_tau=0.0, max_req=0.0, max_zmp=0.0, min_fz=math.inf, max_mu=0.0
        )
        peak = np.zeros(3)
        push_peak = np.zeros(3)
        n_max = int(round(p.t_max / dt)) + 10
        pending = None  # controls already computed at (q, v, t) by the event check
        pending_grf = None  # and the ground force there
        zmp_col = COLUMNS.index("zmp_x")
        for _ in range(n_max):
            if pending is not None:
                qdd, tau_req, tau, a = pending
                pending = None
            else:
                qdd, tau_req, tau, a = phase.controls(q, v, t)
            row, com, vcom, grf = self._row(phase, t, q, v, a, tau, tau_req, pending_grf)
            pending_grf = None
            rows.append(row)
            if not math.isfinite(a.dot(phase.zero_v)):
                status, reason = "fallen", f"non-finite acceleration at t = {t:.4f} s"
                break
            peak = np.maximum(peak, np.abs(tau[-3:]))
            if phase.stance:
                stats["min_fz"] = min(stats["min_fz"], grf[1])
                if grf[1] > 0:
                    stats["max_mu"] = max(stats["max_mu"], abs(grf[0]) / grf[1])
                if phase.name == "push_off":
                    stats["max_com"] = max(stats["max_com"], abs(com[0] - models.toe_x))
                    stats["max_tau"] = max(stats["max_tau"], abs(tau[0]))
                    stats["max_req"] = max(stats["max_req"], abs(tau_req[0]))
                    push_peak = np.maximum(push_peak, np.abs(tau[-3:]))
                    stats["max_zmp"] = max(stats["max_zmp"], abs(row[zmp_col] - models.toe_x))
                failure = self._stance_failure(phase, q, v, com, grf)
                if failure:
                    status, reason = failure
                    break
                if phase.name == "landing" and t - summary["touchdown_time"] > 0.2:
                    if math.hypot(*vcom) < 1e-3 and np.abs(v).max() < 1e-2:
                        status, reason = "landed", "came to rest balanced on the toe"
                        rows[-1][1] = "rest"
                        break
                if phase.name == "push_off" and t > self.profile.duration + 0.2:
                    status, reason = "fallen", "no take-off within 0.2 s after the push-off"
                    break
            else:
                apex = max(apex, com[2])
            if t >= p.t_max:
                status, reason = "fallen", f"not at rest after t_max = {p.t_max} s"
                break
            q_next, v_next = phase.step(q, v, tau, dt, a)
            t_next = t + dt
            if phase.stance:
                pending = phase.controls(q_next, v_next, t_next)
                grf_next, _ = phase.ground_reaction(q_next, v_next, pending[3])
                pending_grf = grf_next
                if grf_next[1] < FZ_TOLERANCE:
                    pending = pending_grf = None

                    # take-off inside the step: normal force reaches zero
                    def event(qq, vv, tt, phase=phase):
                        return self._normal_force(phase, qq, vv, tt) - FZ_TOLERANCE

                    qe, ve, te = self._bisect(phase, q, v, tau, t, dt, event)
                    qf, vf = wbc.stance_to_flight(phase.models, qe, ve)
                    d = models.flight.createData()
                    pin.centerOfMass(models.flight, d, qf, vf)
                    if takeoff_state is None:
                        takeoff_state = (te, d.com[0].copy(), d.vcom[0].copy())
                        summary["takeoff_time"] = te
                        summary["takeoff_com_velocity"] = [d.vcom[0][0], d.vcom[0][2]]
                        summary["takeoff_com_z"] = d.com[0][2]
                    flight = FlightController(models, qf[3:].copy(), p.flight_kp, p.flight_kd)
                    phase = _Phase(
                        "flight", phase.models, models.flight, flight, physical, p.substeps
                    )
                    q, v, t = qf, vf, te
                    armed = False
                    flight_start = te
                    continue
            else:
                if q_next[1] > 1e-4 or t_next - flight_start > 0.02:
                    armed = True
                if armed and q_next[1] <= 0.0:
                    qe, ve, te = self._bisect(phase, q, v, tau, t, dt, lambda qq, vv, tt: qq[1])
                    qe[1] = 0.0
                    failure, stance_models, qs, vs = self._impact(phase, qe, ve)
                    summary["touchdown_time"] = te
                    if failure:
                        status, reason = failure
                        t = te
                        break
                    d = models.flight.createData()
                    z_td = pin.centerOfMass(models.flight, d, qe)[2]
                    land = LandingController.from_parameters(
                        stance_models, self.solver, p, z_td - p.landing_depth
                    )
                    phase = _Phase(
                        "landing",
                        stance_models,
                        stance_models.stance,
                        land,
                        physical,
                        p.stance_substeps,
                    )
                    q, v, t = qs, vs, te
                    continue
                heel_z = self._heel_height(phase, q_next)
                if heel_z < 0.0 and q_next[1] > 0.0:
                    status, reason = "fallen", "heel reached the ground before the toe"
                    break
            q, v, t = q_next, v_next, t_next
        if status is None:
            status, reason = "fallen", "step limit reached"
        if status != "landed":
            rows[-1][1] = "fallen" if status == "fallen" else rows[-1][1]
        if takeoff_state is not None and apex > -math.inf:
            summary["apex_com_z"] = apex
            summary["jump_height"] = apex - takeoff_state[1][2]
        summary.update(
            status=status,
            reason=reason,
            pushoff_max_abs_com_x=stats["max_com"],
            pushoff_max_abs_tau_alpha=stats["max_tau"],
            pushoff_max_abs_tau_alpha_required=stats["max_req"],
            pushoff_max_abs_zmp_offset=stats["max_zmp"],
            pushoff_peak_joint_torque=dict(
                zip(wbc.robot.JOINT_NAMES, push_peak.tolist(), strict=True)
            ),
            min_normal_force=stats["min_fz"] if stats["min_fz"] < math.inf else None,
            max_friction_ratio=stats["max_mu"],
            peak_joint_torque=dict(zip(wbc.robot.JOINT_NAMES, peak.tolist(), strict=True)),
            effort_limit=dict(
                zip(wbc.robot.JOINT_NAMES, models.effort_limit.tolist(), strict=True)
            ),
            duration=rows[-1][0],
            steps=len(rows),
        )
        return JumpResult(list(COLUMNS), rows, summary)

    def _heel_height(self, phase, q):
        pin.framesForwardKinematics(phase.model, phase.data, q)
        return float(phase.heel_position[2])

    def _impact(self, phase, q, v):
        """Inelastic impact at the toe; returns (failure, stance models, q, v)."""
        models = self.models
        data = phase.data
        J = toe_jacobian_xz(models, data, q)
        if self.params.impact_joints == "locked":
            # the joint servos are stiff over the impact's few milliseconds: impulsive joint
            # torques stop the joints together with the toe (a plastic impact of the whole body)
            J = np.vstack((J, np.eye(6)[3:]))
        v_after = pin.impulseDynamics(models.flight, data, q, v, J, 0.0, 0.0).copy()
        impulse = np.array(data.impulse_c).copy()[:2]
        # Pinocchio's impulse is the one the constraint applies (world x, z at the toe)
        normal, tangent = impulse[1], impulse[0]
        if normal <= 0.0:
            return ("fallen", f"touchdown impulse {normal:.3f} N s is not compressive"), None, q, v
        if self.contact == "physical" and abs(tangent) > self.params.mu * normal:
            return (
                ("slipped", f"touchdown impulse ratio {abs(tangent) / normal:.3f} > mu"),
                None,
                q,
                v,
            )
        v_after[:2] = 0.0  # the toe velocity after impact is zero (to ~1e-15)
        stance_models, qs, vs = wbc.flight_to_stance(models, q, v_after)
        return None, stance_models, qs, vs


def simulate(
    controller: str = "com-zmp",
    solver: str = "qp",
    contact: str = "ideal",
    params: JumpParameters | None = None,
    urdf: str | None = None,
    enforce_effort_limits: bool = False,
    **overrides,
) -> JumpResult:
    """Simulate one jump (see :class:`Simulator`); keyword overrides go to the parameters.

    Args:
        urdf: the robot's URDF (default ``urdf/jumper.urdf``).
        enforce_effort_limits: raise :class:`~sim.exceptions.UnreachableJump` when the push-off
            needs a joint torque above the URDF's effort limit, with the largest jump height
            this controller reaches within the limits (found by bisection).
    """
    if overrides:
        params = (params or JumpParameters()).replace(**overrides)
    models = wbc.load_models(urdf) if urdf is not None else None
    result = Simulator(controller, solver, contact, params, models).run()
    if enforce_effort_limits:
        over = _over_limit(result)
        if over is not None:
            joint, torque, limit = over
            params = params or JumpParameters()
            largest = largest_reachable_jump(controller, solver, contact, params, models)
            raise UnreachableJump(params.jump_height, joint, torque, limit, largest)
    return result


def _over_limit(result: JumpResult):
    s = result.summary
    for joint, torque in s["pushoff_peak_joint_torque"].items():
        if torque > s["effort_limit"][joint]:
            return joint, torque, s["effort_limit"][joint]
    return None


def largest_reachable_jump(
    controller: str = "com-zmp",
    solver: str = "qp",
    contact: str = "ideal",
    params: JumpParameters | None = None,
    models: JumperModels | None = None,
    tolerance: float = 2e-3,
) -> float | None:
    """Largest jump height [m] whose push-off stays within the URDF effort limits.

    A scan over ``jump_height`` from the profile's own limit (:func:`~sim.profiles.max_jump_height`)
    downwards, then bisection (other parameters fixed), each trial simulating the push-off
    only. Returns None when no height of the scan is within the limits.
    """
    from .profiles import max_jump_height

    base = params or JumpParameters()
    duration, stroke = base.push_off.duration, base.push_off.stroke
    base = base.replace(t_max=max(0.1, duration + 0.05))

    def within(height):
        try:
            trial = base.replace(jump_height=height)
        except InvalidParameter:
            return False
        result = Simulator(controller, solver, contact, trial, models).run()
        return _over_limit(result) is None

    top = max_jump_height(duration, stroke) * (1 - 1e-6)
    grid = []
    for height in np.linspace(0.02, top, 34):
        try:
            VerticalProfile(height, duration, stroke)
        except InvalidParameter:
            continue
        grid.append(height)
    # the peak torque is not monotone in the height (a low jump from a long stroke brakes
    # hard), so scan from the top, then refine between the last failing and first passing
    above = None
    for height in reversed(grid):
        if within(height):
            lo = height
            break
        above = height
    else:
        return None
    if above is None:
        return lo
    hi = above
    while hi - lo > tolerance:
        mid = 0.5 * (lo + hi)
        if within(mid):
            lo = mid
        else:
            hi = mid
    return lo
