"""Model error: a plant scaled from the URDF under the nominal controller, and noisy sensors."""

import json

import numpy as np
import pinocchio as pin
import pytest

import sim
import wbc
from sim.model_error import Measured, SensorNoise
from sim.parameters import MODEL_ERROR_KEYS
from sim.simulator import Simulator, initial_crouch
from wbc.robot import BodyScales

Q = np.array([0.12, 0.35, -1.6, 1.1])
V = np.array([0.4, -1.0, 2.0, -0.5])


def dynamics(models, q=Q, v=V):
    data = models.stance.createData()
    M = pin.crba(models.stance, data, q).copy()
    M = np.triu(M) + np.triu(M, 1).T
    g = pin.computeGeneralizedGravity(models.stance, data, q).copy()
    return M, g


def test_uniform_mass_scale_scales_inertia_and_gravity():
    nominal = wbc.jumper.load_models()
    heavy = wbc.jumper.load_models(scales=BodyScales(mass=(1.3,) * 4))
    M0, g0 = dynamics(nominal)
    M1, g1 = dynamics(heavy)
    np.testing.assert_allclose(M1, 1.3 * M0, rtol=1e-13)
    np.testing.assert_allclose(g1, 1.3 * g0, rtol=1e-13)
    assert heavy.mass == pytest.approx(1.3 * nominal.mass, rel=1e-14)


def test_uniform_length_scale_is_a_geometric_similarity():
    # every length x l, masses kept: M(q) scales by l^2 and the gravity torques by l
    nominal = wbc.jumper.load_models()
    tall = wbc.jumper.load_models(scales=BodyScales(length=(1.1,) * 4))
    M0, g0 = dynamics(nominal)
    M1, g1 = dynamics(tall)
    np.testing.assert_allclose(M1, 1.1**2 * M0, rtol=1e-13)
    np.testing.assert_allclose(g1, 1.1 * g0, rtol=1e-13)
    for models, scale in ((nominal, 1.0), (tall, 1.1)):
        data = models.flight.createData()
        pin.framesForwardKinematics(models.flight, data, np.r_[0.0, 0.0, Q])
        heel = data.oMf[models.flight.getFrameId("heel")].translation
        np.testing.assert_allclose(
            heel, scale * np.array([-0.195 * np.cos(Q[0]), 0, 0.195 * np.sin(Q[0])]), atol=1e-15
        )


def test_one_segment_scaled_against_the_urdf_numbers():
    nominal = wbc.jumper.load_models()
    scales = BodyScales(mass=(1, 1, 1, 1.05), length=(1, 1, 1.05, 1), inertia=(1, 2.0, 1, 1))
    plant = wbc.jumper.load_models(scales=scales)
    assert plant.mass == pytest.approx(nominal.mass + 0.05 * 55.77, rel=1e-14)
    trunk = plant.stance.inertias[4]
    assert trunk.mass == pytest.approx(1.05 * 55.77)
    assert trunk.inertia[1, 1] == pytest.approx(1.05 * 3.90)
    assert plant.stance.inertias[2].inertia[1, 1] == pytest.approx(2 * 0.136)
    hip = plant.stance.jointPlacements[4].translation
    np.testing.assert_allclose(hip, [0, 0, 1.05 * 0.485058], atol=1e-15)
    thigh = plant.stance.inertias[3]
    np.testing.assert_allclose(thigh.lever, [0, 0, 1.05 * 0.275028], atol=1e-15)
    assert thigh.inertia[1, 1] == pytest.approx(1.05**2 * 0.418)
    # the touchdown's stance models keep the plant's scales
    assert plant.with_toe_at(0.3).mass == plant.mass
    assert wbc.jumper.load_models(scales=BodyScales()) is nominal  # all 1: the URDF's own models


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(mass=(1, 1, 1)), "mass scales"),
        (dict(length=(1, 1, 1, 0.0)), "length scales"),
        (dict(inertia=(1, 1, 1, float("nan"))), "inertia scale"),
        (dict(mass=3.0), "mass scales"),
    ],
)
def test_bad_scales_are_named(kwargs, name):
    with pytest.raises(wbc.InvalidInput, match=name):
        BodyScales(**kwargs)


def test_plant_parameters_by_flat_name():
    p = sim.JumpParameters(plant_mass_trunk=1.05, plant_length_foot=0.9, noise_q=1e-3)
    assert p.plant.mass == (1.0, 1.0, 1.0, 1.05)
    assert p.plant_length_foot == 0.9 and p.plant.length[0] == 0.9
    assert p.model_error and not sim.JumpParameters().model_error
    assert p.replace(plant_mass_shank=1.1).plant.mass == (1.0, 1.1, 1.0, 1.05)
    with pytest.raises(sim.InvalidParameter, match="plant_mass_thigh"):
        sim.JumpParameters(plant_mass_thigh=0.0)
    with pytest.raises(sim.InvalidParameter, match="noise_seed"):
        sim.JumpParameters(noise_seed=-1)
    with pytest.raises(sim.InvalidParameter, match="noise_v"):
        sim.JumpParameters(noise_v=float("inf"))


def test_paper_summary_has_no_model_error_keys_and_a_perturbed_one_has_all():
    plain = sim.simulate().summary["parameters"]
    assert not set(MODEL_ERROR_KEYS) & set(plain)
    perturbed = sim.simulate(plant_mass_trunk=1.02).summary["parameters"]
    assert set(MODEL_ERROR_KEYS) <= set(perturbed)
    assert perturbed["plant_mass_trunk"] == 1.02
    json.dumps(perturbed)


