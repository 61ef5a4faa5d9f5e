"""The engine (wbc._core) against the Python references (tests/reference): same dynamics, QP,
integrator, and a user's task or limit run inside the engine.

Skipped where the extension is not built, except under CI (``CI`` set), where that fails.
"""

import os

import numpy as np
import pinocchio as pin
import pytest

import wbc
from sim.integrator import RK4
from sim.simulator import JumpParameters, initial_crouch, simulate
from sim.toe.controllers import FlightController, LandingController, PushOffController
from wbc import _compiled

from .conftest import random_stance_state
from .reference import as_backend, on_reference, use_reference
from .reference.integrator import ReferenceRK4
from .test_controllers import stack, straight_leg_state

REASON = f"compiled backend wbc._core not built: {wbc.compiled_import_error()}"
# skipped without the extension locally; under CI they run, and fail, without it
pytestmark = pytest.mark.skipif(
    not wbc.compiled_available() and not os.environ.get("CI"), reason=REASON
)


def test_compiled_backend_is_built():
    assert wbc.compiled_available(), REASON + " (CI is set: the compiled backend is required)"


def close(a, b, tol):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape
    scale = max(1.0, float(np.abs(b).max(initial=0.0)))
    err = float(np.abs(a - b).max(initial=0.0))
    assert err <= tol * scale, (err, scale)


# -- dynamics --------------------------------------------------------------------------------
@pytest.mark.parametrize("which", ["stance", "flight"])
def test_dynamics_equal_python_bindings(models, rng, which):
    model = getattr(models, which)
    dyn = _compiled._core.Dynamics(_compiled.export_model(model))
    assert dyn.nq == model.nq and dyn.nv == model.nv
    assert dyn.idx_q == [model.joints[i].idx_q for i in range(1, model.njoints)]
    assert dyn.idx_v == [model.joints[i].idx_v for i in range(1, model.njoints)]
    assert dyn.mass == pytest.approx(pin.computeTotalMass(model), abs=1e-14)
    data = model.createData()
    for _ in range(30):
        q = rng.uniform(-2.0, 2.0, model.nq)
        v = rng.normal(scale=2.0, size=model.nv)
        a = rng.normal(scale=5.0, size=model.nv)
        tau = rng.normal(scale=20.0, size=model.nv)
        terms = dyn.terms(q, v)
        pin.computeAllTerms(model, data, q, v)
        close(terms["M"], data.M, 1e-12)  # both triangles
        close(terms["M"], terms["M"].T, 0.0)
        close(terms["nle"], data.nle, 1e-12)
        close(terms["com"], data.com[0], 1e-12)
        close(terms["vcom"], data.vcom[0], 1e-12)
        close(terms["Jcom"], data.Jcom, 1e-12)
        close(terms["Ag"], data.Ag, 1e-12)
        close(terms["dAg_v"], data.dAg @ v, 1e-12)
        close(terms["hg"], data.hg.vector, 1e-12)
        state = wbc.RobotState(model).update(q, v)
        close(terms["drift"], state.centroidal_drift, 1e-12)
        close(dyn.crba(q), pin.crba(model, model.createData(), q), 1e-12)
        close(dyn.aba(q, v, tau), pin.aba(model, model.createData(), q, v, tau), 1e-12)
        close(dyn.rnea(q, v, a), pin.rnea(model, model.createData(), q, v, a), 1e-12)


def test_unsupported_joint_is_named():
    # a spherical joint (the URDF parser makes none; the free-flyer is supported since issue
    # 24: tests/test_any_model.py): refused by name, by the controllers and the integrator
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "base")
    model.appendBodyToJoint(joint, pin.Inertia.Random(), pin.SE3.Identity())
    with pytest.raises(wbc.UnsupportedJoint) as info:
        _compiled.export_model(model)
    assert info.value.joint == "base" and "Spherical" in str(info.value)
    with pytest.raises(wbc.UnsupportedJoint, match="base"):
        wbc.QPController(model, [wbc.ComTask("z")], damping=1e-3)
    with pytest.raises(wbc.CompiledBackendError, match="nq 4 != nv 3"):
        _compiled.integrator(model)


