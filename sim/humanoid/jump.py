"""A humanoid's jump: crouch, push off, fly, land; the paper's push-off on a robot with feet.

The scenario is a graph of phases (:data:`SCENARIO`); each phase runs its own steps until its
event, and the event names the next phase:

- **crouch** (both soles held): the COM down by ``depth`` from standing, a quintic from rest to
  rest, then the push-off (a timed switch at a step's boundary);
- **push-off** (both soles held): the paper's vertical COM profile
  (:class:`sim.profiles.VerticalProfile`) from the crouch up to the take-off height with the
  velocity that reaches ``jump_height``, ending with ``z̈ = -g``; past its end the acceleration
  keeps falling, and each sole's normal force bound is ramped from its force then to zero over
  :data:`RAMP` (:class:`_PushOff`): **take-off** where both forces are zero, inside a step.
  The two soles leave together: one whose force reaches zero first rests on the ground with
  zero force (a unilateral contact at its limit: no force, no gap, no acceleration) until the
  other's does;
- **flight** (no contact): every joint brought by a PD to the standing posture, each ankle's
  target corrected so that its sole is level; torques within the efforts. **Touchdown** of
  each sole (its lowest corner reaches the ground) is located inside the step by bisection: an
  impact (``pin.impulseDynamics``, inelastic, on every closed sole) closes its contact; the
  other sole flies on until its own touchdown;
- **landing** (both soles held): the COM from its touchdown height and velocity down to the
  crouch height (a quintic), held there until the body is at rest.

The stance phases run the balance QP of :func:`sim.humanoid.balance_controller` (sole wrench
cones with a zero least normal force, efforts, joint ranges), its COM height reference the
phase's. The body is integrated by RK4 on the configuration manifold
(:class:`~sim.humanoid.integrator.LieRK4`) under Pinocchio's dynamics: ``pin.constraintDynamics``
with the closed soles as rigid 6-D contacts, ``pin.aba`` without; torques held over each step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

import wbc
from sim.profiles import VerticalProfile, max_jump_height
from wbc.exceptions import InvalidInput, LimitsInfeasible

from .balance import balance_controller
from .integrator import LieRK4
from .robots import Humanoid, load_humanoid

SIDES = ("left", "right")
CONTROLLERS = {
    "com-zmp": {},
    "com": {"cop": False},
    "zmp": {"com_axes": "z"},
}
"""The stance QP's variants, the paper's three controllers on a robot with feet (options of
:func:`sim.humanoid.balance_controller`): com-zmp holds the COM above the soles and each CoP
inside its sole; com drops the CoP rows (the CoP free, as Eq. 11 leaves the ZMP); zmp drops
the COM's x and y tasks (the COM free to drift, as Eq. 14 leaves it)."""
SUBSTEPS = 4
"""RK4 steps per control step on the ground."""
FLIGHT_SUBSTEPS = 16
"""RK4 steps per control step in flight, where the momenta must hold to 1e-9 per step: one
1 ms step leaves 5e-8 N s in talos's take-off transient; g1's flight leaves 1e-9 at 8 steps
and 7e-11 at 16 (the error falls 16x: the method's fourth order)."""
BISECTION_STEPS = 40
"""Bisection steps that locate an event inside a step (dt / 2^40)."""
RAMP = 0.01
"""The take-off ramp [s]: past the profile's end each sole's normal force bound falls linearly
from its force then to zero, so both soles leave together."""
TAKEOFF_ARM = 0.05
"""The ramps are armed where a sole's normal force falls to this share of the weight."""
TAKEOFF_BISECTION = 20
"""Bisection steps that locate a take-off the QP lets happen before its ramp's end (dt / 2^20;
each solves the QP near zero force, where its certificate is slow)."""
EPS_FORCE = 1e-6
"""A normal force at most this [N] is zero."""
IDLE = 1e9
"""A ramp's start while idle [s]."""
CLEARANCE = 2e-3
"""A sole's lowest corner must rise this high [m] before its touchdown is watched."""
SCENARIO = (
    ("crouch", "the crouch's profile ends", "push-off"),
    ("push-off", "take-off: the soles' normal forces reach zero", "flight"),
    ("flight", "touchdown of the last sole", "landing"),
    ("landing", "at rest", None),
)
"""The phase graph: (phase, the event that ends it, the next phase)."""
CROUCH = {"talos": (0.15, 0.05), "g1": (0.15, 0.05)}
"""Per robot: the crouch's depth below standing and the take-off's [m] (the push-off's stroke
is their difference). talos takes off with its knees bent: its knees' velocity limit (7 rad/s)
binds before the legs straighten."""
LANDING = {"talos": 0.15, "g1": 0.07}
"""Per robot: the landing's rest COM below standing [m]. g1's ankles reach their range
(dorsiflexion 0.87 rad) in a deeper one, and it tips forward."""
PUSHOFF_SHARE = 0.9
"""The push-off lasts this share of the longest one whose COM rises throughout."""


