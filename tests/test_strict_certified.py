"""Strict priorities give the lexicographic optimum, certified against an independent reference.

The reference (below) is written from Pinocchio's terms alone (CRBA/RNEA, the frame and COM
Jacobians) and numpy/scipy's least squares: each level's optimum over the points that keep the
levels above at their optima, with every rank decided on the stacked rows *before* any
projection (``scipy.linalg.null_space`` of the stacked matrix), and the minimum-norm point where
directions are free. It shares no code with ``wbc.hqp`` or the C++ levels.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import wbc

from .reference import as_backend

MODELS = wbc.jumper.load_models()
FLIGHT = MODELS.flight
JOINTS = ("ankle", "knee", "hip")
RCOND = 1e-9


def backends_available():
    return ["python", "compiled"] if wbc.compiled_available() else ["python"]


def physics_rows(q, v, moment: bool):
    """``E x = e`` over ``x = (q̈, f)``: the base rows of the dynamics and the toe's rows."""
    model, data = FLIGHT, FLIGHT.createData()
    nv = model.nv
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    h = pin.rnea(model, data, q, v, np.zeros(nv))
    fid = model.getFrameId("foot")
    pin.forwardKinematics(model, data, q, v, np.zeros(nv))
    pin.updateFramePlacements(model, data)
    J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
    drift = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED).linear
    force_rows = [0, 2, 4] if moment else [0, 2]  # f_x, f_z (world), m_y
    Jf = J[force_rows]
    nf = len(force_rows)
    base = [0, 1, 2]  # the planar base (x_F, z_F, alpha): unactuated
    E = np.zeros((3 + 2, nv + nf))
    e = np.zeros(3 + 2)
    E[:3, :nv] = M[base]
    E[:3, nv:] = -Jf[:, base].T
    e[:3] = -h[base]
    E[3:, :nv] = J[[0, 2]]
    e[3:] = -drift[[0, 2]]
    return E, e, nf


def task_rows(spec, q, v, nx):
    """One task's rows ``A x = b`` from Pinocchio: a COM axis or a joint's acceleration."""
    kind, arg, target = spec
    model, data = FLIGHT, FLIGHT.createData()
    nv = model.nv
    A = np.zeros((1, nx))
    if kind == "com":
        axis = "xyz".index(arg)
        Jc = pin.jacobianCenterOfMass(model, data, q)
        pin.centerOfMass(model, data, q, v, np.zeros(nv))
        A[0, :nv] = Jc[axis]
        return A, np.array([target - data.acom[0][axis]])
    j = model.joints[model.getJointId(arg)].idx_v
    A[0, j] = 1.0
    return A, np.array([target])


def reference(E, e, levels):
    """The lexicographic optimum's level residuals and its minimum-norm point."""
    fixed_A, fixed_b = E, e
    x = None
    residuals = []
    for A, b in levels:
        N = scipy.linalg.null_space(fixed_A, rcond=RCOND)
        x0 = scipy.linalg.lstsq(fixed_A, fixed_b, cond=RCOND)[0]
        if N.shape[1]:
            AN = A @ N
            scale = RCOND * max(np.linalg.norm(A), 1e-300)
            U, s, Vt = np.linalg.svd(AN, full_matrices=False)
            keep = s > scale
            z = Vt[keep].T @ ((U[:, keep].T @ (b - A @ x0)) / s[keep])
            x = x0 + N @ z
        else:
            x = x0
        residuals.append(float(np.linalg.norm(A @ x - b)))
        fixed_A = np.vstack([fixed_A, A])
        fixed_b = np.concatenate([fixed_b, A @ x])  # the level held at its optimum
    return residuals, x


def build_task(spec):
    kind, arg, target = spec
    if kind == "com":
        return wbc.ComTask(arg, float(target))
    return wbc.PostureTask({arg: 0.0}, kp=0.0, kd=0.0, name=f"posture_{arg}")


def pinocchio_residual(spec, q, v, qdd):
    """A task's residual recomputed from the returned q̈ by Pinocchio's forward pass."""
    kind, arg, target = spec
    data = FLIGHT.createData()
    if kind == "com":
        pin.centerOfMass(FLIGHT, data, q, v, qdd)
        return abs(data.acom[0]["xyz".index(arg)] - target)
    return abs(qdd[FLIGHT.joints[FLIGHT.getJointId(arg)].idx_v] - target)


def stance_state(draw_q, draw_v):
    q_s = np.asarray(draw_q, dtype=float)
    v_s = np.asarray(draw_v, dtype=float)
    return wbc.jumper.stance_to_flight(MODELS, q_s, v_s)