def test_a_subclass_of_a_built_in_task_runs_its_own_rows(models, rng):
    # a subclass may change rows(): the engine takes its rows, not the built-in kind's
    class Doubled(wbc.ComTask):
        def rows(self, state):
            A, b = super().rows(state)
            return wbc.TaskRows(2.0 * A, 2.0 * b)

    q, v = random_stance_state(rng)
    own = wbc.QPController(models.stance, [Doubled("z", 1.5)], damping=1e-3).solve(q, v)
    ref = on_reference(wbc.QPController(models.stance, [Doubled("z", 1.5)], damping=1e-3))
    close(own.qdd, ref.solve(q, v).qdd, 1e-9)
    assert own.residuals["com_z"] == pytest.approx(0.0, abs=1e-9)


# -- the QP --------------------------------------------------------------------------------------
def pair(model, make):
    """The same stack (``make()`` -> tasks, kwargs) on both backends, tasks not shared."""
    tasks_p, kw_p = make()
    tasks_c, kw_c = make()
    py = on_reference(wbc.QPController(model, tasks_p, **kw_p))
    cc = wbc.QPController(model, tasks_c, **kw_c)
    return py, cc


def agree(a, b, tol=1e-9):
    close(b.qdd, a.qdd, tol)
    close(b.tau, a.tau, tol)
    assert b.status == a.status
    assert abs(b.iterations - a.iterations) <= 1, (a.iterations, b.iterations)
    assert set(b.residuals) == set(a.residuals)
    for name in a.residuals:
        assert b.residuals[name] == pytest.approx(a.residuals[name], abs=1e-8)
    assert b.toe_torque == pytest.approx(a.toe_torque, abs=1e-7)


@pytest.mark.parametrize("equation", [11, 14, 17])
def test_qp_push_off_stacks_agree(models, rng, equation):
    def make():
        tasks, reg = stack(equation, 0.0)
        return tasks, {"regularization": reg}

    py, cc = pair(models.stance, make)
    for _ in range(150):
        q, v = random_stance_state(rng)
        zdd = rng.uniform(-5, 15)
        for qp in (py, cc):
            qp.entries[1 if equation != 14 else 0].task.set_reference(zdd)
        agree(py.solve(q, v), cc.solve(q, v))
    close(cc.problem.H, py.problem.H, 1e-12)
    close(cc.problem.g, py.problem.g, 1e-12)
    close(cc.problem.A, py.problem.A, 1e-12)
    close(cc.problem.b, py.problem.b, 1e-12)


def test_qp_soft_posture_damping_and_set_reference(models, rng):
    def make():
        cx = wbc.ComTask("x", 0.3, position=0.1, velocity=0.0, kp=20.0, kd=3.0)
        cz = wbc.ComTask("z", 4.0)
        zmp = wbc.ZmpTask(0.02, ground_height=0.01)
        posture = wbc.PostureTask({"hip": 0.5, "ankle": 0.0, "knee": -1.0}, 10.0, 5.0)
        entries = [
            wbc.TaskEntry(cx, hard=False, weight=10.0),
            wbc.TaskEntry(cz, hard=True),
            wbc.TaskEntry(zmp, hard=False, weight=3.0),
            wbc.TaskEntry(wbc.CouplingTask.eq15(-1.2), hard=False, weight=0.5),
        ]
        return entries, {"regularization": [posture], "damping": 1e-4}

    py, cc = pair(models.stance, make)
    for k in range(120):
        q, v = random_stance_state(rng)
        if k % 3 == 0:  # references and gains changed between solves, on both
            acc, pos, point = rng.uniform(-2, 2, 3)
            for qp in (py, cc):
                qp.entries[0].task.set_reference(acc, pos, 0.1 * acc)
                qp.entries[0].task.kp = 5.0 + k
                qp.entries[2].task.set_point(0.1 * point)
                qp.regularization[0].reference["knee"] = -1.0 + 0.01 * k
                qp.regularization[0].kd = 1.0 + 0.1 * k
        agree(py.solve(q, v), cc.solve(q, v))