def _pushoff_time(jump_height: float, stroke: float) -> float:
    """:data:`PUSHOFF_SHARE` of the longest push-off [s] whose profile keeps the COM rising.

    The longest such profile reaches ``jump_height`` exactly (``max_jump_height`` falls as the
    push-off lengthens); a shorter one asks for larger accelerations.
    """
    lo, hi = 0.05, 2.0
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        if max_jump_height(mid, stroke) >= jump_height:
            lo = mid
        else:
            hi = mid
    return PUSHOFF_SHARE * lo


def _quintic(z0, v0, a0, z1, v1, a1, T):
    """z(t), ż, z̈ of the quintic with these ends over [0, T]; held at z1 after T."""
    A = np.array(
        [
            [T**3, T**4, T**5],
            [3 * T**2, 4 * T**3, 5 * T**4],
            [6 * T, 12 * T**2, 20 * T**3],
        ]
    )
    rhs = np.array(
        [z1 - z0 - v0 * T - a0 * T**2 / 2, v1 - v0 - a0 * T, a1 - a0],
    )
    c3, c4, c5 = np.linalg.solve(A, rhs).tolist()

    def ref(t: float) -> tuple[float, float, float]:
        s = min(max(t, 0.0), T)
        z = z0 + v0 * s + a0 * s**2 / 2 + c3 * s**3 + c4 * s**4 + c5 * s**5
        if t >= T:
            return z1, v1, a1
        vz = v0 + a0 * s + 3 * c3 * s**2 + 4 * c4 * s**3 + 5 * c5 * s**4
        az = a0 + 6 * c3 * s + 12 * c4 * s**2 + 20 * c5 * s**3
        return z, vz, az

    return ref


def _landing_time(v0: float, depth: float) -> float:
    """The longest quintic landing (from ``v0`` < 0 to rest ``depth`` lower) never rising.

    A shorter one stops harder; a longer one overshoots below and comes back up.
    """
    lo, hi = 1e-3, 10.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        ref = _quintic(0.0, v0, 0.0, -depth, 0.0, 0.0, mid)
        if max(ref(t)[1] for t in np.linspace(0.0, mid, 201)) <= 1e-12:
            lo = mid
        else:
            hi = mid
    return lo


class End(Exception):
    """The run ended: its status ("landed", "fallen", "timed out", "stopped") and why."""

    def __init__(self, status: str, reason: str):
        super().__init__(reason)
        self.status, self.reason = status, reason


@dataclass
class Impact:
    """A touchdown: the closing soles, the time, the velocities around it, the impulses.

    ``impulses``: sole -> the 6-D impulse (LOCAL axes at the sole's centre) [N s, N m s] of
    every contact closed after it.
    """

    t: float
    closing: tuple[str, ...]
    q: np.ndarray
    v_minus: np.ndarray
    v_plus: np.ndarray
    impulses: dict


@dataclass
class JumpRun:
    """A jump's record, one row per step.

    A row is the state before its step; an event's state starts the next phase's first row.

    Attributes:
        t [s]; phase: the row's phase; q, v, tau: (N, nq), (N, nv), (N, nv) (tau 0 on the
        base); com, vcom: (N, 3); momentum: (N, 6) the centroidal momentum (linear, angular
        about the COM) [N s, N m s]; closed: side -> (N,) bool, the sole held; forces: side ->
        (N, 6) the QP's wrench (sole axes, at its centre; 0 when open); sim_forces: the same
        from ``pin.constraintDynamics``; events: name -> time [s]; impacts: the touchdowns.
    """

    humanoid: Humanoid
    jump_height: float
    depth: float
    dt: float
    mu: float
    effort_scale: float
    status: str
    reason: str
    t: np.ndarray
    phase: list
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    com: np.ndarray
    vcom: np.ndarray
    momentum: np.ndarray
    closed: dict
    forces: dict
    sim_forces: dict
    events: dict = field(default_factory=dict)
    impacts: list = field(default_factory=list)
    com_ref: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    end_state: tuple = ()
    """``(q, v, t)`` where the run ended (an event's state, not a row)."""

    @property
    def cop(self) -> dict:
        """Side -> (N, 2): the QP's CoP in the sole's frame [m] (NaN when open)."""
        out = {}
        for side, f in self.forces.items():
            with np.errstate(invalid="ignore", divide="ignore"):
                c = np.column_stack([-f[:, 4] / f[:, 2], f[:, 3] / f[:, 2]])
            c[~self.closed[side]] = np.nan
            out[side] = c
        return out

    def rows(self, phase: str) -> np.ndarray:
        """The indices of ``phase``'s rows."""
        return np.array([i for i, p in enumerate(self.phase) if p == phase], dtype=int)

    @property
    def apex(self) -> float:
        """The COM's highest point in flight [m]."""
        rows = self.rows("flight")
        return float(self.com[rows, 2].max()) if len(rows) else math.nan

    @property
    def achieved_height(self) -> float:
        """The flight's COM rise: apex minus the take-off COM height [m]."""
        rows = self.rows("flight")
        return float(self.apex - self.com[rows[0], 2]) if len(rows) else 0.0

    def checks(self) -> dict:
        """The run's physical checks, worst over the rows (margins >= 0 mean within).

        Over the stance rows (a sole closed): ``cop_margin`` [m], ``cone_margin`` (``mu' f_z -
        |f_t|``, ``mu' = mu/sqrt 2``) [N], ``normal_min`` [N], for the QP's wrench and
        (``sim_*``) the simulation's; over every row: ``torque_margin`` (effort - |tau|)
        [N m], ``range_margin`` [rad].
        """
        h, m = self.humanoid, self.humanoid.model
        mu = self.mu / math.sqrt(2.0)
        out: dict = {"rows": len(self.t)}
        for prefix, forces in (("", self.forces), ("sim_", self.sim_forces)):
            cop, cone, normal = math.inf, math.inf, math.inf
            for side, sole in zip(SIDES, h.soles, strict=True):
                f = forces[side][self.closed[side]]
                if not len(f):
                    continue
                fz = f[:, 2]
                normal = min(normal, float(fz.min()))
                cone = min(cone, float((mu * fz - np.abs(f[:, :2]).max(axis=1)).min()))
                cop = min(
                    cop,
                    float((sole.length / 2 * fz - np.abs(f[:, 4])).min() / max(fz.max(), 1.0)),
                    float((sole.width / 2 * fz - np.abs(f[:, 3])).min() / max(fz.max(), 1.0)),
                )
            out[f"{prefix}cop_margin"] = cop
            out[f"{prefix}cone_margin"] = cone
            out[f"{prefix}normal_min"] = normal
        effort = m.effortLimit[6:] * self.effort_scale
        out["torque_margin"] = float((effort - np.abs(self.tau[:, 6:])).min())
        lo, up = m.lowerPositionLimit[7:], m.upperPositionLimit[7:]
        out["range_margin"] = float(np.minimum(self.q[:, 7:] - lo, up - self.q[:, 7:]).min())
        return out