@pytest.mark.parametrize(
    "contact, limits", [("ideal", False), ("physical", False), ("physical", True)]
)
def test_the_plant_moves_under_the_nominal_controllers_torques(contact, limits):
    """Row 0: the controller's torques are the nominal run's (it has the nominal model and reads
    the same state); the acceleration is the plant's ABA under them, and the ground force the
    plant's momentum rate (an independent computation from the COM acceleration)."""
    nominal = sim.simulate(contact=contact, limits=limits, t_max=0.1)
    plant = sim.simulate(contact=contact, limits=limits, t_max=0.1, plant_mass_trunk=1.05)
    cols = nominal.columns
    at = {name: cols.index(name) for name in cols}
    taus = [at[f"tau_{j}"] for j in ("alpha", "beta", "gamma", "delta")]
    row0, row1 = nominal.rows[0], plant.rows[0]
    np.testing.assert_array_equal([row0[i] for i in taus], [row1[i] for i in taus])
    models = wbc.jumper.load_models(scales=BodyScales(mass=(1, 1, 1, 1.05)))
    q = np.array([row1[at[f"q_{j}"]] for j in ("alpha", "beta", "gamma", "delta")])
    tau = np.array([row1[i] for i in taus])
    a = pin.aba(models.stance, models.stance.createData(), q, np.zeros(4), tau)
    recorded = np.array([row1[at[f"a_{j}"]] for j in ("alpha", "beta", "gamma", "delta")])
    np.testing.assert_allclose(recorded, a, rtol=1e-12, atol=1e-9)
    data = models.stance.createData()
    pin.centerOfMass(models.stance, data, q, np.zeros(4), a)
    fz = models.mass * (data.acom[0][2] + wbc.robot.GRAVITY)
    fx = models.mass * data.acom[0][0]
    assert row1[at["grf_z"]] == pytest.approx(fz, rel=1e-9)
    assert row1[at["grf_x"]] == pytest.approx(fx, abs=1e-7 * fz)
    # the nominal run's own acceleration is not the plant's: the model error is in the loop
    assert abs(row0[at["a_beta"]] - row1[at["a_beta"]]) > 1e-3


def test_a_heavier_trunk_starts_off_the_toe_and_jumps_lower():
    """The crouch is solved on the nominal model: the plant's COM starts off the toe by what the
    plant's own COM says, and the nominal torques lift 5 % more trunk less high."""
    nominal = sim.simulate(t_max=0.6).summary
    heavy = sim.simulate(t_max=0.6, plant_mass_trunk=1.05).summary
    assert heavy["jump_height"] < nominal["jump_height"] - 0.01
    plant = wbc.jumper.load_models(scales=BodyScales(mass=(1, 1, 1, 1.05)))
    q0 = initial_crouch(wbc.jumper.load_models(), sim.JumpParameters().crouch)
    offset = abs(pin.centerOfMass(plant.stance, plant.stance.createData(), q0)[0])
    assert offset > 5e-4
    assert heavy["pushoff_max_abs_com_x"] >= offset
    assert nominal["pushoff_max_abs_com_x"] < 0.2 * offset


def test_the_plant_start_is_the_nominal_crouch():
    p = sim.JumpParameters(plant_length_thigh=1.05)
    simulator = Simulator(params=p)
    np.testing.assert_array_equal(simulator.q0, initial_crouch(wbc.jumper.load_models(), p.crouch))
    assert simulator.plant is not None and simulator.plant.scales.length[2] == 1.05
    assert Simulator().plant is None


def test_noise_is_seeded_per_step_and_the_same_within_it():
    noise = SensorNoise(1e-3, 1e-2, seed=7, dt=1e-3)
    dq, dv = noise(0.005)
    again = SensorNoise(1e-3, 1e-2, seed=7, dt=1e-3)
    for t in (0.005, 0.0050000001, 0.0059):  # inside step 5: its noise
        np.testing.assert_array_equal(again(t)[0], dq)
    draw = np.random.default_rng((7, 5)).standard_normal(8)
    np.testing.assert_array_equal(dq, 1e-3 * draw[:4])
    np.testing.assert_array_equal(dv, 1e-2 * draw[4:])
    assert not np.array_equal(noise(0.006)[0], dq)
    t = 0.0
    for _ in range(1000):  # a tick's time summed in floats is its own step
        t += 1e-3
    assert noise.step_index(t) == 1000


def test_measured_controller_reads_the_noisy_angles():
    seen = []

    def controller(q, v, t):
        seen.append((q.copy(), v.copy()))
        return q, v

    noise = SensorNoise(1e-2, 1e-1, seed=1, dt=1e-3)
    measured = Measured(controller, noise)
    q = np.arange(6.0)
    measured(q, np.zeros(6), 0.0)
    dq, dv = noise(0.0)
    np.testing.assert_array_equal(seen[0][0][:2], q[:2])  # the toe position: no joint sensor
    np.testing.assert_array_equal(seen[0][0][2:], q[2:] + dq)
    np.testing.assert_array_equal(seen[0][1][2:], dv)
    np.testing.assert_array_equal(q, np.arange(6.0))  # the state itself untouched
    assert measured.last is None


def test_noisy_runs_repeat_and_differ_by_seed():
    a = sim.simulate(noise_q=2e-3, noise_v=2e-2, noise_seed=1, t_max=0.5)
    b = sim.simulate(noise_q=2e-3, noise_v=2e-2, noise_seed=1, t_max=0.5)
    c = sim.simulate(noise_q=2e-3, noise_v=2e-2, noise_seed=2, t_max=0.5)
    assert a.rows == b.rows
    assert a.rows != c.rows
    clean = sim.simulate(t_max=0.5)
    assert a.rows[0][0] == clean.rows[0][0]
    assert a.summary["jump_height"] != clean.summary["jump_height"]