def test_qp_soft_only(models, rng):
    def make():
        return [
            wbc.TaskEntry(wbc.ComTask("x", 0.3), hard=False, weight=10.0),
            wbc.TaskEntry(wbc.ComTask("z", 4.0), hard=False, weight=5.0),
        ], {
            "regularization": [wbc.PostureTask({"toe": 0.3, "ankle": 0.0, "knee": -1.0}, 9, 2)],
            "regularization_weight": 0.1,
        }

    py, cc = pair(models.stance, make)
    for _ in range(50):
        q, v = random_stance_state(rng)
        agree(py.solve(q, v), cc.solve(q, v))


def test_qp_3d_robot_y_axes_agree(rng):
    """ur5 (RZ and RY joints, 3-D): COM x, y, z, ZMP x and y, posture, both backends."""
    from wbc.robots import load_example_robot

    model = load_example_robot("ur5")
    dyn = _compiled._core.Dynamics(_compiled.export_model(model))
    data = model.createData()
    names = [model.names[i] for i in range(1, model.njoints)]

    def make():
        return [
            wbc.ComTask("x", 0.1, kp=4.0, kd=1.0),
            wbc.ComTask("y", -0.2, position=0.1, kp=9.0),
            wbc.TaskEntry(wbc.ComTask("z", 0.3), hard=False, weight=2.0),
            wbc.TaskEntry(wbc.ZmpTask(0.05, axis="y", ground_height=-0.1), hard=False, weight=1.0),
            wbc.TaskEntry(wbc.ZmpTask(-0.02, axis="x"), hard=False, weight=0.5),
        ], {
            "regularization": [wbc.PostureTask(dict.fromkeys(names, 0.2), 16.0, 8.0)],
            "damping": 1e-3,
        }

    py, cc = pair(model, make)
    for _ in range(60):
        q = rng.uniform(-2.0, 2.0, model.nq)
        v = rng.normal(scale=0.5, size=model.nv)
        agree(py.solve(q, v), cc.solve(q, v))
        terms = dyn.terms(q, v)
        pin.computeAllTerms(model, data, q, v)
        close(terms["M"], data.M, 1e-12)
        close(terms["Ag"], data.Ag, 1e-12)
        close(terms["dAg_v"], data.dAg @ v, 1e-12)


@pytest.mark.parametrize("equation", [11, 14, 17])
def test_qp_least_squares_agree(models, rng, equation):
    def make():
        tasks, reg = stack(equation, 5.0)
        return tasks, {"regularization": reg}

    py, cc = pair(models.stance, make)
    q, v = straight_leg_state(models)
    a, b = py.solve(q, v), cc.solve(q, v)
    assert a.status == "least_squares"
    agree(a, b, 1e-8)
    for _ in range(20):  # and back to regular states, then singular again
        q2, v2 = random_stance_state(rng)
        agree(py.solve(q2, v2), cc.solve(q2, v2))
    agree(py.solve(q, v), cc.solve(q, v), 1e-8)


