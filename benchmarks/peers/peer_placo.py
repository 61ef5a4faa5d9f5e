"""PlaCo's dynamics solver on the jumper: a peer timing run in PlaCo's own interpreter.

Run by ``jumper bench`` as ``PYTHON benchmarks/peers/peer_placo.py INPUT.json`` with an
interpreter that has ``placo`` (it pins its own Pinocchio, so it lives in its own venv). Imports
only numpy and placo.
The problem: the jumper URDF on a free-flyer base, a point contact at the toe (origin of
``foot``), a COM acceleration task (hard) and a joint posture task (soft, weight 1e-2); per
step: set the state, update kinematics, solve (q̈, contact force, torques).
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np


def main() -> int:
    """Read states from the JSON file in argv[1], print timings as JSON on stdout."""
    import placo

    spec = json.loads(open(sys.argv[1]).read())
    robot = placo.RobotWrapper(spec["urdf"], placo.Flags.ignore_collisions)
    solver = placo.DynamicsSolver(robot)
    solver.dt = 1e-3
    solver.mask_fbase(False)
    toe = solver.add_position_task("foot", np.array([spec["toe_x"], 0.0, 0.0]))
    solver.add_point_contact(toe)
    toe.configure("toe", "hard", 1.0)
    com = solver.add_com_task(np.zeros(3))
    com.mask.set_axises("xz")  # the sagittal plane (a hard y row is dependent: eiquadprog fails)
    com.configure("com", "hard", 1.0)
    com.kp = 0.0
    com.kd = 0.0
    posture = solver.add_joints_task()
    posture.set_joints(dict(zip(("ankle", "knee", "hip"), spec["crouch"], strict=True)))
    posture.configure("posture", "soft", 1e-2)
    posture.kp = 16.0
    posture.kd = 8.0

    def step(q, v, acc):
        a, qj = q[0], q[1:]
        c, s = np.cos(a), np.sin(a)
        T = np.eye(4)
        T[:3, :3] = [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
        T[0, 3] = spec["toe_x"]
        robot.set_T_world_fbase(T)
        for name, value, rate in zip(("ankle", "knee", "hip"), qj, v[1:], strict=True):
            robot.set_joint(name, value)
            robot.set_joint_velocity(name, rate)
        qd = robot.state.qd
        qd[:6] = (0.0, 0.0, 0.0, 0.0, v[0], 0.0)
        robot.state.qd = qd
        robot.update_kinematics()
        com.target_world = robot.com_world()
        com.ddtarget_world = np.array(acc)
        result = solver.solve(False)
        return result.qdd, result.tau

    states = [(np.array(q), np.array(v), acc) for q, v, acc in spec["states"]]
    for q, v, acc in states:
        step(q, v, acc)
    samples = []
    for _ in range(spec["repeats"]):
        start = time.perf_counter()
        for q, v, acc in states:
            step(q, v, acc)
        samples.append((time.perf_counter() - start) / len(states) * 1e6)
    qdd, tau = step(*states[0])
    out = {"samples_us": samples, "nv": int(robot.model.nv), "qdd0": np.asarray(qdd).tolist()}
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