class _Jump:
    """What the phases of one run share: the model, the controller, the integrator, the rows."""

    def __init__(
        self,
        h: Humanoid,
        dt: float,
        mu: float,
        effort_scale: float,
        t_max: float,
        controller: str = "com-zmp",
    ):
        self.h, self.model, self.dt, self.t_max = h, h.model, dt, t_max
        self.mu, self.effort_scale = mu, effort_scale
        self.data = h.model.createData()
        # the soles' take-off ramps, idle (no bound) until the push-off arms them
        self.ramps = {side: wbc.ForceRampLimit(side, RAMP, 1.0, start=IDLE) for side in SIDES}
        for ramp in self.ramps.values():
            ramp.maximum = math.inf
        self.ctrl, self.tasks = balance_controller(
            h,
            mu=mu,
            effort_scale=effort_scale,
            min_normal=0.0,
            tasks=(
                _upper_body(h),
                wbc.TaskEntry(wbc.AngularMomentumTask(kp=20.0), hard=False, weight=MOMENTUM_WEIGHT),
            ),
            limits=tuple(self.ramps.values()),
            **CONTROLLERS[controller],
        )
        self.effort = h.model.effortLimit[6:] * effort_scale
        self.rk4 = LieRK4(h.model, SUBSTEPS)
        self.prox = pin.ProximalSettings(1e-12, 1e-12, 10)
        self.sole_ids = [h.model.getFrameId(s.frame) for s in h.soles]
        self.rows: dict = {k: [] for k in ("t", "phase", "q", "v", "tau", "com_ref")}
        self.forces = {s: [] for s in SIDES}
        self.sim_forces = {s: [] for s in SIDES}
        self.closed = {s: [] for s in SIDES}
        self.events: dict = {}
        self.impacts: list = []
        self.constraints: dict = {}  # side -> its RigidConstraintModel while closed

    # -- the dynamics ------------------------------------------------------------------------
    def close(self, side: str, q) -> None:
        """Hold ``side``'s sole where it is (a rigid 6-D contact)."""
        model, data = self.model, self.data
        fid = self.sole_ids[SIDES.index(side)]
        pin.framesForwardKinematics(model, data, q)
        frame = model.frames[fid]
        self.constraints[side] = pin.RigidConstraintModel(
            pin.ContactType.CONTACT_6D,
            model,
            frame.parentJoint,
            frame.placement,
            0,
            data.oMf[fid].copy(),
            pin.LOCAL,
        )
        self._rebuild()

    def open_all(self) -> None:
        self.constraints = {}
        self._rebuild()

    def _rebuild(self) -> None:
        self.cmodels = pin.StdVec_RigidConstraintModel()
        self.cdatas = pin.StdVec_RigidConstraintData()
        for side in SIDES:
            if side in self.constraints:
                self.cmodels.append(self.constraints[side])
                self.cdatas.append(self.constraints[side].createData())
        if len(self.cmodels):
            pin.initConstraintDynamics(self.model, self.data, self.cmodels, self.cdatas)

    def accel(self, q, v, tau) -> np.ndarray:
        """The forward dynamics with the closed soles held (``pin.aba`` with none)."""
        if not len(self.cmodels):
            return pin.aba(self.model, self.data, q, v, tau).copy()
        return pin.constraintDynamics(
            self.model, self.data, q, v, tau, self.cmodels, self.cdatas, self.prox
        ).copy()

    def sim_wrenches(self) -> dict:
        """Side -> the last ``accel``'s contact wrench of each closed sole (LOCAL)."""
        out, i = {}, 0
        for side in SIDES:
            if side in self.constraints:
                out[side] = self.cdatas[i].contact_force.vector.copy()
                i += 1
            else:
                out[side] = np.zeros(6)
        return out

    def step(self, q, v, tau, h: float, a=None):
        return self.rk4.step(q, v, tau, h, self.accel, a)

    # -- the rows ----------------------------------------------------------------------------
    def record(self, t, phase, q, v, tau, forces: dict, com_ref) -> None:
        rows = self.rows
        rows["t"].append(t)
        rows["phase"].append(phase)
        rows["q"].append(q.copy())
        rows["v"].append(v.copy())
        rows["tau"].append(np.array(tau))
        rows["com_ref"].append(com_ref)
        sim = self.sim_wrenches()
        for side in SIDES:
            self.forces[side].append(forces.get(side, np.zeros(6)))
            self.sim_forces[side].append(sim[side])
            self.closed[side].append(side in self.constraints)

    def support_centre(self, q) -> np.ndarray:
        """The mid-point of the soles' centres, (x, y) [m]."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return np.mean([self.data.oMf[f].translation[:2] for f in self.sole_ids], axis=0)

    def support_offset(self, q) -> np.ndarray:
        """The COM's (x, y) from the soles' mid-point at ``q`` [m]."""
        centre = self.support_centre(q)
        return pin.centerOfMass(self.model, self.data, q)[:2] - centre

    def corners_height(self, q, side: str) -> float:
        """The lowest corner of ``side``'s sole above the ground [m]."""
        sole = self.h.soles[SIDES.index(side)]
        pin.framesForwardKinematics(self.model, self.data, q)
        M = self.data.oMf[self.sole_ids[SIDES.index(side)]]
        x, y = sole.length / 2, sole.width / 2
        corners = np.array([[x, y, 0.0], [x, -y, 0.0], [-x, y, 0.0], [-x, -y, 0.0]])
        return float((M.rotation @ corners.T)[2].min() + M.translation[2])


