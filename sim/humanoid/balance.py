"""Balance on two feet: stand, squat, recover from a push; Pinocchio's constrained dynamics.

The controller (:func:`balance_controller`) is a :class:`wbc.ContactQPController` on the
humanoid's free-flyer model: two :class:`wbc.SurfaceContact` soles (their wrenches in the QP,
each inside its :class:`wbc.SurfaceWrenchLimit`: friction pyramid, CoP in the sole, yaw
torque), the COM on x, y, z (:class:`wbc.ComTask`, PD), the base's orientation
(:class:`wbc.FrameTask`), the posture as regularization, the URDF's efforts
(:class:`wbc.TorqueLimit`) and joint ranges (:class:`wbc.JointRangeLimit`).

The simulation (:func:`simulate_balance`) steps the model with ``pin.constraintDynamics`` and
two 6-D rigid contacts at the soles (Pinocchio's contact solver, not one written here), the
torques the QP returns held over each step of ``dt``: ``v += a dt``, ``q = pin.integrate(q, v
dt)`` (the Lie group of the base). A push is a change of the base's velocity projected on the
contacts by ``pin.impulseDynamics``. The contacts are bilateral in the simulation: a foot can
only "lift" there as a normal force below zero or a CoP outside its sole, which
:meth:`BalanceRun.checks` reports.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

import wbc
from wbc.checks import positive
from wbc.exceptions import InvalidInput

from .robots import Humanoid, load_humanoid

SCENARIOS = ("stand", "squat", "push")


def balance_controller(
    h: Humanoid,
    mu: float = 0.7,
    effort_scale: float = 1.0,
    min_normal: float = 10.0,
    limits: tuple = (),
    tasks: tuple = (),
    sides: tuple = ("left", "right"),
    com_axes: str = "xyz",
    cop: bool = True,
    base_weight: float = 10.0,
) -> tuple[wbc.ContactQPController, dict]:
    """The balance QP of ``h`` at its standing posture; returns (controller, its tasks by name).

    Tasks (soft, weights): COM x, y, z (kp 100, kd 20; 100), the base orientation (kp 100, kd
    20; ``base_weight``, 10); regularization: the posture at ``h.q0`` (kp 10, kd 2 sqrt(10);
    weight 1e-2).
    Limits: each sole's wrench cone (``mu``, ``min_normal`` [N]), the efforts times
    ``effort_scale``, the joint ranges; then ``limits`` (more of them, e.g. a
    :class:`wbc.ForceRampLimit` on "left" or "right"); ``tasks``: more
    :class:`wbc.TaskEntry` objects; ``sides``: the soles in contact ("left", "right" or both);
    ``com_axes``: the COM's axes held ("z": the paper's ZMP-only controller, the COM free to
    drift); ``cop``: False drops each sole's CoP and yaw rows (friction and a pushing normal
    force only: the paper's COM-only controller, the CoP free to leave the sole).
    """
    model, q0 = h.model, h.q0
    positive("base_weight", base_weight, "a finite weight > 0")
    data = model.createData()
    com0 = pin.centerOfMass(model, data, q0)
    contacts = [
        wbc.SurfaceContact(sole.frame, sole.length, sole.width, name=side)
        for side, sole in zip(("left", "right"), h.soles, strict=True)
        if side in sides
    ]
    com = [
        wbc.ComTask(a, position=float(com0[i]), kp=100.0, kd=20.0)
        for i, a in enumerate("xyz")
        if a in com_axes
    ]
    base = wbc.FrameTask(h.base_frame, mode="orientation", kp=100.0, kd=20.0, name="base")
    state = wbc.RobotState(model).update(q0, np.zeros(model.nv))
    base.hold(state)
    reference = {n: float(q0[model.joints[model.getJointId(n)].idx_q]) for n in h.actuated_joints()}
    posture = wbc.PostureTask(reference, kp=10.0, kd=2.0 * math.sqrt(10.0))
    entries = [wbc.TaskEntry(t, hard=False, weight=100.0) for t in com]
    entries.append(wbc.TaskEntry(base, hard=False, weight=base_weight))
    entries += list(tasks)
    stack_limits: list[wbc.Limit]
    if cop:
        stack_limits = [wbc.SurfaceWrenchLimit(c, mu=mu, minimum=min_normal) for c in contacts]
    else:
        stack_limits = [wbc.NormalForceLimit(c.name, minimum=min_normal) for c in contacts]
        stack_limits += [wbc.FrictionLimit(c.name, mu=mu) for c in contacts]
    stack_limits += [wbc.TorqueLimit(scale=effort_scale), wbc.JointRangeLimit(), *limits]
    ctrl = wbc.ContactQPController(
        model,
        contacts,
        entries,
        [posture],
        regularization_weight=1e-2,
        limits=stack_limits,
        force_regularization=1e-6,
        damping=1e-6,
    )
    named = {f"com_{t.axis}": t for t in com} | {"base": base, "posture": posture}
    return ctrl, named


def upper_body_task(h: Humanoid, weight: float) -> wbc.TaskEntry:
    """The joints off the legs (torso, arms, head) held at the standing posture: a soft task.

    kp 100, kd 20, of ``weight`` (the jump's stance QPs').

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
    return wbc.TaskEntry(task, hard=False, weight=weight)


