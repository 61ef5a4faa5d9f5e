"""The compiled engine takes any model Pinocchio builds from a URDF (issue 24, item 3).

talos, g1 and solo12 (free-flyer bases), panda (an unaligned prismatic finger) and ur5, from
example-robot-data: a COM task (hard) and a posture over every 1-DoF joint (soft), solved by the
compiled engine. Checked by physics, not by the other backend alone: the COM acceleration that
Pinocchio computes from the returned q̈ is the one asked (the hard rows), and the torques are
Pinocchio's RNEA at (q, v, q̈) (Eq. 18); and both backends give the same answer.
"""

import numpy as np
import pinocchio as pin
import pytest

import wbc
from wbc.robots import load_example_robot

from .reference import as_backend

ROBOTS = ["talos", "g1", "solo12", "panda", "ur5"]
ACC = 0.1  # [m/s^2] on each COM axis

pytestmark = pytest.mark.skipif(
    not wbc.compiled_available(), reason=f"wbc._core not built: {wbc.compiled_import_error()}"
)


def controller(model, backend):
    names = [model.names[i] for i in range(1, model.njoints) if model.joints[i].nv == 1]
    q0 = pin.neutral(model)
    ref = {n: float(q0[model.joints[model.getJointId(n)].idx_q]) for n in names}
    tasks = [wbc.ComTask(axis, acceleration=ACC) for axis in ("x", "y", "z")]
    posture = wbc.PostureTask(ref, kp=16.0, kd=8.0)
    return as_backend(wbc.QPController(model, tasks, [posture], damping=1e-3), backend)


@pytest.mark.parametrize("name", ROBOTS)
def test_the_engine_runs_example_robots_and_its_answer_is_pinocchios(name):
    model = load_example_robot(name)
    data = model.createData()
    compiled, python = controller(model, "compiled"), controller(model, "python")
    rng = np.random.default_rng(7)
    lo, hi = model.lowerPositionLimit.clip(-3, 3), model.upperPositionLimit.clip(-3, 3)
    for _ in range(5):
        q = pin.randomConfiguration(model, lo, hi)
        v = rng.normal(scale=0.3, size=model.nv)
        res = compiled.solve(q, v)
        assert res.status == "solved"
        pin.centerOfMass(model, data, q, v, res.qdd)
        np.testing.assert_allclose(data.acom[0], [ACC] * 3, rtol=0, atol=1e-8)
        tau = pin.rnea(model, data, q, v, res.qdd)
        scale = max(1.0, float(np.abs(tau).max()))
        np.testing.assert_allclose(res.tau, tau, rtol=0, atol=1e-9 * scale)
        ref = python.solve(q, v)
        np.testing.assert_allclose(res.qdd, ref.qdd, rtol=0, atol=1e-7 * max(1, abs(ref.qdd).max()))
