"""COM and ZMP tasks against finite differences taken with pin.integrate."""

import numpy as np
import pinocchio as pin
import pytest

import wbc
from wbc.robots import load_example_robot

from .conftest import random_stance_state
from .reference import as_backend

EPS = 1e-6


def curve(model, q, v, a, t):
    """State at time t on q(t) = q ⊕ (t v + t²/2 a), v(t) = v + t a (exact to second order)."""
    return pin.integrate(model, q, t * v + 0.5 * t * t * a), v + t * a


def com_and_momentum(model, data, q, v):
    pin.computeCentroidalMomentum(model, data, q, v)
    c = data.com[0].copy()
    m = pin.computeTotalMass(model)
    cdot = data.hg.linear / m
    # angular momentum about the world origin: L_G + c × m ċ
    L_o = data.hg.angular + np.cross(c, m * cdot)
    return c, cdot, L_o


def check_com_task(model, q, v, rng):
    state = wbc.RobotState(model).update(q, v)
    data = model.createData()
    # Jacobian: column by column, c(q ⊕ ε e_i)
    J_fd = np.zeros((3, model.nv))
    for i in range(model.nv):
        e = np.zeros(model.nv)
        e[i] = EPS
        cp = pin.centerOfMass(model, data, pin.integrate(model, q, e))
        cm = pin.centerOfMass(model, data, pin.integrate(model, q, -e))
        J_fd[:, i] = (cp - cm) / (2 * EPS)
    np.testing.assert_allclose(state.com_jacobian, J_fd, atol=1e-7)
    # drift: c̈ along the curve with q̈ = 0 is J̇ q̇
    zero = np.zeros(model.nv)
    vel = []
    for t in (EPS, -EPS):
        qt, vt = curve(model, q, v, zero, t)
        vel.append(com_and_momentum(model, data, qt, vt)[1])
    np.testing.assert_allclose(state.com_drift, (vel[0] - vel[1]) / (2 * EPS), atol=1e-6)
    # the task's rows give the COM acceleration for any q̈
    a = rng.normal(size=model.nv)
    for axis, i in (("x", 0), ("z", 2)):
        A, b = wbc.ComTask(axis, acceleration=0.0).rows(state)
        vel = []
        for t in (EPS, -EPS):
            qt, vt = curve(model, q, v, a, t)
            vel.append(com_and_momentum(model, data, qt, vt)[1][i])
        np.testing.assert_allclose((A @ a - b)[0], (vel[0] - vel[1]) / (2 * EPS), atol=1e-5)


def check_zmp_task(model, q, v, rng, axis="x"):
    """(N - pD)/(mg) from the task equals the same built from FD of COM and momentum."""
    state = wbc.RobotState(model).update(q, v)
    data = model.createData()
    m = state.mass
    g = state.gravity
    a = rng.normal(size=model.nv)
    p = rng.uniform(-0.3, 0.3)
    task = wbc.ZmpTask(point=p, axis=axis)
    A, b = task.rows(state)
    got = (A @ a - b)[0] * m * g
    plus = com_and_momentum(model, data, *curve(model, q, v, a, EPS))
    minus = com_and_momentum(model, data, *curve(model, q, v, a, -EPS))
    c = pin.centerOfMass(model, data, q)
    cdd = (plus[1] - minus[1]) / (2 * EPS)
    Ldot = (plus[2] - minus[2]) / (2 * EPS)
    if axis == "x":
        # N = m g c_x - L̇_O,y ;  D = m (c̈_z + g)
        expected = m * g * c[0] - Ldot[1] - p * m * (cdd[2] + g)
    else:
        expected = m * g * c[1] + Ldot[0] - p * m * (cdd[2] + g)
    np.testing.assert_allclose(got, expected, atol=1e-5 * max(1.0, abs(expected)))


def test_com_task_fd_jumper(models, rng):
    for _ in range(100):
        q, v = random_stance_state(rng)
        check_com_task(models.stance, q, v, rng)


def test_zmp_task_fd_jumper(models, rng):
    for _ in range(100):
        q, v = random_stance_state(rng)
        check_zmp_task(models.stance, q, v, rng)


def test_tasks_fd_jumper_flight(models, rng):
    for _ in range(30):
        q, v = random_stance_state(rng)
        qf = np.concatenate((rng.normal(size=2), q))
        vf = np.concatenate((rng.normal(size=2), v))
        check_com_task(models.flight, qf, vf, rng)
        check_zmp_task(models.flight, qf, vf, rng)


@pytest.mark.parametrize("name", ["solo12", "talos"])
def test_tasks_fd_example_robot_free_flyer(name, rng):
    model = load_example_robot(name)
    assert model.joints[1].shortname() == "JointModelFreeFlyer"
    for _ in range(10):
        q = pin.randomConfiguration(
            model,
            -np.ones(model.nq) * 0 + model.lowerPositionLimit.clip(-3, 3),
            model.upperPositionLimit.clip(-3, 3),
        )
        q[:3] = rng.normal(size=3)
        q[3:7] = pin.Quaternion(pin.exp3(rng.normal(size=3))).coeffs()
        v = rng.normal(scale=0.5, size=model.nv)
        check_com_task(model, q, v, rng)
        check_zmp_task(model, q, v, rng, "x")
        check_zmp_task(model, q, v, rng, "y")


def test_coupling_rows(models):
    state = wbc.RobotState(models.stance)
    A, b = wbc.CouplingTask.eq9(-1.5, 0.8).rows(state)
    np.testing.assert_array_equal(A, [[0, 1.5, 1, 0], [0, -0.8, 0, 1]])
    np.testing.assert_array_equal(b, [0, 0])
    A, _ = wbc.CouplingTask.eq15(2.0).rows(state)
    np.testing.assert_array_equal(A, [[0, -2.0, 1, 0]])


