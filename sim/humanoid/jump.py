"""A humanoid's jump: crouch, push off, fly, land; the paper's push-off on a robot with feet.

The scenario is a graph of phases (:data:`SCENARIO`, a :class:`sim.scenario.Scenario` run as
the planar jumper's are); each phase runs its own steps until its event, and the graph's edge
for that event names the next phase:

- **crouch** (both soles held): the COM down by ``depth`` from standing, a quintic from rest to
  rest, then the push-off (a timed switch at a step's boundary);
- **push-off** (both soles held): the paper's vertical COM profile
  (:class:`sim.profiles.VerticalProfile`) from the crouch up to the take-off height with the
  velocity that reaches ``jump_height``, ending with ``z̈ = -g``; past its end the acceleration
  keeps falling, and each sole's normal force bound is ramped from its force then to zero
  (:class:`~sim.humanoid.phases._PushOff`): **take-off** where both forces are zero, inside a
  step.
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


The stance phases and what a run shares are :mod:`sim.humanoid.phases`, the flight
:mod:`sim.humanoid.flight`; this module chains them and records the run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from sim.profiles import VerticalProfile, max_jump_height
from sim.scenario import Scenario, Transition
from wbc.checks import positive
from wbc.exceptions import InvalidInput

from .events import End
from .flight import _Flight
from .phases import (
    CONTROLLERS,
    SIDES,
    _Crouch,
    _Jump,
    _Landing,
    _PushOff,
)
from .robots import Humanoid, load_humanoid

SCENARIO = Scenario(
    "humanoid",
    (
        ("crouch", "crouched", "push-off"),
        ("push-off", "take-off", "flight"),
        ("flight", "touchdown", "landing"),
        ("landing", "at rest", None),
    ),
)
"""The phase graph (:class:`sim.scenario.Scenario`, the planar jumper's kind): the crouch's
profile ends; take-off, the soles' normal forces at zero; touchdown of the last sole; at
rest."""
CROUCH = {"talos": (0.15, 0.05), "g1": (0.15, 0.0)}
"""Per robot: the crouch's depth below standing and the take-off's [m] (the push-off's stroke
is their difference). talos takes off with its knees bent: its knees' velocity limit (7 rad/s)
binds before the legs straighten. g1 takes off at its standing height (its knees bent 0.3
rad): the longer stroke asks smaller accelerations of its 35 N m waist and ankles."""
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
    active_limits: dict = field(default_factory=dict)
    """Phase -> limit -> the rows whose QP answer had that limit at a bound."""
    requested_rise: float | None = None
    """The COM rise the profile was aimed at (:func:`sim.humanoid.reach.humanoid_jump`)."""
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
        positive(label, value, "a finite time > 0 [s]")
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
    status, reason = "timed out", ""
    last = [Transition("start", q, v, t)]  # the transition into the phase that ran last

    def build(name: str):
        def make(into: Transition):
            last[0] = into
            if name == until:
                raise End("stopped", f"stopped before the {until} at t = {into.t:.4f} s")
            return builders[name](into.q, into.v, into.t)

        return make

    try:
        SCENARIO.run(
            {name: build(name) for name in SCENARIO.phases},
            last[0],
            lambda phase, into: phase.run(jump, into.q, into.v, into.t),
        )
    except End as end:
        status, reason = end.status, end.reason
    end_state = (last[0].q, last[0].v, last[0].t)
    run = _record(jump, h, jump_height, depth, dt, mu, effort_scale, status, reason)
    run.end_state = end_state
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
        active_limits={phase: dict(counts) for phase, counts in jump.active.items()},
    )
