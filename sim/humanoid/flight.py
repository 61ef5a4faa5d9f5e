"""A humanoid jump's flight: no contact, then each sole's touchdown and impact."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

import wbc
from sim.scenario import Transition
from sim.schema import failed_solve, failed_status
from wbc.exceptions import QPError

from .balance import balance_controller, upper_body_task
from .events import End, Impact, _bisect
from .phases import (
    BASE_WEIGHT,
    CLEARANCE,
    FLIGHT_SUBSTEPS,
    SIDES,
    SUBSTEPS,
    UPPER_BODY_WEIGHT,
    _Jump,
)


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
            self.last = self.qp.solve(q, v)
            return np.array(self.last.tau)
        except QPError as exc:
            raise End(failed_status(exc), failed_solve(exc, "in flight")) from None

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
                tasks=(upper_body_task(jump.h, UPPER_BODY_WEIGHT),),
                sides=(side,),
                base_weight=BASE_WEIGHT,
            )
            self.single[side] = (ctrl, tasks)
        ctrl, tasks = self.single[side]
        pin.centerOfMass(jump.model, jump.data, q, v)
        for i, axis in enumerate(("com_x", "com_y", "com_z")):
            com, vcom = float(jump.data.com[0][i]), float(jump.data.vcom[0][i])
            tasks[axis].set_reference(0.0, com, vcom)
        try:
            result = ctrl.solve(q, v)
        except QPError as exc:
            raise End(failed_status(exc), failed_solve(exc, f"at t = {t:.4f} s")) from None
        self.last = result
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
            jump.record(t, self.name, q, v, tau, forces, (math.nan,) * 3, self.last)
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

                fraction = _bisect(crossing)  # of the step, at the touchdown
                q_next, v_next = jump.step(q, v, tau, fraction * dt, a)
                t_next = t + fraction * dt
                hs = {side: jump.corners_height(q_next, side) for side in down}
                closing = tuple(side for side in down if hs[side] <= min(hs.values()) + 1e-9)
                v_next = self.impact(jump, q_next, v_next, t_next, closing)
                if len(jump.constraints) == len(SIDES):
                    return Transition("touchdown", q_next, v_next, t_next)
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
