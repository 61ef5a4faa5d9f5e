"""Closed forms (Eq. 11, 14, 17) against their equations and against the ProxSuite QP."""

import numpy as np
import pytest

import wbc

from .conftest import random_stance_state
from .reference import on_reference

C1, C2, CC = -1.4, 0.9, -1.3


def stack(equation, zdd):
    """Tasks (hard) and coupling of each paper controller, for the QP."""
    cx = wbc.ComTask("x", acceleration=0.0)
    cz = wbc.ComTask("z", acceleration=zdd)
    zmp = wbc.ZmpTask(point=0.0)
    if equation == 11:
        return [cx, cz], [wbc.CouplingTask.eq9(C1, C2)]
    if equation == 14:
        return [cz, zmp], [wbc.CouplingTask.eq9(C1, C2)]
    return [cx, cz, zmp], [wbc.CouplingTask.eq15(CC)]


def closed_form(equation, state, zdd):
    if equation == 11:
        return wbc.paper.com_control(state, C1, C2, 0.0, zdd)
    if equation == 14:
        return wbc.paper.zmp_control(state, C1, C2, zdd, 0.0)
    return wbc.paper.com_zmp_control(state, CC, 0.0, zdd, 0.0)


@pytest.mark.parametrize("equation", [11, 14, 17])
def test_closed_form_satisfies_its_equations(models, rng, equation):
    state = wbc.RobotState(models.stance)
    zmp = wbc.ZmpTask(0.0)
    n = 0
    while n < 100:
        q, v = random_stance_state(rng)
        zdd = rng.uniform(-5, 15)
        state.update(q, v)
        try:
            res = closed_form(equation, state, zdd)
        except wbc.SingularTaskMatrix:
            continue
        n += 1
        a = res.qdd
        scale = max(1.0, np.abs(a).max())
        xdd = state.com_jacobian[0] @ a + state.com_drift[0]
        zdd_got = state.com_jacobian[2] @ a + state.com_drift[2]
        assert abs(zdd_got - zdd) <= 1e-9 * scale
        if equation in (11, 17):
            assert abs(xdd) <= 1e-9 * scale
        if equation in (14, 17):
            assert abs(zmp.residual(state, a)[0]) <= 1e-9 * scale
        if equation == 17:
            assert abs(a[2] - CC * a[1]) <= 1e-9 * scale
        else:
            assert abs(a[2] - C1 * a[1]) <= 1e-9 * scale
            assert abs(a[3] - C2 * a[1]) <= 1e-9 * scale


@pytest.mark.parametrize("equation", [11, 14, 17])
def test_qp_returns_closed_form(models, rng, equation):
    """The design card's central test: hard tasks + coupling regularization = closed form."""
    state = wbc.RobotState(models.stance)
    tasks, reg = stack(equation, 0.0)
    qp = wbc.QPController(models.stance, tasks, reg)
    n = 0
    worst = 0.0
    while n < 120:
        q, v = random_stance_state(rng)
        zdd = rng.uniform(-5, 15)
        tasks[1 if equation != 14 else 0].set_reference(zdd)
        state.update(q, v)
        try:
            cf = closed_form(equation, state, zdd)
        except wbc.SingularTaskMatrix:
            continue
        if cf.condition_number > 1e4:
            continue
        n += 1
        res = qp.solve(q, v)
        assert res.status == "solved"
        worst = max(worst, np.abs(res.qdd - cf.qdd).max())
    assert worst <= 1e-8, worst


def test_toe_torque_properties(models, rng):
    model = models.stance
    data = model.createData()
    state = wbc.RobotState(model)
    toe_com, xdd_zmp = [], []
    for _ in range(100):
        q, v = random_stance_state(rng)
        state.update(q, v)
        try:
            r11 = wbc.paper.com_control(state, C1, C2, 0.0, 5.0)
            r14 = wbc.paper.zmp_control(state, C1, C2, 5.0, 0.0)
            r17 = wbc.paper.com_zmp_control(state, CC, 0.0, 5.0, 0.0)
        except wbc.SingularTaskMatrix:
            continue
        tau17 = wbc.paper.stance_torques(model, data, q, v, r17.qdd)
        tau14 = wbc.paper.stance_torques(model, data, q, v, r14.qdd)
        tau11 = wbc.paper.stance_torques(model, data, q, v, r11.qdd)
        scale = max(1.0, np.abs(r17.qdd).max())
        assert abs(tau17[0]) <= 1e-8 * scale  # COM and ZMP: no toe torque
        assert abs(tau14[0]) <= 1e-8 * max(1.0, np.abs(r14.qdd).max())  # ZMP only
        assert abs(state.com_jacobian[0] @ r11.qdd + state.com_drift[0]) <= 1e-9 * max(
            1, np.abs(r11.qdd).max()
        )
        toe_com.append(abs(tau11[0]))
        xdd_zmp.append(abs(state.com_jacobian[0] @ r14.qdd + state.com_drift[0]))
    # COM only needs a toe torque; ZMP only moves the COM sideways (in general)
    assert np.median(toe_com) > 1.0
    assert np.median(xdd_zmp) > 1e-2