@dataclass
class BalanceRun:
    """A balance simulation's record, one row per step (before the step).

    Attributes:
        t [s]; q, v, tau: (N, nq), (N, nv), (N, nv) (tau 0 on the base);
        com, com_ref: (N, 3) [m]; forces: foot -> (N, 6) the QP's wrench (sole axes, at its
        centre) [N, N m]; sim_forces: the same from ``pin.constraintDynamics``; cop: foot ->
        (N, 2) the QP's CoP in the sole's frame [m]; sole_drift: foot -> (N,) the sole
        centre's distance from where it started [m]; status: the QP's status per step;
        solve_us: its solve time.
    """

    humanoid: Humanoid
    scenario: str
    dt: float
    mu: float
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    com: np.ndarray
    com_ref: np.ndarray
    forces: dict
    sim_forces: dict
    cop: dict
    sole_drift: dict
    status: list = field(default_factory=list)
    solve_us: np.ndarray = field(default_factory=lambda: np.zeros(0))
    push_step: int | None = None

    def checks(self) -> dict:
        """The run's physical checks, worst over every step (margins >= 0 mean within).

        ``cop_margin``: the least distance of a CoP inside its sole's rectangle [m];
        ``cone_margin``: the least ``mu' f_z - |f_t|`` over both tangents, ``mu' = mu/sqrt 2``
        [N]; ``normal_min`` [N]; ``torque_margin``: least ``effort - |tau|`` [N m];
        ``range_margin``: least distance to a joint's range [rad]; each for the QP's forces
        and, ``sim_*``, for the simulation's.
        """
        h, m = self.humanoid, self.humanoid.model
        mu = self.mu / math.sqrt(2.0)
        out: dict = {"steps": len(self.t), "solved": sum(s == "solved" for s in self.status)}
        for prefix, forces in (("", self.forces), ("sim_", self.sim_forces)):
            cop_margin, cone, normal = math.inf, math.inf, math.inf
            for side, sole in zip(("left", "right"), h.soles, strict=True):
                f = forces[side]
                fz = f[:, 2]
                normal = min(normal, float(fz.min()))
                cone = min(cone, float((mu * fz - np.abs(f[:, 0])).min()))
                cone = min(cone, float((mu * fz - np.abs(f[:, 1])).min()))
                cx, cy = -f[:, 4] / fz, f[:, 3] / fz
                cop_margin = min(
                    cop_margin,
                    float((sole.length / 2 - np.abs(cx)).min()),
                    float((sole.width / 2 - np.abs(cy)).min()),
                )
            out[f"{prefix}cop_margin"] = cop_margin
            out[f"{prefix}cone_margin"] = cone
            out[f"{prefix}normal_min"] = normal
        effort = m.effortLimit[6:]
        out["torque_margin"] = float((effort - np.abs(self.tau[:, 6:])).min())
        lo, up = m.lowerPositionLimit[7:], m.upperPositionLimit[7:]
        out["range_margin"] = float(np.minimum(self.q[:, 7:] - lo, up - self.q[:, 7:]).min())
        out["sole_drift_max"] = max(float(d.max()) for d in self.sole_drift.values())
        return out


def _squat(z0: float, depth: float, period: float):
    """COM height, velocity, acceleration at t: down by depth and back in period (cosine)."""
    w = 2.0 * math.pi / period

    def ref(t: float) -> tuple[float, float, float]:
        if t >= period:
            return z0, 0.0, 0.0
        return (
            z0 - depth * (1.0 - math.cos(w * t)) / 2.0,
            -depth * w * math.sin(w * t) / 2.0,
            -depth * w * w * math.cos(w * t) / 2.0,
        )

    return ref