def test_qp_errors_agree(models):
    q, v = straight_leg_state(models)
    bad_inputs = (np.array([np.nan, 0, 0, 0]), np.zeros(3), [0.1, 0.2, 0.3, np.inf], q[:, None])
    for bad in bad_inputs:
        errors = []
        for backend in ("python", "compiled"):
            qp = as_backend(wbc.QPController(models.stance, [wbc.ComTask("z")]), backend)
            with pytest.raises(wbc.InvalidInput) as info:
                qp.solve(bad, v)
            errors.append(str(info.value))
        assert errors[0] == errors[1]
    errors = []
    for backend in ("python", "compiled"):
        qp = as_backend(wbc.QPController(models.stance, [wbc.PostureTask({"elbow": 0.0})]), backend)
        with pytest.raises(wbc.UnknownJoint) as info:
            qp.solve(q, v)
        errors.append(str(info.value))
    assert errors[0] == errors[1]
    # the iteration limit: QPNotConverged from both, with the same status (max_iter=0: no
    # iteration at all, so neither the solve nor the least-squares fallback can converge)
    outcomes = []
    for backend in ("python", "compiled"):
        tasks, reg = stack(17, 5.0)
        qp = as_backend(wbc.QPController(models.stance, tasks, reg, max_iter=0), backend)
        with pytest.raises(wbc.QPNotConverged) as info:
            qp.solve(q, v)
        outcomes.append((type(info.value).__name__, info.value.status))
    assert outcomes[0] == outcomes[1]


def test_solve_state_and_prepare(models, rng):
    def make():
        tasks, reg = stack(17, 3.0)
        return tasks, {"regularization": reg}

    py, cc = pair(models.stance, make)
    state = wbc.RobotState(models.stance)
    for _ in range(20):
        q, v = random_stance_state(rng)
        state.update(q, v)
        agree(py.solve_state(state), cc.solve_state(state))
        com_p, vcom_p, h_p = py.prepare(q, v)
        com_p, vcom_p, h_p = com_p.copy(), vcom_p.copy(), h_p.copy()
        com_c, vcom_c, h_c = cc.prepare(q, v)
        close(com_c, com_p, 1e-12)
        close(vcom_c, vcom_p, 1e-12)
        close(h_c, h_p, 1e-12)
        agree(py.solve_prepared(), cc.solve_prepared())
    with pytest.raises(wbc.InvalidInput):
        cc.solve_state(wbc.RobotState(models.flight))


# -- controllers ----------------------------------------------------------------------------
def _profile(models):
    p = JumpParameters()
    q0 = initial_crouch(models, p.crouch)
    return p, q0, p.profile(pin.centerOfMass(models.stance, models.stance.createData(), q0)[2])


@pytest.mark.parametrize("controller", ["com", "zmp", "com-zmp"])
def test_push_off_controller_agrees_without_python_state(models, rng, controller):
    p, q0, profile = _profile(models)
    ctl = {
        b: PushOffController(models, controller, "qp", profile, p.c1, p.c2, p.C1, 4.0, 1.0)
        for b in ("python", "compiled")
    }
    on_reference(ctl["python"].qp)
    ctl["python"]._compiled = False  # the reference reads the controller's Python state
    before = ctl["compiled"].state.q.copy()
    for _ in range(100):
        q = q0 + rng.normal(scale=0.05, size=4)
        v = rng.normal(scale=0.5, size=4)
        t = rng.uniform(0.0, p.pushoff_duration + 0.05)
        (a1, t1), (a2, t2) = ctl["python"](q, v, t), ctl["compiled"](q, v, t)
        close(a2, a1, 1e-9)
        close(t2, t1, 1e-9)
    np.testing.assert_array_equal(ctl["compiled"].state.q, before)  # not updated


def test_landing_controller_agrees(models, rng):
    p, q0, _ = _profile(models)

    a = LandingController.from_parameters(models, "qp", p, 0.8)
    b = LandingController.from_parameters(models, "qp", p, 0.8)
    on_reference(a.qp)
    a._compiled = False  # the reference reads the controller's Python state
    for _ in range(100):
        q = q0 + rng.normal(scale=0.05, size=4)
        v = rng.normal(scale=0.5, size=4)
        (x1, t1), (x2, t2) = a(q, v, 0.0), b(q, v, 0.0)
        close(x2, x1, 1e-9)
        close(t2, t1, 1e-9)
        assert b.com_x.acceleration == pytest.approx(a.com_x.acceleration, abs=1e-10)