def test_posture_rows(models, rng):
    q, v = random_stance_state(rng)
    state = wbc.RobotState(models.stance).update(q, v)
    task = wbc.PostureTask({"knee": -1.0, "hip": 0.5}, kp=100.0, kd=20.0)
    A, b = task.rows(state)
    np.testing.assert_array_equal(A, [[0, 0, 1, 0], [0, 0, 0, 1]])
    np.testing.assert_allclose(b, 100.0 * (np.array([-1.0, 0.5]) - q[2:]) - 20.0 * v[2:])


def test_com_task_feedback(models, rng):
    q, v = random_stance_state(rng)
    state = wbc.RobotState(models.stance).update(q, v)
    task = wbc.ComTask("x", acceleration=0.5, position=0.1, velocity=0.2, kp=50.0, kd=10.0)
    expected = 0.5 + 50.0 * (0.1 - state.com[0]) + 10.0 * (0.2 - state.com_velocity[0])
    assert task.desired_acceleration(state) == pytest.approx(expected)
    A, b = task.rows(state)
    assert b[0] == pytest.approx(expected - state.com_drift[0])


BACKENDS = ["python"] + (["compiled"] if wbc.compiled_available() else [])


@pytest.mark.parametrize("backend", BACKENDS)
def test_posture_reference_read_by_joint_name(models, rng, backend):
    """Reordering the reference dict (a key removed and re-inserted) changes nothing; a new
    value is used at the next solve; another set of joints is refused."""
    ref = {"ankle": 0.1, "knee": -1.0, "hip": 0.6}

    def controller():
        posture = wbc.PostureTask(dict(ref), 16.0, 8.0)
        return posture, as_backend(
            wbc.QPController(models.stance, [wbc.ComTask("z", 2.0)], [posture]), backend
        )

    posture, qp = controller()
    q, v = random_stance_state(rng)
    before = qp.solve(q, v).qdd.copy()
    knee = posture.reference.pop("knee")
    posture.reference["knee"] = knee  # now ankle, hip, knee
    assert list(posture.reference) != list(posture.joints)
    np.testing.assert_array_equal(qp.solve(q, v).qdd, before)
    posture.reference["ankle"] = 0.4
    ref["ankle"] = 0.4
    _, fresh = controller()
    np.testing.assert_allclose(qp.solve(q, v).qdd, fresh.solve(q, v).qdd, atol=1e-12)
    posture.reference["toe"] = 0.0
    with pytest.raises(wbc.InvalidInput, match="joints"):
        qp.solve(q, v)


def test_built_in_rows_come_from_the_engine_and_equal_the_reference(models, rng):
    """ComTask, ZmpTask and PostureTask rows at a Python state are the engine's (one formula,
    wbc/backends/rows.py); the Python reference (tests/reference/rows.py) agrees to 1e-12."""
    from wbc.backends import rows as engine

    from .reference.rows import reference_rows

    tasks = [
        wbc.ComTask("x", 0.3, position=0.05, velocity=-0.1, kp=9.0, kd=3.0),
        wbc.ComTask("z", -1.0),
        wbc.ZmpTask(point=0.02, ground_height=0.01),
        wbc.PostureTask({"knee": -0.7, "hip": 0.4}, kp=16.0, kd=8.0),
    ]
    state = wbc.RobotState(models.stance)
    for _ in range(20):
        state.update(*random_stance_state(rng))
        for task in tasks:
            A, b = task.rows(state)
            A_ref, b_ref = reference_rows(task, state)
            np.testing.assert_allclose(A, A_ref, rtol=0, atol=1e-12 * max(1, abs(A_ref).max()))
            np.testing.assert_allclose(b, b_ref, rtol=0, atol=1e-12 * max(1, abs(b_ref).max()))
    assert all(task in engine._STACKS for task in tasks)  # computed by the engine's stacks
    com_x = tasks[0]
    expected = 0.3 + 9.0 * (0.05 - state.com[0]) + 3.0 * (-0.1 - state.com_velocity[0])
    assert com_x.desired_acceleration(state) == pytest.approx(expected, abs=1e-12)


def test_barrier_limits_use_the_engines_formula_and_equal_the_reference(models, rng):
    """JointRangeLimit's and CoordinateBarrier's rows are the engine's barrier
    (wbc._core.joint_range_bounds, the contact stack's); the numpy reference agrees, to 1e-12,
    and so does the contact stack's own row at the same state."""
    from .reference.rows import reference_limit_rows

    ranges = wbc.JointRangeLimit(
        {"ankle": (-0.8, 0.7), "knee": (-2.3, 0.0), "hip": (-0.5, 2.0)}, rate=40.0
    )
    heel = wbc.CoordinateBarrier(2, 0.0, 40.0, "heel_up")
    contact = [wbc.PointContact("foot", "toe", moment=True)]
    ctrl = wbc.ContactQPController(
        models.flight, contact, [wbc.ComTask("z")], limits=[ranges], damping=1e-3
    )
    state = wbc.ContactState(models.flight, contact)
    for _ in range(20):
        q, v = wbc.jumper.stance_to_flight(models, *random_stance_state(rng, speed=3.0))
        state.update(q, v)
        for limit in (ranges, heel):
            _, lo, up = limit.rows(state)
            _, lo_ref, up_ref = reference_limit_rows(limit, state)
            np.testing.assert_allclose(lo, lo_ref, rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(up, up_ref, rtol=1e-12, atol=1e-12)
        ctrl.solve(q, v)
        problem = ctrl.problem
        np.testing.assert_array_equal(problem.l, ranges.rows(state).l)  # one formula, bit for bit
        np.testing.assert_array_equal(problem.u, ranges.rows(state).u)