def solve_case(backend, moment, q_f, v_f, specs_by_level):
    entries = []
    for p, specs in enumerate(specs_by_level, start=1):
        for i, spec in enumerate(specs):
            task = build_task(spec)
            task.name = f"l{p}_{i}_{spec[0]}_{spec[1]}"
            entries.append(wbc.TaskEntry(task, priority=p))
    qp = as_backend(
        wbc.ContactQPController(FLIGHT, [wbc.PointContact("foot", "toe", moment=moment)], entries),
        backend,
    )
    return qp.solve(q_f, v_f)


@pytest.mark.parametrize("backend", backends_available())
def test_readme_strict_example_gives_the_com_acceleration_asked_first(backend):
    """COM z asked +2 at priority 1 and -2 at priority 2: +2 by Pinocchio, |q̈| bounded."""
    q, v = np.array([0.45, 0.5, -2.0, 1.4]), np.zeros(4)
    q_f, v_f = wbc.jumper.stance_to_flight(MODELS, q, v)
    up, down = wbc.ComTask("z", 2.0), wbc.ComTask("z", -2.0)
    up.name, down.name = "up", "down"
    qp = as_backend(
        wbc.ContactQPController(
            FLIGHT,
            [wbc.PointContact("foot", "toe", moment=True)],
            [wbc.TaskEntry(up, priority=1), wbc.TaskEntry(down, priority=2)],
        ),
        backend,
    )
    res = qp.solve(q_f, v_f)
    data = FLIGHT.createData()
    pin.centerOfMass(FLIGHT, data, q_f, v_f, res.qdd)
    assert data.acom[0][2] == pytest.approx(2.0, abs=1e-9)
    assert np.abs(res.qdd).max() < 100.0  # the minimum-norm answer: 6.3 rad/s^2 at most
    assert res.residuals["up"] == pytest.approx(abs(data.acom[0][2] - 2.0), abs=1e-9)
    assert res.residuals["down"] == pytest.approx(abs(data.acom[0][2] + 2.0), abs=1e-9)
    assert [lv.met for lv in res.levels] == [True, False]
    assert res.levels[1].residual == pytest.approx(4.0, abs=1e-9)
    E, e, _ = physics_rows(q_f, v_f, True)
    levels = [task_rows(("com", "z", 2.0), q_f, v_f, E.shape[1])]
    levels.append(task_rows(("com", "z", -2.0), q_f, v_f, E.shape[1]))
    ref_res, ref_x = reference(E, e, levels)
    np.testing.assert_allclose(res.x, ref_x, rtol=0, atol=1e-8)


task_spec = st.one_of(
    st.tuples(st.just("com"), st.sampled_from("xz"), st.floats(-6.0, 6.0)),
    st.tuples(st.just("posture"), st.sampled_from(JOINTS), st.just(0.0)),
)
level_specs = st.lists(st.lists(task_spec, min_size=1, max_size=3), min_size=2, max_size=4)


@settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(
    q=st.tuples(
        st.floats(0.3, 0.6), st.floats(0.3, 0.7), st.floats(-2.2, -1.6), st.floats(1.0, 1.6)
    ),
    v=st.tuples(*(st.floats(-1.0, 1.0) for _ in range(4))),
    moment=st.booleans(),
    specs=level_specs,
)
def test_strict_levels_are_the_lexicographic_optimum(q, v, moment, specs):
    """Random stacks, 2-4 levels, duplicated and conflicting rows, no regularization.

    Each level's residual equals the reference's (1e-8), the returned answer is the reference's
    minimum-norm point, and each task's residual reported equals the one Pinocchio recomputes
    from the returned q̈: on both backends, ideal and physical toe.
    """
    q_f, v_f = stance_state(q, [0.0, *v[1:]] if not moment else v)
    E, e, _ = physics_rows(q_f, v_f, moment)
    levels = []
    for lv in specs:
        rows = [task_rows(spec, q_f, v_f, E.shape[1]) for spec in lv]
        levels.append((np.vstack([A for A, _ in rows]), np.concatenate([b for _, b in rows])))
    ref_res, ref_x = reference(E, e, levels)
    for backend in backends_available():
        res = solve_case(backend, moment, q_f, v_f, specs)
        assert np.all(np.isfinite(res.x)), backend
        scale = max(1.0, float(np.abs(ref_x).max()))
        np.testing.assert_allclose(res.x, ref_x, rtol=0, atol=1e-7 * scale, err_msg=backend)
        for lv, r in zip(res.levels, ref_res, strict=True):
            assert lv.residual == pytest.approx(r, abs=1e-8 * scale), backend
            assert lv.met == (r <= 1e-7), backend
        for p, lv_specs in enumerate(specs, start=1):
            for i, spec in enumerate(lv_specs):
                name = f"l{p}_{i}_{spec[0]}_{spec[1]}"
                reported = float(np.linalg.norm(res.residuals[name]))
                assert reported == pytest.approx(
                    pinocchio_residual(spec, q_f, v_f, res.qdd), abs=1e-8 * scale
                ), (backend, name)