@pytest.mark.parametrize("range_rate", [0.0, 250.0])
def test_flight_controller_agrees(models, rng, monkeypatch, range_rate):
    posture = np.array([0.4, -1.5, 1.2])
    compiled = FlightController(models, posture, 400.0, 40.0, range_rate)
    use_reference(monkeypatch)
    python = FlightController(models, posture, 400.0, 40.0, range_rate)
    free = FlightController(models, posture, 400.0, 40.0)
    clamped = 0
    for _ in range(50):
        q = rng.uniform(-1.0, 1.0, 6)
        v = rng.normal(scale=10.0, size=6)
        (a1, t1), (a2, t2) = python(q, v, 0.0), compiled(q, v, 0.0)
        close(a2, a1, 1e-12)
        close(t2, t1, 1e-12)
        clamped += int(np.any(np.abs(a1[3:] - free(q, v, 0.0)[0][3:]) > 1e-9))
    assert (clamped > 5) == (range_rate > 0)  # the barrier binds at some of these states


def test_the_flight_stops_a_joint_before_its_range_ends(models):
    """The default com-zmp take-off: the ankle leaves at -0.705 rad and -18 rad/s towards its
    stop at -0.873 (before the barrier it reached -1.03 in flight). Integrated through the
    flight, every joint stays in its range and under its velocity limit, every torque within
    its effort, and the ankle's, which stops the light foot, under a tenth of its own."""
    import sim

    result = sim.simulate("com-zmp", "qp", "ideal", t_max=0.6)
    flight = result.phase_mask("flight")
    lower, upper = models.lower_limit, models.upper_limit
    q = np.column_stack([result.column(f"q_{j}") for j in ("beta", "gamma", "delta")])
    v = np.column_stack([result.column(f"v_{j}") for j in ("beta", "gamma", "delta")])
    tau = np.column_stack([result.column(f"tau_{j}") for j in ("beta", "gamma", "delta")])
    assert flight.sum() > 100
    assert q[flight, 0].min() < -0.86  # it does approach the stop
    assert np.all(q[flight] >= lower - 1e-9) and np.all(q[flight] <= upper + 1e-9)
    assert np.all(np.abs(v[flight]) <= 25.0 + 1e-9)  # the URDF's velocity limits
    assert np.all(np.abs(tau[flight]) <= models.effort_limit)
    assert np.all(np.abs(tau[flight, 0]) <= 0.1 * models.effort_limit[0])


# -- integrator -----------------------------------------------------------------------------
@pytest.mark.parametrize("which, substeps", [("stance", 1), ("stance", 4), ("flight", 4)])
def test_integrator_matches_python(models, rng, monkeypatch, which, substeps):
    model = getattr(models, which)
    compiled = RK4(model, substeps)
    python = ReferenceRK4(model, substeps)
    for _ in range(30):
        q = rng.uniform(-1.0, 1.0, model.nq)
        v = rng.normal(size=model.nv)
        tau = rng.normal(scale=10.0, size=model.nv)
        h = rng.uniform(1e-4, 2e-3)
        a = pin.aba(model, model.createData(), q, v, tau)
        for given in (None, a):
            q1, v1 = python.step(q, v, tau, h, given)
            q2, v2 = compiled.step(q, v, tau, h, given)
            close(q2, q1, 1e-12)
            close(v2, v1, 1e-12)
    # a closed loop of 300 steps stays together
    q, v = rng.uniform(-0.5, 0.5, model.nq), np.zeros(model.nv)
    qa, va, qb, vb = q, v, q, v
    for _ in range(300):
        tau = -5.0 * qa - 1.0 * va
        qa, va = python.step(qa, va, tau, 1e-3)
        qb, vb = compiled.step(qb, vb, -5.0 * qb - 1.0 * vb, 1e-3)
    close(qb, qa, 1e-12)
    close(vb, va, 1e-11)


