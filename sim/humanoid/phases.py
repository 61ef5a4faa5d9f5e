"""What a humanoid jump's phases share, and its stance phases (crouch, push-off, landing).

:class:`_Jump` holds one run's model, stance QP, integrator and rows; the stance phases
(:class:`_Stance` and its subclasses) run the QP on both soles until their event. The flight is
:mod:`sim.humanoid.flight`; the scenario that chains them is :mod:`sim.humanoid.jump`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pinocchio as pin

import wbc
from sim.profiles import VerticalProfile
from sim.scenario import Transition
from sim.schema import failed_solve, failed_status
from wbc.exceptions import QPError

from .balance import balance_controller, upper_body_task
from .events import End, _bisect
from .integrator import LieRK4
from .robots import Humanoid

SIDES = ("left", "right")
CONTROLLERS: dict[str, dict[str, Any]] = {
    "com-zmp": {},
    "com": {"cop": False, "momentum": False},
    "zmp": {"com_axes": "z"},
}
"""The stance QP's variants, the paper's three controllers on a robot with feet (options of
:func:`sim.humanoid.balance_controller`, and ``momentum``: the angular momentum task):
com-zmp holds the COM above the soles and each CoP inside its sole; com drops the CoP rows
and the angular momentum task (the CoP free, as Eq. 11 leaves the ZMP: with the COM held,
``L̇ = (c - p) x f`` = 0 puts the CoP under the COM, a ZMP condition by another name); zmp
drops the COM's x and y tasks (the COM free to drift, as Eq. 14 leaves it)."""
SUBSTEPS = 4
"""RK4 steps per control step on the ground."""
FLIGHT_SUBSTEPS = 16
"""RK4 steps per control step in flight, where the momenta must hold to 1e-9 per step: one
1 ms step leaves 5e-8 N s in talos's take-off transient; g1's flight leaves 1e-9 at 8 steps
and 7e-11 at 16 (the error falls 16x: the method's fourth order)."""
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
        options = dict(CONTROLLERS[controller])
        tasks = [upper_body_task(h, UPPER_BODY_WEIGHT)]
        if options.pop("momentum", True):
            momentum = wbc.AngularMomentumTask(kp=20.0)
            tasks.append(wbc.TaskEntry(momentum, hard=False, weight=MOMENTUM_WEIGHT))
        self.ctrl, self.tasks = balance_controller(
            h,
            mu=mu,
            effort_scale=effort_scale,
            min_normal=0.0,
            tasks=tuple(tasks),
            limits=tuple(self.ramps.values()),
            base_weight=BASE_WEIGHT,
            **options,
        )
        self.effort = h.model.effortLimit[6:] * effort_scale
        self.rk4 = LieRK4(h.model, SUBSTEPS)
        self.prox = pin.ProximalSettings(1e-12, 1e-12, 10)
        self.sole_ids = [h.model.getFrameId(s.frame) for s in h.soles]
        self.rows: dict = {k: [] for k in ("t", "phase", "q", "v", "tau", "com_ref")}
        self.forces: dict[str, list] = {s: [] for s in SIDES}
        self.sim_forces: dict[str, list] = {s: [] for s in SIDES}
        self.closed: dict[str, list] = {s: [] for s in SIDES}
        self.events: dict = {}
        self.impacts: list = []
        self.constraints: dict = {}  # side -> its RigidConstraintModel while closed
        self.active: dict[str, dict[str, int]] = {}  # phase -> limit -> rows at a bound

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
    def record(self, t, phase, q, v, tau, forces: dict, com_ref, result) -> None:
        """One row; ``result``: the row's QP answer, whose limits at a bound are counted."""
        counts = self.active.setdefault(phase, {})
        for name, at_bound in result.active_limits.items():
            counts[name] = counts.get(name, 0) + (at_bound > 0)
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


UPPER_BODY_WEIGHT = 0.1
"""The weight of the upper body's posture task in the jump's stance QP (the COM's is 100)."""
BASE_WEIGHT = 0.1
"""The weight of the base's orientation task in the jump's stance QP (balance's is 10)."""
MOMENTUM_WEIGHT = 100.0
"""The weight of the centroidal angular momentum task (damped to zero, kp 20/s) in the jump's
stance QP, equal to the COM's: the body leaves the ground without a spin, and flies without
turning over.

Its push-off is fast (g1's knees and hips extend in 0.1 s), and the legs' segments turning
carry an angular momentum that only the trunk and the arms can cancel: the base's orientation
and the upper body's posture are light (:data:`BASE_WEIGHT`, :data:`UPPER_BODY_WEIGHT`) so
that they may. At 10, 10 and 10, g1 left the ground at 0.10 m with 2.1 N m s about y, turned
0.2 rad forward in flight and landed with its COM 0.15 m ahead of its soles' centres: it fell
(docs/humanoids.md, "Why g1 fell at 0.10 m before")."""


class _Stance:
    """A phase on both soles, the QP tracking ``reference(t) -> (z, ż, z̈)``, to ``ends_with``."""

    ends_with = ""  # the event whose Transition run returns: SCENARIO's edge from the phase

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
            jump.record(t, self.name, q, v, tau, forces, self.reference(t - self.t0), result)
            if t > jump.t_max:
                raise End("timed out", f"not at rest after t_max = {jump.t_max} s")
            t_end = self.ends_at(jump, t)
            if t_end is not None:  # a timed event inside this step: the phase ends there
                q_end, v_end = jump.step(q, v, tau, t_end - t, a)
                self.ended(jump, t_end)
                return Transition(self.ends_with, q_end, v_end, t_end)
            q_next, v_next = jump.step(q, v, tau, dt, a)
            t_next = t + dt
            result_next = self.solve(jump, q_next, v_next, t_next)
            left = self.leaves(jump, t, q, v, tau, a, result_next)
            if left is not None:
                return Transition(self.ends_with, *left)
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
    except QPError as exc:
        raise End(failed_status(exc), failed_solve(exc, f"at t = {t:.4f} s")) from None


class _Crouch(_Stance):
    ends_with = "crouched"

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

    ends_with = "take-off"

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
