"""TSID on the jumper: a peer timing run in TSID's own interpreter.

Run by ``jumper bench`` as ``PYTHON benchmarks/peers/peer_tsid.py INPUT.json`` with an
interpreter that has ``tsid`` (built against ``pin==4.0.0``, so it lives in its own venv).
Imports only numpy, pinocchio and tsid. The problem: the jumper URDF on a free-flyer base
(TSID needs a 6-DoF base), a point contact at the toe (origin of ``foot``, friction cone
μ = 0.8), a COM acceleration task in x-z (hard) and a joint posture task (weight 1e-2); per step:
``computeProblemData``, the HQP solve (eiquadprog), accelerations and torques.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np


def main() -> int:
    """Read states from the JSON file in argv[1], print timings as JSON on stdout."""
    import pinocchio as pin
    import tsid

    spec = json.loads(open(sys.argv[1]).read())
    robot = tsid.RobotWrapper(spec["urdf"], [], pin.JointModelFreeFlyer(), False)
    model = robot.model()
    form = tsid.InverseDynamicsFormulationAccForce("tsid", robot, False)
    q_ref = pin.neutral(model)
    form.computeProblemData(0.0, q_ref, np.zeros(model.nv))
    contact = tsid.ContactPoint("toe", robot, "foot", np.array([0.0, 0.0, 1.0]), 0.8, 1.0, 1e5)
    contact.setKp(np.zeros(3))
    contact.setKd(np.zeros(3))
    contact.useLocalFrame(False)
    contact.setReference(pin.SE3(np.eye(3), np.array([spec["toe_x"], 0.0, 0.0])))
    form.addRigidContact(contact, 1e-5, 1.0, 0)
    com = tsid.TaskComEquality("com", robot)
    com.setKp(np.zeros(3))
    com.setKd(np.zeros(3))
    com.setMask(np.array([1.0, 0.0, 1.0]))
    form.addMotionTask(com, 1.0, 0, 0.0)
    na = robot.na
    posture = tsid.TaskJointPosture("posture", robot)
    posture.setKp(16.0 * np.ones(na))
    posture.setKd(8.0 * np.ones(na))
    form.addMotionTask(posture, 1e-2, 1, 0.0)
    ref = tsid.TrajectorySample(na)
    ref.value(np.array(spec["crouch"]))
    ref.derivative(np.zeros(na))
    ref.second_derivative(np.zeros(na))
    posture.setReference(ref)
    com_ref = tsid.TrajectorySample(3)
    solver = tsid.SolverHQuadProgFast("qp")
    solver.resize(form.nVar, form.nEq, form.nIn)

    def step(q, v, acc):
        a = q[0]
        qf = np.concatenate(
            ([spec["toe_x"], 0.0, 0.0, 0.0, np.sin(a / 2), 0.0, np.cos(a / 2)], q[1:])
        )
        vf = np.concatenate(([0.0, 0.0, 0.0, 0.0, v[0], 0.0], v[1:]))
        com_ref.value(np.zeros(3))
        com_ref.derivative(np.zeros(3))
        com_ref.second_derivative(np.array(acc))
        com.setReference(com_ref)
        hqp = form.computeProblemData(0.0, qf, vf)
        sol = solver.solve(hqp)
        return form.getAccelerations(sol), form.getActuatorForces(sol), sol.status

    states = [(np.array(q), np.array(v), acc) for q, v, acc in spec["states"]]
    for q, v, acc in states:
        step(q, v, acc)
    samples = []
    for _ in range(spec["repeats"]):
        start = time.perf_counter()
        for q, v, acc in states:
            step(q, v, acc)
        samples.append((time.perf_counter() - start) / len(states) * 1e6)
    qdd, tau, status = step(*states[0])
    out = {"samples_us": samples, "nv": int(model.nv), "status": int(status)}
    out["qdd0"] = np.asarray(qdd).tolist()
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