# -- a whole jump --------------------------------------------------------------------------------
def test_whole_jump_same_csv(monkeypatch):
    # the same jump on the engine and on the references (QP, flight controls, integrator)
    compiled = simulate("com-zmp", "qp", "ideal")
    use_reference(monkeypatch)
    python = simulate("com-zmp", "qp", "ideal")
    assert compiled.status == python.status == "landed"
    assert len(compiled.rows) == len(python.rows)
    assert compiled.column("phase").tolist() == python.column("phase").tolist()
    for name in compiled.columns:
        if name == "phase":
            continue
        a, b = compiled.column(name), python.column(name)
        assert np.array_equal(np.isnan(a), np.isnan(b)), name
        ok = ~np.isnan(a)
        assert np.abs(a[ok] - b[ok]).max(initial=0.0) <= 1e-7, name
    assert compiled.summary["jump_height"] == pytest.approx(python.summary["jump_height"], 1e-9)


def test_a_flight_pd_past_the_efforts_is_held_within_them_on_both_backends(monkeypatch, models):
    # a flight PD stiff enough to have made RK4 diverge (before issue 27 the state turned
    # non-finite in flight and the run "fell" there): its torques pass the efforts from the
    # take-off on, so each flight tick is the QP within the efforts and the range barrier, and
    # the run flies, touches down and ends in its landing (the foot rotates over: the gains
    # are absurd), on the engine as on the references
    outcomes = []
    for reference in (False, True):
        if reference:
            use_reference(monkeypatch)
        r = simulate("com-zmp", "closed-form", "ideal", flight_kd=1e5)
        flight = r.phase_mask("flight")
        tau = np.column_stack([r.column(f"tau_{j}") for j in ("beta", "gamma", "delta")])
        assert np.all(np.abs(tau[flight]) <= models.effort_limit * (1 + 1e-9))
        assert r.summary["touchdown_time"] is not None
        outcomes.append((r.status, len(r.rows), r.summary["duration"]))
    assert outcomes[0][:2] == outcomes[1][:2] == ("fallen", outcomes[0][1])
    assert abs(outcomes[0][2] - outcomes[1][2]) < 1e-3


def test_solve_prepared_before_prepare(models):
    # both backends start at the model's neutral state
    answers = []
    for backend in ("python", "compiled"):
        qp = as_backend(
            wbc.QPController(
                models.stance,
                [wbc.ComTask("z", 0.3), wbc.ComTask("x")],
                [wbc.CouplingTask.eq15(1.0)],
            ),
            backend,
        )
        answers.append(qp.solve_prepared().qdd)
    np.testing.assert_allclose(answers[1], answers[0], atol=1e-8)


def test_qp_constant_limits_agree(models, rng):
    """A binding constant limit: the same answer, status and iterations on both backends."""

    def make():
        bounds = {"knee": (-2.0, 2.0), "hip": (-np.inf, 1.0)}
        tasks = [wbc.ComTask("x"), wbc.TaskEntry(wbc.ComTask("z", 12.0), hard=False)]
        return tasks, {
            "regularization": [wbc.CouplingTask.eq15(-1.2)],
            "damping": 1e-3,
            "limits": [wbc.JointAccelerationLimit(bounds)],
        }

    py, cc = pair(models.stance, make)
    for _ in range(30):
        q, v = random_stance_state(rng)
        a, b = py.solve(q, v), cc.solve(q, v)
        agree(a, b, 1e-8)
        assert b.qdd[2] <= 2.0 + 1e-9 and b.qdd[3] <= 1.0 + 1e-9
    np.testing.assert_array_equal(cc.problem.C, py.problem.C)
    np.testing.assert_array_equal(cc.problem.u, py.problem.u)


def test_solver_settings_are_the_python_definition():
    """Every field of wbc.SolverSettings goes to C++ under its name and reads back equal."""
    import dataclasses

    settings = wbc.SolverSettings(eps_abs=1e-9, max_iter=77, rho=1e-7, mu_eq=1e-6, eps_rel=3e-12)
    core = _compiled._core.SolverSettings(**dataclasses.asdict(settings))
    for f in dataclasses.fields(settings):
        assert getattr(core, f.name) == getattr(settings, f.name), f.name