def straight_leg_state(models):
    """All segments vertical above the toe, COM exactly above F: every closed form singular."""
    state = wbc.RobotState(models.stance)

    def com_x(alpha):
        return state.update(np.array([alpha, -alpha, 0.0, 0.0]), np.zeros(4)).com[0]

    lo, hi = 0.8, 1.3
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if com_x(lo) * com_x(mid) <= 0:
            hi = mid
        else:
            lo = mid
    return np.array([mid, -mid, 0.0, 0.0]), np.zeros(4)


@pytest.mark.parametrize("equation", [11, 14, 17])
def test_singular_state(models, equation):
    q, v = straight_leg_state(models)
    state = wbc.RobotState(models.stance).update(q, v)
    with pytest.raises(wbc.SingularTaskMatrix) as info:
        closed_form(equation, state, 5.0)
    assert info.value.condition_number > wbc.paper.CONDITION_THRESHOLD
    tasks, reg = stack(equation, 5.0)
    res = wbc.QPController(models.stance, tasks, reg).solve(q, v)
    assert np.all(np.isfinite(res.qdd))
    assert res.status == "least_squares"
    # the COM cannot accelerate upwards with a straight vertical leg: the z residual is the
    # whole demand, and the answer is the least-squares one (no other task is violated)
    assert res.residuals["com_z"] == pytest.approx(5.0, abs=1e-6)
    for name, value in res.residuals.items():
        if name != "com_z":
            assert value <= 1e-6, (name, value)


def test_qp_soft_tasks_weighted_least_squares(models, rng):
    """Soft tasks: the QP's answer is the weighted least-squares solution (normal equations)."""
    q, v = random_stance_state(rng)
    cx = wbc.ComTask("x", 0.3)
    cz = wbc.ComTask("z", 4.0)
    posture = wbc.PostureTask({"toe": 0.3, "ankle": 0.0, "knee": -1.0, "hip": 0.5}, 10.0, 5.0)
    qp = wbc.QPController(
        models.stance,
        [wbc.TaskEntry(cx, hard=False, weight=10.0), wbc.TaskEntry(cz, hard=False, weight=5.0)],
        [posture],
        regularization_weight=0.1,
    )
    res = qp.solve(q, v)
    state = wbc.RobotState(models.stance).update(q, v)
    rows = [(cx.rows(state), 10.0), (cz.rows(state), 5.0), (posture.rows(state), 0.1)]
    H = sum(w * A.T @ A for (A, _), w in rows)
    g = sum(w * A.T @ b for (A, b), w in rows)
    np.testing.assert_allclose(res.qdd, np.linalg.solve(H, g), atol=1e-8)


def test_qp_reuses_its_solver(models, rng):
    tasks, reg = stack(17, 5.0)
    qp = on_reference(wbc.QPController(models.stance, tasks, reg))
    q, v = random_stance_state(rng)
    qp.solve(q, v)
    first = qp._backend.solver._qp
    for _ in range(5):
        q, v = random_stance_state(rng)
        qp.solve(q, v)
    assert qp._backend.solver._qp is first


def test_qp_settings_are_read_only(models):
    # both backends build their ProxSuite objects and the Hessian's constant part from these
    # once: changing one afterwards would silently apply to part of the solve only
    qp = wbc.QPController(models.stance, [wbc.ComTask("z")], damping=1e-3, eps_abs=1e-10)
    assert (qp.eps_abs, qp.damping, qp.max_iter, qp.regularization_weight) == (
        1e-10,
        1e-3,
        1000,
        1e-2,
    )
    for name in ("eps_abs", "damping", "max_iter", "regularization_weight"):
        with pytest.raises(AttributeError):
            setattr(qp, name, 1.0)
