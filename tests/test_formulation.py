"""The formulation (layout, in-place assembly), the solver wrapper, limits, backend choice."""

import warnings

import numpy as np
import pytest
import qpsolvers

import wbc
from wbc.formulation import StackLayout

from .conftest import random_stance_state
from .reference import as_backend, on_reference
from .reference.assembly import StackAssembly
from .reference.solver import ProxQPSolver
from .test_controllers import stack


def mixed_entries():
    posture = wbc.PostureTask({"ankle": 0.1, "knee": -1.0, "hip": 0.6}, 16.0, 8.0)
    return [
        wbc.TaskEntry(wbc.ComTask("z", 3.0), hard=False, weight=2.0),
        wbc.ComTask("x", 0.1, kp=4.0),
        wbc.TaskEntry(posture, hard=False, weight=0.5),
        wbc.TaskEntry(wbc.ZmpTask(0.02), hard=False, weight=1.0),
        wbc.ZmpTask(0.0, name="zmp_hard"),
    ], [wbc.CouplingTask.eq15(-1.2)]


def test_layout_orders_rows_and_names_them_in_the_users_order():
    tasks, reg = mixed_entries()
    entries = [t if isinstance(t, wbc.TaskEntry) else wbc.TaskEntry(t) for t in tasks]
    layout = StackLayout(entries, reg, 1e-2)
    names = [item.task.name for item in layout.items]
    # hard first, then soft whose matrix varies, then soft whose matrix is constant
    assert names == ["com_x", "zmp_hard", "com_z", "zmp_x", "posture", "coupling_eq15"]
    assert (layout.n_eq, layout.n_var, layout.n_rows, layout.n_in) == (2, 4, 8, 0)
    assert list(layout.ranges) == ["com_z", "com_x", "posture", "zmp_x", "zmp_hard"] + [
        "coupling_eq15"
    ]
    assert layout.ranges["posture"] == (4, 7) and layout.ranges["coupling_eq15"] == (7, 8)
    assert [i.weight for i in layout.items] == [1.0, 1.0, 2.0, 1.0, 0.5, 1e-2]