UPPER_BODY_WEIGHT = 10.0
"""The weight of the upper body's posture task in the stance QP (the COM's is 100)."""


MOMENTUM_WEIGHT = 10.0
"""The weight of the centroidal angular momentum task (damped to zero, kp 20/s) in the stance
QP: the body leaves the ground without a spin, and flies without turning over."""


def _upper_body(h: Humanoid) -> wbc.TaskEntry:
    """The joints off the legs (torso, arms, head) held at the standing posture: a soft task.

    Without it the QP swings the arms to help the COM (the posture is only regularization),
    and they reach their ranges at speeds their efforts cannot stop.
    """
    model = h.model
    legs = set()
    for sole in h.soles:
        legs |= set(model.supports[model.frames[model.getFrameId(sole.frame)].parentJoint])
    reference = {
        model.names[j]: float(h.q0[model.joints[j].idx_q])
        for j in range(2, model.njoints)
        if j not in legs
    }
    task = wbc.PostureTask(reference, kp=100.0, kd=20.0, name="upper_body")
    return wbc.TaskEntry(task, hard=False, weight=UPPER_BODY_WEIGHT)


def _bisect(crossing, n: int = BISECTION_STEPS) -> float:
    """The least s in (0, 1] where ``crossing(s) <= 0``; ``crossing(0) > 0 >= crossing(1)``."""
    lo, hi = 0.0, 1.0
    for _ in range(n):
        mid = 0.5 * (lo + hi)
        if crossing(mid) > 0.0:
            lo = mid
        else:
            hi = mid
    return hi


