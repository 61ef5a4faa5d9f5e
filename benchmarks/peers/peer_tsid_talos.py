"""TSID on talos's balance problem: a peer timing run in TSID's own interpreter.

Run as ``PYTHON benchmarks/peers/peer_tsid_talos.py INPUT.json`` with an interpreter that has
``tsid`` (built against ``pin==4.0.0``, in its own venv; see ``benchmarks/jumper_bench/peers.py``).
Imports only numpy, pinocchio and tsid.

The problem is jumper's ``sim.humanoid.balance_controller`` written in TSID: talos
(``talos_reduced.urdf``, free-flyer), two ``Contact6d`` soles (each four corner points of the
rectangle given, normal z, friction ``mu``, normal force from ``min_normal``), the COM
(``TaskComEquality``, kp 100, kd 20, weight 100), the base orientation (``TaskSE3Equality``
masked to its angular rows, kp 100, kd 20, weight 10), the posture (``TaskJointPosture``, kp 10,
kd 2 sqrt(10), weight 1e-2) and the URDF's efforts (``TaskActuationBounds``, a constraint). Per
step: ``computeProblemData``, the HQP solve (eiquadprog), the accelerations and torques.
"""

from __future__ import annotations

import json
import math
import sys
import time

import numpy as np


def build(pin, tsid, spec: dict):
    """The problem: ``step(q, v) -> (q̈, τ, status)`` and what it holds."""
    robot = tsid.RobotWrapper(spec["urdf"], spec["package_dirs"], pin.JointModelFreeFlyer(), False)
    model = robot.model()
    q0 = np.array(spec["q0"])
    form = tsid.InverseDynamicsFormulationAccForce("tsid", robot, False)
    form.computeProblemData(0.0, q0, np.zeros(model.nv))
    data = form.data()
    keep = [robot]
    for frame, length, width in spec["soles"]:
        x, y = length / 2.0, width / 2.0
        points = np.array([[x, -x, -x, x], [y, y, -y, -y], [0.0, 0.0, 0.0, 0.0]])
        contact = tsid.Contact6d(
            frame,
            robot,
            frame,
            points,
            np.array([0.0, 0.0, 1.0]),
            spec["mu"],
            spec["min_normal"],
            1e5,
        )
        contact.setKp(np.zeros(6))
        contact.setKd(np.zeros(6))
        contact.setReference(robot.framePosition(data, model.getFrameId(frame)))
        form.addRigidContact(contact, 1e-5, 1.0, 0)
        keep.append(contact)
    com = tsid.TaskComEquality("com", robot)
    com.setKp(100.0 * np.ones(3))
    com.setKd(20.0 * np.ones(3))
    com_ref = tsid.TrajectorySample(3)
    com_ref.value(robot.com(data))
    com_ref.derivative(np.zeros(3))
    com_ref.second_derivative(np.zeros(3))
    com.setReference(com_ref)
    form.addMotionTask(com, 100.0, 1, 0.0)
    base = tsid.TaskSE3Equality("base", robot, spec["base_frame"])
    base.setKp(100.0 * np.ones(6))
    base.setKd(20.0 * np.ones(6))
    base.setMask(np.array([0.0, 0.0, 0.0, 1.0, 1.0, 1.0]))
    trajectory = tsid.TrajectorySE3Constant(
        "base", robot.framePosition(data, model.getFrameId(spec["base_frame"]))
    )
    base.setReference(trajectory.computeNext())
    form.addMotionTask(base, 10.0, 1, 0.0)
    na = robot.na
    posture = tsid.TaskJointPosture("posture", robot)
    posture.setKp(10.0 * np.ones(na))
    posture.setKd(2.0 * math.sqrt(10.0) * np.ones(na))
    ref = tsid.TrajectorySample(na)
    ref.value(q0[7:])
    ref.derivative(np.zeros(na))
    ref.second_derivative(np.zeros(na))
    posture.setReference(ref)
    form.addMotionTask(posture, 1e-2, 1, 0.0)
    tau_max = np.asarray(model.effortLimit)[-na:]
    bounds = tsid.TaskActuationBounds("torque_bounds", robot)
    bounds.setBounds(-tau_max, tau_max)
    form.addActuationTask(bounds, 1.0, 0, 0.0)
    keep += [com, com_ref, base, trajectory, posture, ref, bounds]
    solver = tsid.SolverHQuadProgFast("qp")
    solver.resize(form.nVar, form.nEq, form.nIn)

    def step(q, v):
        hqp = form.computeProblemData(0.0, q, v)
        sol = solver.solve(hqp)
        return form.getAccelerations(sol), form.getActuatorForces(sol), sol.status

    step.keep = keep
    step.form = form
    return step


def main() -> int:
    """Read states from the JSON file in argv[1], print timings as JSON on stdout."""
    import pinocchio as pin
    import tsid

    spec = json.loads(open(sys.argv[1]).read())
    states = [(np.array(q), np.array(v)) for q, v in spec["states"]]
    step = build(pin, tsid, spec)
    for q, v in states:  # warm up
        step(q, v)
    samples = []
    for _ in range(spec["repeats"]):
        start = time.perf_counter()
        for q, v in states:
            step(q, v)
        samples.append((time.perf_counter() - start) / len(states) * 1e6)
    failed = sum(int(step(q, v)[2]) != 0 for q, v in states)
    qdd, tau, status = step(*states[0])
    out = {
        "samples_us": samples,
        "failed": failed,
        "status0": int(status),
        "qdd0": np.asarray(qdd).tolist(),
        "tau0": np.asarray(tau).tolist(),
        "n_var": int(step.form.nVar),
        "n_eq": int(step.form.nEq),
        "n_in": int(step.form.nIn),
    }
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