@pytest.mark.parametrize("damping", [1e-6, 1e-4])
def test_small_damping_solves_on_both_backends(models, rng, damping):
    """A Hessian eigenvalue of ~1e-6: ProxSuite's default dual-infeasibility tolerance (1e-4)
    failed two solves in three here ("dual infeasible"); the stack's settings solve them all,
    on both backends, to the optimum: hard row met, gradient orthogonal to its null space."""

    def make():
        tasks = [wbc.ComTask("x"), wbc.TaskEntry(wbc.ComTask("z", 12.0), hard=False)]
        return tasks, {"regularization": [wbc.CouplingTask.eq15(-1.2)], "damping": damping}

    py, cc = pair(models.stance, make)
    for _ in range(60):
        q, v = random_stance_state(rng)
        a, b = py.solve(q, v), cc.solve(q, v)
        agree(a, b, 1e-7)
        p = py.problem
        x = a.qdd
        assert abs(p.A @ x - p.b).max() <= 1e-9 * max(1.0, abs(p.b).max())
        null = np.linalg.svd(p.A)[2][1:].T  # (4, 3): directions the hard row leaves free
        gradient = p.H @ x + p.g
        assert abs(null.T @ gradient).max() <= 1e-8 * max(1.0, abs(p.g).max())


def test_compiled_solution_is_typed(models, rng):
    """The C++ answer is a named structseq whose status is the Python SolveStatus member."""
    tasks, reg = stack(17, 5.0)
    qp = wbc.QPController(models.stance, tasks, reg)
    q, v = random_stance_state(rng)
    backend = qp._backend
    qp.solve(q, v)  # builds the stack
    sol = backend._stack.solve(q, v, backend._params())
    assert isinstance(sol, _compiled._core.Solution)
    assert sol.status is wbc.SolveStatus.SOLVED and sol.solver_status == "PROXQP_SOLVED"
    kept = sol.x.copy(), sol.tau.copy()
    res = qp.solve(*random_stance_state(rng))  # another state: the first answer's arrays stay
    assert not np.allclose(res.qdd, kept[0])
    np.testing.assert_array_equal(sol.x, kept[0])
    np.testing.assert_array_equal(sol.tau, kept[1])
    names = [p.name for p in _compiled._core.parameter_names(_compiled._core.TaskKind.COM)]
    assert names == ["kp", "kd", "acceleration_values", "position_values", "velocity_values"]
    assert all(hasattr(wbc.ComTask("x"), n) for n in names)


def test_parameter_gathering_follows_the_declared_names(monkeypatch):
    """Whatever names and per-row flags the C++ side declares, the flat tuple follows them."""
    from types import SimpleNamespace

    from wbc.backends import compiled

    task = SimpleNamespace(a=1.0, b=2.0, c=3.0, rows=(4.0, 5.0), pose=(6.0, 7.0, 8.0))
    cases = {
        ("rows",): (4.0, 5.0),
        ("a", "rows"): (1.0, 4.0, 5.0),
        ("a", "b", "c", "rows"): (1.0, 2.0, 3.0, 4.0, 5.0),
        ("a", "b"): (1.0, 2.0),
        ("a",): (1.0,),
        ("rows", "a"): (4.0, 5.0, 1.0),
        ("a", "pose"): (1.0, 6.0, 7.0, 8.0),  # a vector of a fixed count (a frame's reference)
        ("a", "rows", "pose"): (1.0, 4.0, 5.0, 6.0, 7.0, 8.0),
    }
    for names, expected in cases.items():
        declared = [
            SimpleNamespace(name=n, per_row=n == "rows", count=3 if n == "pose" else 1)
            for n in names
        ]
        monkeypatch.setattr(compiled._core, "parameter_names", lambda kind, d=declared: d)
        assert tuple(compiled._gather(None, task)(task)) == expected, names