class _Stance:
    """A phase on both soles, the balance QP tracking ``reference(t) -> (z, ż, z̈)``."""

    def __init__(self, name: str, reference, t0: float):
        self.name, self.reference, self.t0 = name, reference, t0

    def solve(self, jump: _Jump, q, v, t: float):
        z, vz, az = self.reference(t - self.t0)
        jump.tasks["com_z"].set_reference(az, z, vz)
        return _solve(jump, q, v, t)

    def run(self, jump: _Jump, q, v, t: float):
        dt = jump.dt
        result = self.solve(jump, q, v, t)
        while True:
            self.observe(jump, t, result)
            tau = np.array(result.tau)
            a = jump.accel(q, v, tau)
            forces = {s: np.array(result.forces[s]) for s in SIDES}
            jump.record(t, self.name, q, v, tau, forces, self.reference(t - self.t0))
            if t > jump.t_max:
                raise End("timed out", f"not at rest after t_max = {jump.t_max} s")
            t_end = self.ends_at(jump, t)
            if t_end is not None:  # a timed event inside this step: the phase ends there
                q_end, v_end = jump.step(q, v, tau, t_end - t, a)
                self.ended(jump, t_end)
                return q_end, v_end, t_end
            q_next, v_next = jump.step(q, v, tau, dt, a)
            t_next = t + dt
            result_next = self.solve(jump, q_next, v_next, t_next)
            left = self.leaves(jump, t, q, v, tau, a, result_next)
            if left is not None:
                return left
            self.event(jump, t_next, q_next, v_next)
            q, v, t, result = q_next, v_next, t_next, result_next

    def observe(self, jump: _Jump, t: float, result) -> None:
        """Read the QP's answer at ``t`` (before the row is recorded)."""

    def ends_at(self, jump: _Jump, t: float) -> float | None:
        """The phase's end inside the step from ``t`` if it is a known time, else None."""
        return None

    def ended(self, jump: _Jump, t: float) -> None:
        """The phase ends at ``t``."""

    def leaves(self, jump: _Jump, t: float, q, v, tau, a, result_next) -> tuple | None:
        """The state where the phase ends inside the step from ``t`` (an event), or None."""
        return None

    def event(self, jump: _Jump, t: float, q, v) -> None:
        """Raise :class:`End` if the run ends at the state ``(q, v)`` a step reached."""


def _solve(jump: _Jump, q, v, t: float):
    try:
        return jump.ctrl.solve(q, v)
    except LimitsInfeasible as exc:
        raise End("fallen", f"the limits cannot be met at t = {t:.4f} s ({exc.what})") from None


class _Crouch(_Stance):
    def __init__(self, reference, t0: float, duration: float):
        super().__init__("crouch", reference, t0)
        self.t_end = t0 + duration

    def ends_at(self, jump: _Jump, t: float) -> float | None:
        return self.t_end if t + jump.dt >= self.t_end - 1e-9 else None

    def ended(self, jump: _Jump, t: float) -> None:
        jump.events["crouch_end"] = t


class _PushOff(_Stance):
    """The paper's profile; take-off when the soles' normal forces, ramped out, reach zero.

    The ramps (one per sole, :class:`wbc.ForceRampLimit`) are idle (no bound) until the first
    tick past the profile's end or where a sole's normal force falls to :data:`TAKEOFF_ARM` of
    the weight. Armed, each bounds its normal force by ``s(t) F``, ``F`` the force then, ``s``
    falling linearly from 1 to 0 over :data:`RAMP`. Take-off is where both forces are zero:
    the ramp's end (a known time inside its step) or, if the QP lets them go sooner, the
    crossing located by bisection inside the step where both reached zero. A sole whose
    force reaches zero first rests with none (a unilateral contact at its limit: no force, no
    gap, no acceleration) until the other's does.
    """

    def __init__(self, profile: VerticalProfile, t0: float):
        def ref(t: float):
            return profile.position(t), profile.velocity(t), profile.acceleration(t)

        super().__init__("push-off", ref, t0)
        self.t_end = t0 + profile.duration
        self.armed: float | None = None  # the ramps' start [s]

    def solve(self, jump: _Jump, q, v, t: float):
        """Past the profile's end, its acceleration alone (no feedback on a lagging COM)."""
        for ramp in jump.ramps.values():
            ramp.at_time(t)
        if t < self.t_end:
            return super().solve(jump, q, v, t)
        az = self.reference(t - self.t0)[2]
        pin.centerOfMass(jump.model, jump.data, q, v)
        com, vcom = float(jump.data.com[0][2]), float(jump.data.vcom[0][2])
        jump.tasks["com_z"].set_reference(az, com, vcom)
        return _solve(jump, q, v, t)

    def observe(self, jump: _Jump, t: float, result) -> None:
        if self.armed is not None:
            return
        forces = {side: float(result.forces[side][2]) for side in SIDES}
        if t >= self.t_end or min(forces.values()) <= TAKEOFF_ARM * jump.h.weight:
            self.armed = t
            for side, ramp in jump.ramps.items():  # s = 1 now: the box holds the force itself
                ramp.start = t
                ramp.maximum = max(forces[side], 1e-3)
                ramp.at_time(t)

    def ends_at(self, jump: _Jump, t: float) -> float | None:
        if self.armed is None:
            return None
        take_off = self.armed + RAMP
        return take_off if take_off <= t + jump.dt else None

    def leaves(self, jump: _Jump, t: float, q, v, tau, a, result_next) -> tuple | None:
        """The take-off inside the step from ``t`` if both forces are zero at its end."""
        if max(float(result_next.forces[s][2]) for s in SIDES) > EPS_FORCE:
            return None
        dt = jump.dt

        def crossing(s: float) -> float:
            qs, vs = jump.step(q, v, tau, s * dt, a)
            result = self.solve(jump, qs, vs, t + s * dt)
            return max(float(result.forces[side][2]) for side in SIDES) - EPS_FORCE

        s = _bisect(crossing, TAKEOFF_BISECTION)
        q_end, v_end = jump.step(q, v, tau, s * dt, a)
        self.ended(jump, t + s * dt)
        return q_end, v_end, t + s * dt

    def ended(self, jump: _Jump, t: float) -> None:
        jump.events["take_off"] = t
        jump.events["ramp_start"] = self.armed
        jump.open_all()
        for ramp in jump.ramps.values():  # idle again for the landing
            ramp.start, ramp.maximum = IDLE, math.inf


