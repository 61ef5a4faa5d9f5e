"""Eq. 18 torques against ABA, the three ZMP computations, the stance/flight state maps."""

import numpy as np
import pinocchio as pin

import wbc

from .conftest import random_stance_state
from .reference.dynamics import flight_accelerations


def test_three_zmp_agree(models, rng):
    model = models.stance
    data = model.createData()
    for _ in range(200):
        q, v = random_stance_state(rng)
        a = rng.normal(scale=3.0, size=4)
        grf, _ = wbc.paper.ground_reaction(model, data, q, v, a)
        if grf[1] < 50.0:  # the ZMP is defined with a supporting normal force
            continue
        z1 = wbc.paper.zmp_from_segments(model, data, q, v, a)
        z2 = wbc.paper.zmp_from_centroidal(model, data, q, v, a)
        z3 = wbc.paper.zmp_from_toe_torque(model, data, q, v, a)
        assert abs(z1 - z2) <= 1e-9 and abs(z1 - z3) <= 1e-9, (z1, z2, z3)


def test_three_zmp_agree_with_toe_offset(rng):
    models = wbc.jumper.load_models(toe_x=0.37)
    model = models.stance
    data = model.createData()
    q, v = random_stance_state(rng)
    a = rng.normal(size=4)
    z = [
        f(model, data, q, v, a)
        for f in (
            wbc.paper.zmp_from_segments,
            wbc.paper.zmp_from_centroidal,
            wbc.paper.zmp_from_toe_torque,
        )
    ]
    assert max(z) - min(z) <= 1e-9


def test_zmp_at_rest_is_com_x(models, rng):
    model = models.stance
    data = model.createData()
    zero = np.zeros(4)
    for _ in range(50):
        q, _ = random_stance_state(rng)
        c = pin.centerOfMass(model, data, q)
        for f in (
            wbc.paper.zmp_from_segments,
            wbc.paper.zmp_from_centroidal,
            wbc.paper.zmp_from_toe_torque,
        ):
            assert abs(f(model, data, q, zero, zero) - c[0]) <= 1e-9


def test_grf_is_total_momentum_rate(models, rng):
    model = models.stance
    data = model.createData()
    for _ in range(50):
        q, v = random_stance_state(rng)
        a = rng.normal(size=4)
        grf, tau_alpha = wbc.paper.ground_reaction(model, data, q, v, a)
        pin.computeCentroidalMomentumTimeVariation(model, data, q, v, a)
        np.testing.assert_allclose(
            grf, [data.dhg.linear[0], data.dhg.linear[2] + 82.25 * 9.81], atol=1e-8
        )
        assert tau_alpha == pin.rnea(model, data, q, v, a)[0]


def test_eq18_then_aba_stance(models, rng):
    model = models.stance
    data = model.createData()
    for _ in range(100):
        q, v = random_stance_state(rng)
        a = rng.normal(scale=5.0, size=4)
        tau = wbc.paper.stance_torques(model, data, q, v, a)
        np.testing.assert_allclose(pin.aba(model, data, q, v, tau), a, atol=1e-9)


def test_flight_torques_then_aba(models, rng):
    model = models.flight
    data = model.createData()
    for _ in range(100):
        qs, vs = random_stance_state(rng)
        q = np.concatenate((rng.normal(size=2), qs))
        v = np.concatenate((rng.normal(size=2), vs))
        joint_qdd = rng.normal(scale=5.0, size=3)
        qdd, tau_j = flight_accelerations(model, data, q, v, joint_qdd)
        np.testing.assert_array_equal(qdd[3:], joint_qdd)
        a = pin.aba(model, data, q, v, np.concatenate((np.zeros(3), tau_j)))
        np.testing.assert_allclose(a, qdd, atol=1e-9)
        # no external force but gravity: the COM falls at g, angular momentum about it is kept
        pin.computeCentroidalMomentumTimeVariation(model, data, q, v, qdd)
        np.testing.assert_allclose(data.dhg.linear, [0, 0, -models.mass * 9.81], atol=1e-8)
        np.testing.assert_allclose(data.dhg.angular, 0.0, atol=1e-8)


def test_stance_flight_maps_keep_body_velocities(models, rng):
    ds = models.stance.createData()
    df = models.flight.createData()
    for _ in range(20):
        q, v = random_stance_state(rng)
        qf, vf = wbc.jumper.stance_to_flight(models, q, v)
        pin.forwardKinematics(models.stance, ds, q, v)
        pin.forwardKinematics(models.flight, df, qf, vf)
        for name in ("foot", "shank", "thigh", "trunk", "heel"):
            fs = models.stance.getFrameId(name)
            ff = models.flight.getFrameId(name)
            pin.updateFramePlacements(models.stance, ds)
            pin.updateFramePlacements(models.flight, df)
            assert np.allclose(ds.oMf[fs].homogeneous, df.oMf[ff].homogeneous, atol=1e-12)
            vs = pin.getFrameVelocity(models.stance, ds, fs, pin.LOCAL_WORLD_ALIGNED)
            vfl = pin.getFrameVelocity(models.flight, df, ff, pin.LOCAL_WORLD_ALIGNED)
            np.testing.assert_allclose(vs.vector, vfl.vector, atol=1e-12)
        back_models, qb, vb = wbc.jumper.flight_to_stance(models, qf, vf)
        np.testing.assert_array_equal(qb, q)
        np.testing.assert_array_equal(vb, v)
        assert back_models.toe_x == models.toe_x


def test_toe_point_and_heel(models):
    model = models.stance
    data = model.createData()
    q = np.array([0.0, 0.0, 0.0, 0.0])
    pin.framesForwardKinematics(model, data, q)
    np.testing.assert_allclose(data.oMf[models.toe_frame_stance].translation, 0.0, atol=1e-15)
    heel = data.oMf[model.getFrameId("heel")].translation
    assert heel[0] < -0.15 and abs(heel[2]) < 1e-12
    # a positive toe angle lifts the heel
    pin.framesForwardKinematics(model, data, np.array([0.3, 0, 0, 0]))
    assert data.oMf[model.getFrameId("heel")].translation[2] > 0.05
