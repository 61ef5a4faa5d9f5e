"""PlaCo's dynamics solver on the jumper: a peer timing run in PlaCo's own interpreter.

Run by ``jumper bench`` as ``PYTHON benchmarks/peers/peer_placo.py INPUT.json`` with an
interpreter that has ``placo`` (it pins its own Pinocchio, so it lives in its own venv). Imports
only numpy and placo.

Two problems, chosen by the input's ``"problems"`` (absent: ``["push_off"]`` alone):

``push_off``: the jumper URDF on a free-flyer base, a point contact at the toe (origin of
``foot``), a COM acceleration task (hard) and a joint posture task (soft, weight 1e-2); per
step: set the state, update kinematics, solve (q̈, contact force, torques).

``limits``: the same states, robot and tasks, plus the limits of a real stance: the toe contact
is unilateral (``PointContact.unilateral``: f_z ≥ 0) with Coulomb friction μ = 0.8 (PlaCo's
pyramid |f_x|, |f_y| ≤ μ f_z, ``PointContact.mu``), and the joint torques are bounded by the
URDF effort limits times the input's ``"effort_scale"`` (default 1.0):
``DynamicsSolver.enable_torque_limits(True)`` with ``set_torque_limit`` per joint, hard
inequalities of the QP. Same per-step work as ``push_off``.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

JOINTS = ("ankle", "knee", "hip")
MU = 0.8
"""Coulomb friction coefficient of the toe contact in the ``limits`` problem."""


def build(placo, spec: dict, limits: bool):
    """One problem on its own robot and solver: ``(step, contact, robot, tau_max)``.

    ``step(q, v, acc)`` returns (q̈, τ) for ``push_off``, (q̈, τ, success) for ``limits`` (τ of
    every velocity, the base's 0).
    """
    robot = placo.RobotWrapper(spec["urdf"], placo.Flags.ignore_collisions)
    solver = placo.DynamicsSolver(robot)
    solver.dt = 1e-3
    solver.mask_fbase(False)
    toe = solver.add_position_task("foot", np.array([spec["toe_x"], 0.0, 0.0]))
    contact = solver.add_point_contact(toe)
    toe.configure("toe", "hard", 1.0)
    com = solver.add_com_task(np.zeros(3))
    com.mask.set_axises("xz")  # the sagittal plane (a hard y row is dependent: eiquadprog fails)
    com.configure("com", "hard", 1.0)
    com.kp = 0.0
    com.kd = 0.0
    posture = solver.add_joints_task()
    posture.set_joints(dict(zip(JOINTS, spec["crouch"], strict=True)))
    posture.configure("posture", "soft", 1e-2)
    posture.kp = 16.0
    posture.kd = 8.0
    tau_max = None
    if limits:
        contact.unilateral = True  # f_z >= 0 in the surface frame (world: R_world_surface = I)
        contact.mu = MU  # |f_x|, |f_y| <= mu f_z
        scale = float(spec.get("effort_scale", 1.0))
        effort = robot.model.effortLimit
        tau_max = [scale * float(effort[robot.get_joint_v_offset(n)]) for n in JOINTS]
        solver.enable_torque_limits(True)  # -tau_max <= tau <= tau_max, hard
        for name, bound in zip(JOINTS, tau_max, strict=True):
            solver.set_torque_limit(name, bound)

    def step(q, v, acc):
        a, qj = q[0], q[1:]
        c, s = np.cos(a), np.sin(a)
        T = np.eye(4)
        T[:3, :3] = [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
        T[0, 3] = spec["toe_x"]
        robot.set_T_world_fbase(T)
        for name, value, rate in zip(JOINTS, qj, v[1:], strict=True):
            robot.set_joint(name, value)
            robot.set_joint_velocity(name, rate)
        qd = robot.state.qd
        qd[:6] = (0.0, 0.0, 0.0, 0.0, v[0], 0.0)
        robot.state.qd = qd
        robot.update_kinematics()
        com.target_world = robot.com_world()
        com.ddtarget_world = np.array(acc)
        result = solver.solve(False)
        return (result.qdd, result.tau, result.success) if limits else (result.qdd, result.tau)

    return step, contact, robot, tau_max


def timed(step, states) -> float:
    """One pass over the states: µs per step."""
    start = time.perf_counter()
    for q, v, acc in states:
        step(q, v, acc)
    return (time.perf_counter() - start) / len(states) * 1e6


def main() -> int:
    """Read states from the JSON file in argv[1], print timings as JSON on stdout."""
    import placo

    spec = json.loads(open(sys.argv[1]).read())
    problems = spec.get("problems", ["push_off"])
    states = [(np.array(q), np.array(v), acc) for q, v, acc in spec["states"]]
    built = {p: build(placo, spec, p == "limits") for p in ("push_off", "limits") if p in problems}
    for step, *_ in built.values():
        for q, v, acc in states:
            step(q, v, acc)
    samples: dict[str, list[float]] = {p: [] for p in built}
    for _ in range(spec["repeats"]):
        for p, (step, *_) in built.items():  # interleaved: drift hits every problem alike
            samples[p].append(timed(step, states))
    out: dict = {}
    if "push_off" in built:
        step, _, robot, _ = built["push_off"]
        qdd, tau = step(*states[0])
        out["samples_us"] = samples["push_off"]
        out["nv"] = int(robot.model.nv)
        out["qdd0"] = np.asarray(qdd).tolist()
    if "limits" in built:
        step, contact, _, tau_max = built["limits"]
        failed = sum(not step(q, v, acc)[2] for q, v, acc in states)  # untimed pass
        # PlaCo's arrays are views into its own buffers, which the next solve may reallocate:
        # everything is copied right after the solve at the first state
        qdd, tau, success = step(*states[0])
        qdd, tau = np.array(qdd), np.array(tau)
        force = np.array(contact.wrench).ravel()  # on the robot, world frame [N]
        out["limits_samples_us"] = samples["limits"]
        out["limits_qdd0"] = np.asarray(qdd).tolist()
        out["limits_tau0"] = np.asarray(tau)[6:].tolist()  # the joints (the base's are 0)
        out["limits_status"] = 0 if success else 1  # 0: solved; PlaCo says only success or not
        out["limits_force0"] = force.tolist()
        out["limits_tau_max"] = tau_max
        out["limits_mu"] = MU
        out["limits_failed"] = failed  # states whose solve failed, of len(states)
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