class _Flight:
    """No contact (then the soles closed by their touchdowns): a QP to the take-off posture.

    A :class:`wbc.ContactQPController` without contact: a :class:`wbc.JointTask` tracks each
    joint's target, within the efforts and the joint ranges (position and velocity barriers):
    the take-off posture, each free ankle's corrected to level its sole (:meth:`torques`).
    """

    name = "flight"
    OMEGA = 20.0
    """The joints' natural frequency [rad/s] (critically damped, in acceleration)."""

    def __init__(self, jump: _Jump, q_land):
        h, model = jump.h, jump.model
        self.q_land = q_land.copy()
        self.ankles = []  # per sole: the v indices of the two joints nearest it
        for fid in jump.sole_ids:
            chain = list(model.supports[model.frames[fid].parentJoint])
            self.ankles.append([model.joints[j].idx_v for j in chain[-2:]])
        self.lo = model.lowerPositionLimit[7:]
        self.up = model.upperPositionLimit[7:]
        self.single: dict = {}  # side -> the single-support QP, built at its touchdown
        # the flight's QP: no contact, the joints tracking the targets below, within the
        # efforts and the ranges (a PD alone let g1's waist leave its range)
        self.names = h.actuated_joints()
        start = {n: float(q_land[model.joints[model.getJointId(n)].idx_q]) for n in self.names}
        self.track = wbc.JointTask(start, kp=self.OMEGA**2, kd=2.0 * self.OMEGA, name="flight")
        self.qp = wbc.ContactQPController(
            model,
            [],
            [wbc.TaskEntry(self.track, hard=False, weight=1.0)],
            [],
            limits=[wbc.TorqueLimit(scale=jump.effort_scale), wbc.JointRangeLimit()],
            damping=1e-6,
        )

    def torques(self, jump: _Jump, q, v) -> np.ndarray:
        """The flight QP's torques: the joints toward the take-off posture.

        Each free sole's ankle goes toward level (its tilt and tilt rate through the ankle's
        two joints).
        """
        model, data = jump.model, jump.data
        target, speed = self.q_land[7:].copy(), np.zeros(model.nv - 6)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        for i, (side, fid) in enumerate(zip(SIDES, jump.sole_ids, strict=True)):
            if side in jump.constraints:
                continue
            J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
            cols = np.array(self.ankles[i])
            Ja = J[3:5, cols]  # roll and pitch (world axes) to zero
            target[cols - 6] = q[cols + 1] + np.linalg.solve(
                Ja, -pin.log3(data.oMf[fid].rotation)[:2]
            )
            speed[cols - 6] = v[cols] + np.linalg.solve(Ja, -(J[3:5] @ v))
        target = np.clip(target, self.lo + 0.02, self.up - 0.02)  # no target past a range
        self.track.set_reference(
            dict(zip(self.names, target.tolist(), strict=True)),
            dict(zip(self.names, speed.tolist(), strict=True)),
        )
        try:
            return np.array(self.qp.solve(q, v).tau)
        except LimitsInfeasible as exc:
            raise End("fallen", f"the flight's limits cannot be met ({exc.what})") from None

    def single_support(self, jump: _Jump, q, v, t: float):
        """The stance QP on the one sole down between the two touchdowns.

        Its cone, the efforts, the ranges; its COM task asks the COM to stop (no feedback on
        position).
        """
        (side,) = jump.constraints
        if side not in self.single:
            ctrl, tasks = balance_controller(
                jump.h,
                mu=jump.mu,
                effort_scale=jump.effort_scale,
                min_normal=0.0,
                tasks=(_upper_body(jump.h),),
                sides=(side,),
            )
            self.single[side] = (ctrl, tasks)
        ctrl, tasks = self.single[side]
        pin.centerOfMass(jump.model, jump.data, q, v)
        for i, axis in enumerate(("com_x", "com_y", "com_z")):
            com, vcom = float(jump.data.com[0][i]), float(jump.data.vcom[0][i])
            tasks[axis].set_reference(0.0, com, vcom)
        try:
            result = ctrl.solve(q, v)
        except LimitsInfeasible as exc:
            raise End("fallen", f"the limits cannot be met at t = {t:.4f} s ({exc.what})") from None
        return np.array(result.tau), {side: np.array(result.forces[side])}

    def run(self, jump: _Jump, q, v, t: float):
        jump.rk4.substeps = FLIGHT_SUBSTEPS
        try:
            return self._run(jump, q, v, t)
        finally:
            jump.rk4.substeps = SUBSTEPS

    def _run(self, jump: _Jump, q, v, t: float):
        dt = jump.dt
        armed = dict.fromkeys(SIDES, False)
        start = {s: jump.corners_height(q, s) for s in SIDES}  # a sole may be tilted by a hair
        while True:
            forces: dict = {}
            if jump.constraints:  # one sole down, the other still flying: its own QP
                tau, forces = self.single_support(jump, q, v, t)
            else:
                tau = self.torques(jump, q, v)
            a = jump.accel(q, v, tau)
            jump.record(t, self.name, q, v, tau, forces, (math.nan,) * 3)
            if t > jump.t_max:
                raise End("timed out", f"still in flight at t_max = {jump.t_max} s")
            q_next, v_next = jump.step(q, v, tau, dt, a)
            open_ = [s for s in SIDES if s not in jump.constraints]
            heights = {s: jump.corners_height(q_next, s) for s in open_}
            for s in open_:
                if not armed[s] and heights[s] < min(start[s], 0.0) - 1e-4:
                    raise End("fallen", f"the {s} sole went through the ground after take-off")
                armed[s] = armed[s] or heights[s] > CLEARANCE
            down = [s for s in open_ if armed[s] and heights[s] <= 0.0]
            if down:

                def crossing(s_: float, q=q, v=v, tau=tau, a=a, down=down) -> float:
                    qs = jump.step(q, v, tau, s_ * dt, a)[0]
                    return min(jump.corners_height(qs, s) for s in down)

                s = _bisect(crossing)
                q_next, v_next = jump.step(q, v, tau, s * dt, a)
                t_next = t + s * dt
                hs = {side: jump.corners_height(q_next, side) for side in down}
                closing = tuple(side for side in down if hs[side] <= min(hs.values()) + 1e-9)
                v_next = self.impact(jump, q_next, v_next, t_next, closing)
                if len(jump.constraints) == len(SIDES):
                    return q_next, v_next, t_next
            else:
                t_next = t + dt
            q, v, t = q_next, v_next, t_next

    def impact(self, jump: _Jump, q, v, t: float, closing) -> np.ndarray:
        for side in closing:
            jump.events[f"touchdown_{side}"] = t
            jump.close(side, q)
        v_plus = pin.impulseDynamics(
            jump.model, jump.data, q, v, jump.cmodels, jump.cdatas, 0.0, jump.prox
        ).copy()
        impulses, i = {}, 0
        for side in SIDES:
            if side in jump.constraints:
                impulses[side] = jump.cdatas[i].contact_force.vector.copy()
                i += 1
        jump.impacts.append(Impact(t, closing, q.copy(), v.copy(), v_plus, impulses))
        return v_plus


