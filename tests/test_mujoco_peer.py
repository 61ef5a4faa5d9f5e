"""jumper bench's MuJoCo peer steps the same body as ours (issue 29, item 2)."""

import numpy as np
import pinocchio as pin
import pytest

import wbc

mujoco = pytest.importorskip(
    "mujoco", reason="mujoco is in the test extra: pip install -e '.[test]'"
)


@pytest.fixture(scope="module")
def body():
    from benchmarks.jumper_bench.mujoco_peer import TOE_RADIUS, jumper_mjcf

    models = wbc.jumper.load_models()
    model, qpos = jumper_mjcf(models)
    return models, model, qpos, TOE_RADIUS


def test_the_mujoco_body_is_ours_segment_by_segment(body):
    """MuJoCo's URDF import plus the planar base: the same masses, inertias and kinematics.
    At the crouch and at random configurations, each segment's centre of mass is where
    Pinocchio puts it (the same q, MuJoCo's z raised by the toe sphere's radius)."""
    models, model, qpos, radius = body
    flight = models.flight
    fdata = flight.createData()
    data = mujoco.MjData(model)
    assert model.nq == flight.nq == 6
    rng = np.random.default_rng(0)
    for q in [qpos - [0.0, radius, 0, 0, 0, 0], *rng.uniform(-1.0, 1.0, (5, 6))]:
        data.qpos[:] = q + [0.0, radius, 0, 0, 0, 0]
        mujoco.mj_forward(model, data)
        pin.forwardKinematics(flight, fdata, q)
        for name in ("foot", "shank", "thigh", "trunk"):
            joint = flight.frames[flight.getFrameId(name)].parentJoint
            inertia = flight.inertias[joint]
            ours = fdata.oMi[joint].act(inertia.lever)
            theirs = data.body(name).xipos - [0.0, 0.0, radius]
            np.testing.assert_allclose(theirs, ours, atol=1e-12)
            assert model.body(name).mass[0] == pytest.approx(inertia.mass, rel=1e-12)
        com = pin.centerOfMass(flight, fdata, q)
        np.testing.assert_allclose(data.subtree_com[0] - [0, 0, radius], com, atol=1e-12)


def test_the_mujoco_body_falls_at_g_in_the_air(body):
    """Lifted 1 m, no torque: MuJoCo's COM accelerates at -g (its own dynamics, checked)."""
    models, model, qpos, _ = body
    data = mujoco.MjData(model)
    data.qpos[:] = qpos + [0.0, 1.0, 0, 0, 0, 0]
    mujoco.mj_forward(model, data)
    z0 = data.subtree_com[0][2]
    steps = 100
    for _ in range(steps):
        mujoco.mj_step(model, data)
    t = steps * model.opt.timestep
    assert data.ncon == 0
    # z0 - g t^2 / 2, to the Euler integrator's one-step error (g t dt)
    expected = z0 - 9.81 * t**2 / 2
    assert abs(data.subtree_com[0][2] - expected) <= 9.81 * t * model.opt.timestep
    np.testing.assert_allclose(data.subtree_com[0][:2], [0.0, 0.0], atol=1e-9)  # straight down


def test_the_bench_entry_times_it_in_the_same_run(body):
    from benchmarks.jumper_bench.mujoco_peer import mujoco_jump

    models = body[0]
    entry = mujoco_jump(models, 0.2, 1)
    assert entry["available"] and entry["steps"] == 200
    assert entry["realtime_factor"] == pytest.approx(0.2 / (entry["step_us"] * 200 * 1e-6))
    assert abs(entry["final_z_F"] - body[3]) < 2e-3  # it stood on its toe