def simulate_balance(
    robot: str | Humanoid = "talos",
    scenario: str = "stand",
    duration: float | None = None,
    dt: float = 1e-3,
    mu: float = 0.7,
    depth: float = 0.15,
    period: float = 1.5,
    push: tuple[float, float] = (0.3, 0.3),
    push_time: float = 0.3,
    effort_scale: float = 1.0,
) -> BalanceRun:
    """Simulate ``scenario`` on ``robot`` and return the record.

    Args:
        robot: "talos", "g1" or a :class:`~sim.humanoid.Humanoid`.
        scenario: "stand" (hold the posture), "squat" (the COM down ``depth`` [m] and back
            up in ``period`` [s]) or "push" (the base's velocity changed by ``push`` = (x, y)
            [m/s], world axes, at ``push_time`` [s]).
        duration: simulated time [s] (default: stand 1 s, squat ``period`` + 0.5 s, push
            ``push_time`` + 2 s).
        dt: the step [s].
        mu: the friction coefficient of the ground.

    Raises:
        InvalidInput: an unknown robot or scenario, a non-positive dt or duration.
    """
    h = load_humanoid(robot) if isinstance(robot, str) else robot
    if not isinstance(h, Humanoid):
        raise InvalidInput("robot", robot, "talos, g1 or a sim.humanoid.Humanoid")
    if scenario not in SCENARIOS:
        raise InvalidInput("scenario", scenario, f"one of {', '.join(SCENARIOS)}")
    if duration is None:
        duration = {"stand": 1.0, "squat": period + 0.5, "push": push_time + 2.0}[scenario]
    for label, value in (("dt", dt), ("duration", duration), ("period", period)):
        positive(label, value, "a finite time > 0 [s]")
    model = h.model
    data = model.createData()
    ctrl, tasks = balance_controller(h, mu=mu, effort_scale=effort_scale)
    q, v = h.q0.copy(), np.zeros(model.nv)
    pin.framesForwardKinematics(model, data, q)
    models, starts = pin.StdVec_RigidConstraintModel(), []
    for sole in h.soles:
        fid = model.getFrameId(sole.frame)
        frame = model.frames[fid]
        starts.append(data.oMf[fid].translation.copy())
        models.append(
            pin.RigidConstraintModel(
                pin.ContactType.CONTACT_6D,
                model,
                frame.parentJoint,
                frame.placement,
                0,
                data.oMf[fid],
                pin.LOCAL,
            )
        )
    datas = pin.StdVec_RigidConstraintData()
    for cm in models:
        datas.append(cm.createData())
    pin.initConstraintDynamics(model, data, models, datas)
    prox = pin.ProximalSettings(1e-12, 1e-12, 10)
    z0 = tasks["com_z"].position
    squat = _squat(z0, depth, period) if scenario == "squat" else None
    n = int(round(duration / dt))
    rec: dict[str, list[Any]] = {k: [] for k in ("t", "q", "v", "tau", "com", "com_ref", "us")}
    forces: dict[str, list[np.ndarray]] = {side: [] for side in ("left", "right")}
    sim_forces: dict[str, list[np.ndarray]] = {side: [] for side in ("left", "right")}
    drift: dict[str, list[float]] = {side: [] for side in ("left", "right")}
    status = []
    push_step = int(round(push_time / dt)) if scenario == "push" else None
    sole_ids = [model.getFrameId(s.frame) for s in h.soles]
    for k in range(n):
        t = k * dt
        if squat is not None:
            z, vz, az = squat(t)
            task = tasks["com_z"]
            task.set_reference(az, z, vz)
        if k == push_step:  # the base's linear velocity is in its own axes
            R = pin.Quaternion(q[3:7]).toRotationMatrix()
            v = v.copy()
            v[0:3] += R.T @ np.array([push[0], push[1], 0.0])
            v = pin.impulseDynamics(model, data, q, v, models, datas, 0.0, prox).copy()
        result = ctrl.solve(q, v)
        tau = result.tau
        a = pin.constraintDynamics(model, data, q, v, tau, models, datas, prox)
        pin.framesForwardKinematics(model, data, q)
        rec["t"].append(t)
        rec["q"].append(q.copy())
        rec["v"].append(v.copy())
        rec["tau"].append(np.array(tau))
        rec["com"].append(np.array(result.com))
        rec["com_ref"].append([tasks[f"com_{a}"].position for a in "xyz"])
        rec["us"].append(result.solve_time_us)
        status.append(result.status.value if hasattr(result.status, "value") else result.status)
        for i, side in enumerate(("left", "right")):
            forces[side].append(np.array(result.forces[side]))
            sim_forces[side].append(datas[i].contact_force.vector.copy())
            drift[side].append(float(np.linalg.norm(data.oMf[sole_ids[i]].translation - starts[i])))
        v = v + a * dt
        q = pin.integrate(model, q, v * dt)
    fz = {side: np.array(forces[side]) for side in forces}
    cop = {side: np.column_stack([-f[:, 4] / f[:, 2], f[:, 3] / f[:, 2]]) for side, f in fz.items()}
    return BalanceRun(
        humanoid=h,
        scenario=scenario,
        dt=dt,
        mu=mu,
        t=np.array(rec["t"]),
        q=np.array(rec["q"]),
        v=np.array(rec["v"]),
        tau=np.array(rec["tau"]),
        com=np.array(rec["com"]),
        com_ref=np.array(rec["com_ref"]),
        forces=fz,
        sim_forces={side: np.array(f) for side, f in sim_forces.items()},
        cop=cop,
        sole_drift={side: np.array(d) for side, d in drift.items()},
        status=[str(s) for s in status],
        solve_us=np.array(rec["us"]),
        push_step=push_step,
    )