class _Landing(_Stance):
    REST_SPEED = 5e-3
    """At rest: the COM slower than this [m/s] and every joint slower than 10x it [rad/s]."""

    def __init__(self, reference, t0: float, duration: float):
        super().__init__("landing", reference, t0)
        self.t_rest = t0 + duration

    def event(self, jump: _Jump, t: float, q, v) -> None:
        if t < self.t_rest:
            return
        pin.centerOfMass(jump.model, jump.data, q, v)
        slow = np.abs(v[6:]).max() < 10.0 * self.REST_SPEED
        if np.linalg.norm(jump.data.vcom[0]) < self.REST_SPEED and slow:
            jump.events["rest"] = t
            raise End("landed", f"at rest at t = {t:.3f} s")


def simulate_jump(
    robot: str | Humanoid = "talos",
    jump_height: float = 0.05,
    depth: float | None = None,
    takeoff_below: float | None = None,
    landing_depth: float | None = None,
    pushoff_time: float | None = None,
    crouch_time: float = 0.8,
    dt: float = 1e-3,
    mu: float = 0.7,
    effort_scale: float = 1.0,
    t_max: float = 5.0,
    until: str | None = None,
    controller: str = "com-zmp",
) -> JumpRun:
    """Simulate ``robot``'s vertical jump, its push-off profile asked for ``jump_height`` [m].

    ``jump_height`` is the profile's ballistic height; where the limits bind the COM rises
    less (``JumpRun.achieved_height``): :func:`sim.humanoid.reach.aim` finds the height to
    ask for a given rise, as ``jumper simulate --robot`` does.

    Args:
        robot: "talos", "g1" or a :class:`~sim.humanoid.Humanoid`.
        jump_height: the push-off profile's height (``ż(T)² / 2g``) [m].
        depth: the crouch below standing [m] (default :data:`CROUCH`).
        takeoff_below: the take-off's COM below standing [m] (default :data:`CROUCH`); the
            push-off's stroke is ``depth - takeoff_below``.
        landing_depth: the landing's rest COM below standing [m] (default :data:`LANDING`).
        pushoff_time: the push-off profile's duration [s] (default: :func:`_pushoff_time`).
        crouch_time: the crouch's duration [s].
        dt: the control and integration step [s].
        mu: the ground's friction coefficient.
        effort_scale: the efforts the QP and the flight's PD may use, times the URDF's.
        t_max: the longest run [s].
        until: a phase of :data:`SCENARIO` to stop before (status "stopped"; the state
            there is the run's ``end_state``), e.g. "flight": the push-off alone.
        controller: the stance QP's variant, one of :data:`CONTROLLERS`.

    Raises:
        InvalidInput: an unknown robot; a non-positive time; a height the push-off profile
            cannot give (:class:`sim.exceptions.InvalidParameter`, naming the largest).
    """
    h = load_humanoid(robot) if isinstance(robot, str) else robot
    if not isinstance(h, Humanoid):
        raise InvalidInput("robot", robot, "talos, g1 or a sim.humanoid.Humanoid")
    crouch = CROUCH.get(h.name, (0.12, 0.0))
    depth = crouch[0] if depth is None else depth
    takeoff_below = crouch[1] if takeoff_below is None else takeoff_below
    stroke = depth - takeoff_below
    if pushoff_time is None:
        pushoff_time = _pushoff_time(jump_height, stroke)
    for label, value in (("dt", dt), ("crouch_time", crouch_time), ("t_max", t_max)):
        if not isinstance(value, int | float) or not math.isfinite(value) or value <= 0.0:
            raise InvalidInput(label, value, "a finite time > 0 [s]")
    if controller not in CONTROLLERS:
        raise InvalidInput("controller", controller, f"one of {', '.join(CONTROLLERS)}")
    jump = _Jump(h, dt, mu, effort_scale, t_max, controller)
    z_stand = jump.tasks["com_z"].position
    z_low = z_stand - depth
    profile = VerticalProfile(jump_height, pushoff_time, stroke, z0=z_low)
    crouch_time = round(crouch_time / dt) * dt
    q, v, t = h.q0.copy(), np.zeros(h.model.nv), 0.0
    for side in SIDES:
        jump.close(side, q)
    landing = z_stand - (LANDING.get(h.name, depth) if landing_depth is None else landing_depth)

    standing_offset = jump.support_offset(h.q0)

    def landing_phase(q, v, t):
        # the COM's x, y over where the soles landed, as it stood over them
        xy = jump.support_centre(q) + standing_offset
        for axis, value in zip(("com_x", "com_y"), xy, strict=True):
            if axis in jump.tasks:  # not in the zmp variant
                jump.tasks[axis].set_reference(0.0, float(value), 0.0)
        pin.centerOfMass(h.model, jump.data, q, v)
        z_td, v0 = float(jump.data.com[0][2]), min(float(jump.data.vcom[0][2]), -1e-3)
        z_rest = min(landing, z_td - 0.02)
        duration = _landing_time(v0, z_td - z_rest)
        return _Landing(_quintic(z_td, v0, 0.0, z_rest, 0.0, 0.0, duration), t, duration)

    builders = {
        "crouch": lambda q, v, t: _Crouch(
            _quintic(z_stand, 0, 0, z_low, 0, 0, crouch_time), t, crouch_time
        ),
        "push-off": lambda q, v, t: _PushOff(profile, t),
        "flight": lambda q, v, t: _Flight(jump, q),
        "landing": landing_phase,
    }
    graph = {phase: target for phase, _, target in SCENARIO}
    status, reason, name = "timed out", "", SCENARIO[0][0]
    try:
        while name is not None:
            if name == until:
                raise End("stopped", f"stopped before the {until} at t = {t:.4f} s")
            q, v, t = builders[name](q, v, t).run(jump, q, v, t)
            name = graph[name]
    except End as end:
        status, reason = end.status, end.reason
    jump.end_state = (q, v, t)
    run = _record(jump, h, jump_height, depth, dt, mu, effort_scale, status, reason)
    run.end_state = jump.end_state
    return run