def test_in_place_assembly_equals_build_qp(models, rng):
    """The assembly's buffers hold build_qp's problem at every tick (H and g to rounding)."""
    tasks, reg = mixed_entries()
    entries = [t if isinstance(t, wbc.TaskEntry) else wbc.TaskEntry(t) for t in tasks]
    layout = StackLayout(entries, reg, 1e-2)
    state = wbc.RobotState(models.stance)
    asm = None
    for _ in range(20):
        state.update(*random_stance_state(rng))
        asm = asm or StackAssembly(layout, state, damping=1e-3)
        asm.assemble(state)
        ref = wbc.build_qp(state, entries, reg, 1e-2, damping=1e-3)
        np.testing.assert_allclose(asm.problem.H, ref.H, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(asm.problem.g, ref.g, rtol=1e-13, atol=1e-13)
        # the reference's rows (tests/reference/rows.py) against the engine's (build_qp's
        # tasks): two computations now, equal to rounding
        np.testing.assert_allclose(asm.problem.A, ref.A[[0, 1]], rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(asm.problem.b, ref.b[[0, 1]], rtol=1e-13, atol=1e-13)


def test_solver_settings_are_validated_and_typed():
    s = wbc.SolverSettings()
    assert (s.eps_abs, s.max_iter, s.rho, s.mu_eq) == (1e-11, 1000, 1e-9, 1e-8)
    assert s.eps_rel == 0.0  # the task stack: eps_abs alone; the contact QP's is EPS_REL
    bad = ({"eps_abs": 0.0}, {"rho": -1.0}, {"mu_eq": float("nan")}, {"max_iter": -1})
    for kwargs in (*bad, {"eps_rel": -1e-12}, {"eps_rel": float("inf")}):
        with pytest.raises(wbc.InvalidInput, match=next(iter(kwargs))):
            wbc.SolverSettings(**kwargs)
    assert wbc.SolveStatus.LEAST_SQUARES == "least_squares"
    assert str(wbc.SolveStatus.SOLVED) == "solved"


@pytest.mark.parametrize("backend", ["python", "compiled"])
def test_result_status_is_typed(models, rng, backend):
    if backend == "compiled" and not wbc.compiled_available():
        pytest.skip(f"compiled backend not built: {wbc.compiled_import_error()}")
    tasks, reg = stack(17, 5.0)
    qp = as_backend(wbc.QPController(models.stance, tasks, reg), backend)
    res = qp.solve(*random_stance_state(rng))
    assert res.status is wbc.SolveStatus.SOLVED


def test_solver_answers_an_equality_qp_exactly(rng):
    """The wrapper on a random strictly convex equality QP: its KKT solution, warm or not."""
    n, k = 5, 2
    solver = ProxQPSolver(n, k)
    for _ in range(5):
        M = rng.normal(size=(n, n))
        problem = wbc.QPProblem(
            M @ M.T + np.eye(n), rng.normal(size=n), rng.normal(size=(k, n)), rng.normal(size=k)
        )
        status = solver.solve(problem)
        kkt = np.block([[problem.H, problem.A.T], [problem.A, np.zeros((k, k))]])
        ref = np.linalg.solve(kkt, np.concatenate((-problem.g, problem.b)))[:n]
        assert status is wbc.SolveStatus.SOLVED and solver.solver_status == "PROXQP_SOLVED"
        np.testing.assert_allclose(solver.x, ref, atol=1e-9)


def test_joint_acceleration_limit_against_an_independent_qp(models, rng):
    """A binding limit: the QP's answer equals quadprog's on the same H, g, A, b, bounds."""
    bounds = {"knee": (-2.0, 2.0), "hip": (-np.inf, 1.0)}
    limit = wbc.JointAccelerationLimit(bounds)
    tasks = [wbc.ComTask("x"), wbc.TaskEntry(wbc.ComTask("z", 12.0), hard=False)]
    reg = [wbc.CouplingTask.eq15(-1.2)]
    qp = on_reference(wbc.QPController(models.stance, tasks, reg, limits=[limit], damping=1e-3))
    free = on_reference(wbc.QPController(models.stance, tasks, reg, damping=1e-3))
    active = 0
    for _ in range(30):
        q, v = random_stance_state(rng)
        res = qp.solve(q, v)
        p = qp.problem
        ref = qpsolvers.solve_qp(
            p.H,
            p.g,
            A=p.A,
            b=p.b,
            lb=np.array([-np.inf, -np.inf, -2.0, -np.inf]),
            ub=np.array([np.inf, np.inf, 2.0, 1.0]),
            solver="quadprog",
        )
        np.testing.assert_allclose(res.qdd, ref, atol=1e-6 * max(1.0, np.abs(ref).max()))
        state = wbc.RobotState(models.stance).update(q, v)
        assert limit.violation(state, res.qdd) <= 1e-8
        unlimited = free.solve(q, v).qdd
        active += limit.violation(state, unlimited) > 1e-6
    assert active >= 5  # the limit binds in a good share of the states: the test tests it


def test_limit_rows_and_errors(models):
    limit = wbc.JointAccelerationLimit({"ankle": (-1.0, 1.0)})
    rows = limit.rows(wbc.RobotState(models.stance))
    np.testing.assert_array_equal(rows.C, [[0.0, 1.0, 0.0, 0.0]])
    with pytest.raises(wbc.InvalidInput, match="lower <= upper"):
        wbc.JointAccelerationLimit({"ankle": (1.0, -1.0)})
    with pytest.raises(wbc.InvalidInput, match="limits"):
        wbc.QPController(models.stance, [wbc.ComTask("z")], limits=[object()])
    with pytest.raises(wbc.UnknownJoint):
        wbc.QPController(
            models.stance,
            [wbc.ComTask("z")],
            limits=[wbc.JointAccelerationLimit({"elbow": (0.0, 1.0)})],
        ).solve(np.zeros(4), np.zeros(4))


def test_a_user_task_and_a_varying_limit_run_in_the_engine_without_a_warning(models, rng):
    """No fallback, no warning: a subclass of a built-in task and a limit whose rows vary run
    inside the engine's stack; the reference (tests/reference) gives the same answer."""

    class Custom(wbc.ComTask):
        pass

    class Varying(wbc.JointAccelerationLimit):
        constant = False  # e.g. a bound that depends on the state

    def make():
        limit = Varying({"knee": (-1.0, 1.0)})
        tasks = [wbc.ComTask("x"), wbc.TaskEntry(Custom("z", 9.0, name="custom_z"), hard=False)]
        return wbc.QPController(models.stance, tasks, damping=1e-3, limits=[limit])

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        engine, ref = make(), on_reference(make())
    for _ in range(10):
        q, v = random_stance_state(rng)
        a, b = engine.solve(q, v), ref.solve(q, v)
        assert engine._backend._stack.on_update is not None  # the Python state, for their rows
        np.testing.assert_allclose(a.qdd, b.qdd, rtol=0, atol=1e-9 * max(1, abs(b.qdd).max()))
        assert a.qdd[2] <= 1.0 + 1e-9  # the knee's bound


def test_build_qp_takes_its_rows_from_one_engine_call_and_lets_go_of_them(models, rng):
    """build_qp's rows come from one engine stack per list of tasks (one Pinocchio update), equal
    to the tasks' own rows; the stack goes when the tasks go (no cache that grows per run)."""
    import gc

    from wbc.backends import rows as engine

    tasks, reg = mixed_entries()
    entries = [t if isinstance(t, wbc.TaskEntry) else wbc.TaskEntry(t) for t in tasks]
    state = wbc.RobotState(models.stance).update(*random_stance_state(rng))
    grouped = engine.engine_rows_of([e.task for e in entries], state)
    assert grouped is not None
    for entry, (A, b) in zip(entries, grouped, strict=True):
        A1, b1 = entry.task.rows(state)
        np.testing.assert_array_equal(A, A1)
        np.testing.assert_array_equal(b, b1)
    before = len(engine._GROUPS)
    del entries, grouped, tasks, A, b, entry
    gc.collect()
    assert len(engine._GROUPS) < before


def test_the_first_stages_tuned_attempt_bounds_proxsuites_outer_iterations_only():
    """ProxSuite's ``max_iter`` counts outer iterations, each of up to 1500 inner ones: the
    tuned attempt stops after FIRST_STAGE_ITERATIONS of them (its retry answers), never later
    than the user's own limit; the other fields are the settings'."""
    import dataclasses

    from wbc.backends.contact_base import FIRST_STAGE_ITERATIONS, first_stage_settings

    settings = wbc.SolverSettings(eps_abs=1e-9, mu_in=1e-3)
    bounded = first_stage_settings(settings)
    assert bounded.max_iter == FIRST_STAGE_ITERATIONS < settings.max_iter
    assert dataclasses.replace(bounded, max_iter=settings.max_iter) == settings
    assert first_stage_settings(wbc.SolverSettings(max_iter=3)).max_iter == 3
