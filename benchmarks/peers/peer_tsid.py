"""TSID on the jumper: a peer timing run in TSID's own interpreter.

Run by ``jumper bench`` as ``PYTHON benchmarks/peers/peer_tsid.py INPUT.json`` with an
interpreter that has ``tsid`` (built against ``pin==4.0.0``, so it lives in its own venv).
Imports only numpy, pinocchio and tsid.

Two problems, chosen by the input's ``"problems"`` (absent: ``["push_off"]`` alone):

``push_off``: the jumper URDF on a free-flyer base (TSID needs a 6-DoF base), a point contact
at the toe (origin of ``foot``, friction cone μ = 0.8, normal force in [1, 1e5] N), a COM
acceleration task in x-z (hard) and a joint posture task (weight 1e-2); per step:
``computeProblemData``, the HQP solve (eiquadprog), accelerations and torques.

``limits``: the same states, robot and tasks, with the limits of a real stance: the toe
``ContactPoint`` is unilateral from 0 N (minimum normal force 0, maximum 1e5 N) with its
linearized Coulomb cone μ = 0.8, and a ``TaskActuationBounds`` (bounds ± the URDF effort limits
times the input's ``"effort_scale"``, default 1.0) is added with ``addActuationTask`` at
priority 0, a hard inequality of the QP. Same per-step work as ``push_off``.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

MU = 0.8
"""Coulomb friction coefficient of the toe contact (both problems)."""


def build(pin, tsid, spec: dict, limits: bool):
    """One problem on its own robot, formulation and solver: ``(step, form, model, tau_max)``.

    ``step(q, v, acc)`` returns (q̈, τ, HQP status) for ``push_off``, (q̈, τ, HQP output) for
    ``limits`` (its status and contact force are read from it); τ are the actuated joints'.
    """
    robot = tsid.RobotWrapper(spec["urdf"], [], pin.JointModelFreeFlyer(), False)
    model = robot.model()
    form = tsid.InverseDynamicsFormulationAccForce("tsid", robot, False)
    q_ref = pin.neutral(model)
    form.computeProblemData(0.0, q_ref, np.zeros(model.nv))
    f_min = 0.0 if limits else 1.0  # limits: unilateral from 0 N (the constructor takes 0)
    contact = tsid.ContactPoint("toe", robot, "foot", np.array([0.0, 0.0, 1.0]), MU, f_min, 1e5)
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
    keep = [robot, contact, posture, ref]  # the formulation holds these by reference only
    tau_max = None
    if limits:
        scale = float(spec.get("effort_scale", 1.0))
        tau_max = scale * np.asarray(model.effortLimit)[-na:]
        bounds = tsid.TaskActuationBounds("torque_bounds", robot)
        bounds.setBounds(-tau_max, tau_max)
        form.addActuationTask(bounds, 1.0, 0, 0.0)  # priority 0: a constraint
        keep.append(bounds)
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
        return (
            form.getAccelerations(sol),
            form.getActuatorForces(sol),
            sol if limits else sol.status,
        )

    step.keep = keep  # alive as long as the step
    return step, form, model, tau_max


def timed(step, states) -> float:
    """One pass over the states: µs per step."""
    start = time.perf_counter()
    for q, v, acc in states:
        step(q, v, acc)
    return (time.perf_counter() - start) / len(states) * 1e6


def main() -> int:
    """Read states from the JSON file in argv[1], print timings as JSON on stdout."""
    import pinocchio as pin
    import tsid

    spec = json.loads(open(sys.argv[1]).read())
    problems = spec.get("problems", ["push_off"])
    states = [(np.array(q), np.array(v), acc) for q, v, acc in spec["states"]]
    built = {
        p: build(pin, tsid, spec, p == "limits") for p in ("push_off", "limits") if p in problems
    }
    for step, *_ in built.values():
        for q, v, acc in states:
            step(q, v, acc)
    samples: dict[str, list[float]] = {p: [] for p in built}
    for _ in range(spec["repeats"]):
        for p, (step, *_) in built.items():  # interleaved: drift hits every problem alike
            samples[p].append(timed(step, states))
    out: dict = {}
    if "push_off" in built:
        step, _, model, _ = built["push_off"]
        qdd, tau, status = step(*states[0])
        out.update(samples_us=samples["push_off"], nv=int(model.nv), status=int(status))
        out["qdd0"] = np.asarray(qdd).tolist()
    if "limits" in built:
        step, form, _, tau_max = built["limits"]
        failed = sum(int(step(q, v, acc)[2].status) != 0 for q, v, acc in states)  # untimed
        qdd, tau, sol = step(*states[0])
        out["limits_samples_us"] = samples["limits"]
        out["limits_qdd0"] = np.asarray(qdd).tolist()
        out["limits_tau0"] = np.asarray(tau).tolist()
        out["limits_status"] = int(sol.status)  # TSID's HQP status: 0 optimal
        out["limits_force0"] = np.asarray(form.getContactForce("toe", sol)).tolist()
        out["limits_tau_max"] = tau_max.tolist()
        out["limits_mu"] = MU
        out["limits_failed"] = failed  # states whose solve failed, of len(states)
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