def _record(jump, h, jump_height, depth, dt, mu, effort_scale, status, reason) -> JumpRun:
    model, data = h.model, h.model.createData()
    q, v = np.array(jump.rows["q"]), np.array(jump.rows["v"])
    com, vcom, hg = [], [], []
    for qk, vk in zip(q, v, strict=True):
        pin.computeCentroidalMomentum(model, data, qk, vk)
        com.append(data.com[0].copy())
        vcom.append(data.vcom[0].copy())
        hg.append(data.hg.vector.copy())
    return JumpRun(
        humanoid=h,
        jump_height=jump_height,
        depth=depth,
        dt=dt,
        mu=mu,
        effort_scale=effort_scale,
        status=status,
        reason=reason,
        t=np.array(jump.rows["t"]),
        phase=list(jump.rows["phase"]),
        q=q,
        v=v,
        tau=np.array(jump.rows["tau"]),
        com=np.array(com),
        vcom=np.array(vcom),
        momentum=np.array(hg),
        closed={s: np.array(c, dtype=bool) for s, c in jump.closed.items()},
        forces={s: np.array(f) for s, f in jump.forces.items()},
        sim_forces={s: np.array(f) for s, f in jump.sim_forces.items()},
        events=dict(jump.events),
        impacts=list(jump.impacts),
        com_ref=np.array(jump.rows["com_ref"], dtype=float),
    )
