"""Strict priorities (``wbc.hqp``): each level at its own optimum under the levels above.

The references are written here, independently of ``wbc.hqp``: equality-only hierarchies by the
classical null-space projection (pseudo-inverses, numpy); hierarchies with inequality rows by
the same sequence, each level solved by trying every face (exact), and by quadprog (Goldfarb and
Idnani's dual active-set method) over what the equalities leave free (a QR with pivoting), the
levels above fixed by their rows at the reference's own optimum."""

import itertools

import numpy as np
import pytest
import qpsolvers
import scipy.linalg

import wbc
from wbc.robot import TOE_FRAME

from .reference import as_backend
from .reference.hqp import HierarchicalQP, HierarchyLevel

TOL = 1e-8
REGULARIZATION = 1e-13
"""quadprog needs a positive definite Hessian, and a level is flat along what it leaves free:
this times the level's largest entry on the diagonal (it moves a residual by about as much)."""


def pinv(M, scale):
    """The pseudo-inverse of M, singular values below 1e-9 * scale taken as zero."""
    U, s, Vt = np.linalg.svd(M, full_matrices=False)
    inv = np.divide(1.0, s, out=np.zeros_like(s), where=s > 1e-9 * scale)
    return (Vt.T * inv) @ U.T


def projection_reference(E, e, levels):
    """Equality levels by null-space projection: x += pinv(A P)(b - A x), P -= pinv(A P) A P."""
    n = E.shape[1]
    E_pinv = pinv(E, np.linalg.norm(E, 2))
    x = E_pinv @ e
    P = np.eye(n) - E_pinv @ E
    for A, b, w in levels:
        sw = np.sqrt(w)[:, None]
        AP = (sw * A) @ P
        AP_pinv = pinv(AP, np.linalg.norm(sw * A, 2))
        x = x + AP_pinv @ (sw[:, 0] * (b - A @ x))
        P = P - AP_pinv @ AP
    return x


def null_space_qr(rows, target):
    """A point and an orthonormal null-space basis of ``rows x = target`` (QR with pivoting)."""
    n = rows.shape[1]
    Q, R, _ = scipy.linalg.qr(rows.T, pivoting=True, mode="full")
    diag = np.abs(np.diag(R))
    rank = int(np.sum(diag > 1e-9 * diag[0])) if diag.size and diag[0] > 0 else 0
    x = np.linalg.lstsq(rows, target, rcond=None)[0]
    return x, Q[:, rank:n]


def quadprog_reference(E, e, G, gl, gu, levels):
    """The sequential method with quadprog: each level's QP over what the equalities so far
    leave free (``x = x_p + N z``, N from a QR), then its rows fixed at its optimum."""
    eq_rows, eq_target = [E], [e]
    in_rows, in_lo, in_up = [G], [gl], [gu]
    x = None
    for lv in levels:
        x_p, N = null_space_qr(np.vstack(eq_rows), np.concatenate(eq_target))
        d, p = N.shape[1], 0 if lv.C is None else lv.C.shape[0]
        m = d + p
        P, q = np.zeros((m, m)), np.zeros(m)
        if lv.A is not None:
            W = np.diag(lv.w)
            AN = lv.A @ N
            P[:d, :d] = AN.T @ W @ AN
            q[:d] = AN.T @ W @ (lv.A @ x_p - lv.b)
        rows = [np.hstack([R @ N, np.zeros((R.shape[0], p))]) for R in in_rows]
        lo = [a - R @ x_p for R, a in zip(in_rows, in_lo, strict=True)]
        up = [b - R @ x_p for R, b in zip(in_rows, in_up, strict=True)]
        if p:
            P[d:, d:] = np.diag(lv.c)
            rows.append(np.hstack([lv.C @ N, -np.eye(p)]))
            lo.append(lv.l - lv.C @ x_p)
            up.append(lv.u - lv.C @ x_p)
        C, lo0, up0 = np.vstack(rows), np.concatenate(lo), np.concatenate(up)
        y = np.zeros(0)
        for margin in (1e-10, 1e-8):  # quadprog's rounding: a vertex has no room at all
            lo = lo0 - margin * np.maximum(1.0, np.abs(lo0))
            up = up0 + margin * np.maximum(1.0, np.abs(up0))
            if x is not None:  # the last level's point, as the fixed rows give it back, stays in
                n_fixed = C.shape[0] - p
                y0 = C[:n_fixed, :d] @ (N.T @ (x - x_p))
                lo[:n_fixed] = np.minimum(lo[:n_fixed], y0)
                up[:n_fixed] = np.maximum(up[:n_fixed], y0)
            Gq, hq = np.vstack([C, -C]), np.concatenate([up, -lo])
            finite = np.isfinite(hq)
            if not m:
                break
            Pr = P + REGULARIZATION * max(1.0, np.abs(P).max()) * np.eye(m)
            y = qpsolvers.solve_qp(Pr, q, Gq[finite], hq[finite], solver="quadprog")
            if y is not None:
                break
        assert y is not None
        x, s = x_p + N @ y[:d], y[d:]
        if lv.A is not None:
            eq_rows.append(lv.A)
            eq_target.append(lv.A @ x)
        if p:  # the slacks fixed, with a margin of 1e-10 (quadprog's own rounding)
            in_rows.append(lv.C)
            in_lo.append(lv.l + s - 1e-10 * np.maximum(1.0, np.abs(lv.l)))
            in_up.append(lv.u + s + 1e-10 * np.maximum(1.0, np.abs(lv.u)))
    return x


def face_least_squares(F, f, R, t):
    """min |F w + f| subject to R w = t: a point (minimum norm), or None if R w = t is empty."""
    m = F.shape[1]
    if R.shape[0]:
        w0 = np.linalg.lstsq(R, t, rcond=None)[0]
        if np.abs(R @ w0 - t).max(initial=0.0) > 1e-10 * max(1.0, np.abs(t).max()):
            return None
        N = scipy.linalg.null_space(R, rcond=1e-10)
    else:
        w0, N = np.zeros(m), np.eye(m)
    if not N.shape[1]:
        return w0
    return w0 + N @ np.linalg.lstsq(F @ N, -(F @ w0 + f), rcond=1e-10)[0]


def enumeration_reference(E, e, G, gl, gu, levels):
    """The sequence, each level's optimum found by trying every face: each inequality row
    inactive, at its lower or at its upper bound; the least-squares point of each face, the
    best that keeps every row (exact where a QP solver is only to its tolerance)."""
    eq_rows, eq_target = [E], [e]
    in_rows, in_lo, in_up = [G], [gl], [gu]
    x = None
    for lv in levels:
        x_p, N = null_space_qr(np.vstack(eq_rows), np.concatenate(eq_target))
        d, p = N.shape[1], 0 if lv.C is None else lv.C.shape[0]
        F = np.zeros((0 if lv.A is None else lv.A.shape[0], d + p))
        f = np.zeros(F.shape[0])
        if lv.A is not None:
            sw = np.sqrt(lv.w)
            F[:, :d] = sw[:, None] * (lv.A @ N)
            f = sw * (lv.A @ x_p - lv.b)
        if p:
            F = np.vstack([F, np.hstack([np.zeros((p, d)), np.diag(np.sqrt(lv.c))])])
            f = np.concatenate([f, np.zeros(p)])
        rows = [np.hstack([R @ N, np.zeros((R.shape[0], p))]) for R in in_rows]
        lo = [a - R @ x_p for R, a in zip(in_rows, in_lo, strict=True)]
        up = [b - R @ x_p for R, b in zip(in_rows, in_up, strict=True)]
        if p:
            rows.append(np.hstack([lv.C @ N, -np.eye(p)]))
            lo.append(lv.l - lv.C @ x_p)
            up.append(lv.u - lv.C @ x_p)
        C, lo, up = np.vstack(rows), np.concatenate(lo), np.concatenate(up)
        best, best_obj = None, np.inf
        for sides in itertools.product((0, -1, 1), repeat=C.shape[0]):
            sides = np.array(sides)
            at = sides != 0
            t = np.where(sides < 0, lo, up)[at]
            if not np.all(np.isfinite(t)):
                continue
            w = face_least_squares(F, f, C[at], t)
            if w is None:
                continue
            y = C @ w
            tol = 1e-9 * np.maximum(1.0, np.abs(np.where(np.isfinite(lo), lo, 0.0)))
            tol_u = 1e-9 * np.maximum(1.0, np.abs(np.where(np.isfinite(up), up, 0.0)))
            if np.any(y < lo - tol) or np.any(y > up + tol_u):
                continue
            obj = float(np.sum((F @ w + f) ** 2))
            if obj < best_obj:
                best, best_obj = w, obj
        assert best is not None
        x, s = x_p + N @ best[:d], best[d:]
        if lv.A is not None:
            eq_rows.append(lv.A)
            eq_target.append(lv.A @ x)
        if p:
            in_rows.append(lv.C)
            in_lo.append(lv.l + s - 1e-10 * np.maximum(1.0, np.abs(lv.l)))
            in_up.append(lv.u + s + 1e-10 * np.maximum(1.0, np.abs(lv.u)))
    return x


def level_values(levels, x):
    """Each level's residual |A x - b| and its rows' violation |C x - clip(C x, l, u)|."""
    out = []
    for lv in levels:
        r = 0.0 if lv.A is None else float(np.linalg.norm(lv.A @ x - lv.b))
        v = 0.0
        if lv.C is not None:
            y = lv.C @ x
            v = float(np.linalg.norm(y - np.clip(y, lv.l, lv.u)))
        out.append((r, v))
    return out


def random_rows(rng, k, n, rank=None):
    """k rows of rank ``rank`` (default k), singular values in [0.5, 2]."""
    rank = k if rank is None else rank
    U = np.linalg.qr(rng.standard_normal((k, rank)))[0]
    V = np.linalg.qr(rng.standard_normal((n, rank)))[0]
    return (U * rng.uniform(0.5, 2.0, rank)) @ V.T


def random_hierarchy(rng, n, n_levels, inequalities: bool):
    E = random_rows(rng, rng.integers(1, 3), n)
    x0 = rng.standard_normal(n)
    e = E @ x0
    G = gl = gu = None
    if inequalities:
        G = random_rows(rng, 3, n)
        y0 = G @ x0
        gl = y0 - rng.uniform(0.05, 1.0, 3)
        gu = y0 + rng.uniform(0.05, 1.0, 3)
        gu[rng.integers(0, 3)] = np.inf  # an open side
    levels = []
    for _ in range(n_levels):
        k = int(rng.integers(1, 4))
        rank = int(rng.integers(1, k + 1))  # rank-deficient rows too
        A = random_rows(rng, k, n, rank)
        lv = HierarchyLevel(A, rng.standard_normal(k) * 3.0, rng.uniform(0.5, 2.0, k))
        if inequalities and rng.random() < 0.5:
            C = random_rows(rng, 1, n)
            mid = C @ x0 + rng.standard_normal(1) * 2.0
            lv.C, lv.l, lv.u = C, mid - 0.3, mid + 0.3
            lv.c = rng.uniform(0.5, 2.0, 1)
        levels.append(lv)
    return E, e, G, gl, gu, levels


@pytest.mark.parametrize("seed", range(12))
def test_equality_levels_are_the_null_space_projections(seed):
    """2-4 equality levels (rank-deficient and conflicting rows): every level's residual is the
    projection method's, and so is the answer (the last level leaves nothing free here)."""
    rng = np.random.default_rng(seed)
    n = 6
    E, e, _, _, _, levels = random_hierarchy(rng, n, int(rng.integers(2, 5)), False)
    levels.append(HierarchyLevel(np.eye(n), np.zeros(n), np.full(n, 1e-3)))  # x unique
    sol = HierarchicalQP(n).solve(levels, E, e)
    ref = projection_reference(E, e, [(lv.A, lv.b, lv.w) for lv in levels])
    for (r, _), (r_ref, _), lv in zip(
        level_values(levels, sol.x), level_values(levels, ref), sol.levels, strict=True
    ):
        assert r == pytest.approx(r_ref, abs=TOL * max(1.0, r_ref))
        assert lv.residual == pytest.approx(r, abs=1e-12)
        assert lv.iterations == 0  # no inequality: the SVD alone
    np.testing.assert_allclose(sol.x, ref, atol=1e-8)
    assert np.abs(E @ sol.x - e).max() < 1e-10


@pytest.mark.parametrize("seed", range(16))
def test_inequality_levels_are_each_at_their_optimum(seed):
    """2-4 levels with equality and inequality tasks under equality and inequality constraints:
    each level's residual and violation equal the sequence's whose levels are solved by trying
    every face (exact) to 1e-8, and quadprog's (another QP solver; on these flat levels it is
    only as good as the regularization it needs, 1e-13: checked to 1e-6)."""
    rng = np.random.default_rng(100 + seed)
    n = 6
    E, e, G, gl, gu, levels = random_hierarchy(rng, n, int(rng.integers(2, 5)), True)
    sol = HierarchicalQP(n).solve(levels, E, e, G, gl, gu)
    ours = level_values(levels, sol.x)
    exact = level_values(levels, enumeration_reference(E, e, G, gl, gu, levels))
    other = level_values(levels, quadprog_reference(E, e, G, gl, gu, levels))
    for k, ((r, v), (r_ex, v_ex), (r_qp, v_qp)) in enumerate(zip(ours, exact, other, strict=True)):
        assert r == pytest.approx(r_ex, abs=TOL * max(1.0, r_ex)), f"level {k}"
        assert v == pytest.approx(v_ex, abs=TOL * max(1.0, v_ex)), f"level {k}"
        assert r == pytest.approx(r_qp, abs=1e-6 * max(1.0, r_qp)), f"level {k}"
        assert v == pytest.approx(v_qp, abs=1e-6 * max(1.0, v_qp)), f"level {k}"
    assert np.abs(E @ sol.x - e).max() < 1e-9
    y = G @ sol.x
    assert np.all(y >= gl - 1e-9) and np.all(y <= gu + 1e-9)


def test_a_weighted_stack_tends_to_the_strict_one():
    """Two levels as one weighted level, level 1 weighted R times more: the distance to the
    strict answer falls with R (about as 1/R) and is below 1e-6 at R = 1e8."""
    rng = np.random.default_rng(7)
    n = 4
    E = random_rows(rng, 1, n)
    e = rng.standard_normal(1)
    A1 = random_rows(rng, 2, n)
    A2 = np.vstack([A1[:1], random_rows(rng, 1, n)])  # its first row conflicts with level 1's
    levels = [
        HierarchyLevel(A1, rng.standard_normal(2) * 3.0, np.ones(2)),
        HierarchyLevel(A2, rng.standard_normal(2) * 3.0, np.ones(2)),
    ]  # with E, four independent directions: the strict answer is unique
    hqp = HierarchicalQP(n)
    strict = hqp.solve(levels, E, e).x
    gaps = []
    for ratio in (1e2, 1e4, 1e6, 1e8):
        one = HierarchyLevel(
            np.vstack([lv.A for lv in levels]),
            np.concatenate([lv.b for lv in levels]),
            np.concatenate([levels[0].w * ratio, levels[1].w]),
        )
        weighted = hqp.solve([one], E, e).x
        gaps.append(float(np.abs(weighted - strict).max()))
    assert all(b < a for a, b in zip(gaps, gaps[1:], strict=False)), gaps
    assert gaps[-1] < 1e-6 and gaps[0] > 1e3 * gaps[-1], gaps


def test_a_level_that_cannot_be_met_is_reported_and_the_next_still_solved():
    """x in R^2 with x0 + x1 = 1; level 1: x0 = 2 and x0 = 0 (conflicting: least squares,
    x0 = 1); level 2: x1 = 5 (not met either: x1 is fixed by the constraint at 0)."""
    E, e = np.array([[1.0, 1.0]]), np.array([1.0])
    levels = [
        HierarchyLevel(np.array([[1.0, 0.0], [1.0, 0.0]]), np.array([2.0, 0.0])),
        HierarchyLevel(np.array([[0.0, 1.0]]), np.array([5.0])),
    ]
    sol = HierarchicalQP(2).solve(levels, E, e)
    np.testing.assert_allclose(sol.x, [1.0, 0.0], atol=1e-12)
    assert [lv.status for lv in sol.levels] == ["least_squares", "least_squares"]
    assert sol.levels[0].residual == pytest.approx(np.sqrt(2.0))
    assert sol.levels[1].residual == pytest.approx(5.0)


def test_infeasible_constraints_and_bad_rows_are_named():
    hqp = HierarchicalQP(2)
    E, e = np.array([[1.0, 0.0], [1.0, 0.0]]), np.array([0.0, 1.0])
    with pytest.raises(wbc.InfeasibleQP, match="inconsistent"):
        hqp.solve([HierarchyLevel(np.eye(2), np.zeros(2))], E, e)
    G = np.array([[1.0, 0.0], [-1.0, 0.0]])
    with pytest.raises(wbc.InfeasibleQP, match="level 0"):
        hqp.solve(
            [HierarchyLevel(np.eye(2), np.ones(2))], G=G, gl=np.array([1.0, 1.0]), gu=np.ones(2)
        )
    with pytest.raises(wbc.InvalidInput, match=r"level 0 A shape"):
        hqp.solve([HierarchyLevel(np.eye(3), np.zeros(3))])
    with pytest.raises(wbc.InvalidInput, match="weights"):
        hqp.solve([HierarchyLevel(np.eye(2), np.zeros(2), np.array([1.0, -1.0]))])
    with pytest.raises(wbc.InvalidInput, match="n = 0"):
        HierarchicalQP(0)


# --- priorities in the controller ------------------------------------------------------------


def test_task_entry_priority_and_hard_agree_or_are_refused(models):
    com = wbc.ComTask("z", 0.0)
    assert (wbc.TaskEntry(com).hard, wbc.TaskEntry(com).priority) == (True, 0)
    assert wbc.TaskEntry(com, hard=False).priority == 1
    assert wbc.TaskEntry(com, priority=3).hard is False
    assert wbc.TaskEntry(com, hard=True, priority=0).priority == 0
    for kwargs, named in [
        ({"hard": True, "priority": 2}, "hard of 'com_z' = True"),
        ({"hard": False, "priority": 0}, "hard of 'com_z' = False"),
        ({"priority": -1}, "priority of 'com_z' = -1"),
        ({"priority": 1.5}, "priority of 'com_z' = 1.5"),
        ({"priority": True}, "priority of 'com_z' = True"),
        ({"hard": "yes"}, "hard of 'com_z' = 'yes'"),
    ]:
        with pytest.raises(wbc.InvalidInput, match=named.replace("(", r"\(")):
            wbc.TaskEntry(com, **kwargs)


def test_the_toe_hinge_qp_refuses_strict_levels_rather_than_merging_them(models):
    """QPController has one soft level: two would be weighted together, so they are refused."""
    com_x, com_z = wbc.ComTask("x"), wbc.ComTask("z")
    with pytest.raises(wbc.InvalidInput, match=r"task priorities = \[1, 2\]"):
        wbc.QPController(
            models.stance, [wbc.TaskEntry(com_x, priority=1), wbc.TaskEntry(com_z, priority=2)]
        )
    one = wbc.QPController(models.stance, [wbc.TaskEntry(com_x, priority=1), com_z])
    assert one.solve(np.array([0.0, 0.4, -0.8, 0.5]), np.zeros(4)).status == "solved"


def conflicting(models, backend, strict: bool, limits=()):
    """COM z asked +2 and -2 m/s^2, at priorities 1 and 2 (strict) or both at 1 (weights 1)."""
    up, down = wbc.ComTask("z", 2.0), wbc.ComTask("z", -2.0)
    up.name, down.name = "com_up", "com_down"
    entries = [wbc.TaskEntry(up, priority=1), wbc.TaskEntry(down, priority=2 if strict else 1)]
    return as_backend(
        wbc.ContactQPController(
            models.flight,
            [wbc.PointContact(TOE_FRAME, "toe", moment=True)],
            entries,
            [wbc.CouplingTask.eq9(1.0, 1.0)],
            limits=list(limits),
        ),
        backend,
    )


STATE = (np.array([0.0, 0.0, 0.3, 0.4, -0.8, 0.5]), np.zeros(6))


@pytest.mark.parametrize("backend", ["python", "compiled"])
def test_two_conflicting_tasks_the_first_priority_is_met_exactly(models, backend):
    if backend == "compiled" and not wbc.compiled_available():
        pytest.skip("compiled backend not built")
    res = conflicting(models, backend, True).solve(*STATE)
    assert res.residuals["com_up"] < 1e-9 and res.residuals["com_down"] == pytest.approx(4.0)
    assert [lv.priority for lv in res.levels] == [1, 2]
    assert [str(lv.status) for lv in res.levels] == ["solved", "least_squares"]
    assert res.status == "solved"  # every level above the last met
    # with equal weights neither is: the COM acceleration is 0, each misses by 2
    equal = conflicting(models, backend, False).solve(*STATE)
    assert equal.residuals["com_up"] == pytest.approx(2.0, abs=1e-6)
    assert equal.residuals["com_down"] == pytest.approx(2.0, abs=1e-6)
    assert equal.levels == ()


def test_the_levels_under_a_binding_limit_are_the_quadprog_sequence(models):
    """The same conflict with the torques at 5 % of the URDF efforts: the shortcut's answer
    breaks them, so the levels are solved (ProxSuite, polished). The first is still met (the
    toe's moment gives the COM acceleration); every level's residual equals quadprog's
    sequence on the controller's own rows."""
    ctrl = conflicting(models, "python", True, [wbc.TorqueLimit(scale=0.05)])
    res = ctrl.solve(*STATE)
    assert res.levels[0].status == "solved" and res.levels[0].iterations > 0
    assert res.status == "solved" and res.active_limits["torque"] >= 1
    py = ctrl._strict.python
    p, n_task, nv, n = py.problem, py.layout.n_eq, models.flight.nv, ctrl.n_x
    asm = py._tasks
    rows = {name: asm.rows_A[a:b] for name, (a, b) in ctrl.layout.ranges.items()}
    targets = {name: asm.rows_b[a:b] for name, (a, b) in ctrl.layout.ranges.items()}

    def pad(A):
        return np.hstack([A, np.zeros((A.shape[0], n - nv))])

    levels = [
        HierarchyLevel(pad(rows["com_up"]), targets["com_up"], np.ones(1)),
        HierarchyLevel(
            pad(np.vstack([rows["com_down"], rows["coupling_eq9"]])),
            np.concatenate([targets["com_down"], targets["coupling_eq9"]]),
            np.array([1.0, 1e-2, 1e-2]),
        ),
    ]
    ref = quadprog_reference(p.A[n_task:], p.b[n_task:], p.C, p.l, p.u, levels)
    for lv, (r_ref, _) in zip(res.levels, level_values(levels, ref), strict=True):
        assert lv.residual == pytest.approx(r_ref, rel=1e-6, abs=1e-6)  # quadprog's accuracy
    assert res.limit_violation <= 1e-9 and res.dynamics_residual < 1e-9


def test_the_compiled_levels_are_the_python_levels(models):
    """The strict push-off stack at efforts x 0.6 on 30 seeded states near the crouch, on both
    backends: where a limit binds the levels run in C++ on one and in Python on the other; the
    same statuses, each level's residual equal to 1e-8 (relative above 1), the same answer."""
    if not wbc.compiled_available():
        pytest.skip("compiled backend not built")
    import sim
    from sim.simulator import initial_crouch
    from sim.toe.limit_controllers import stance_stack, toe_limits

    params = sim.JumpParameters(limits=True, effort_scale=0.6)
    p = params.push_off

    def make(backend):
        com_x = wbc.ComTask("x", 0.0, position=models.toe_x, kp=p.kp_x, kd=p.kd_x)
        com_z, zmp = wbc.ComTask("z", 0.0), wbc.ZmpTask(point=models.toe_x)
        entries = stance_stack("strict", [com_x, zmp], com_z, [(wbc.CouplingTask.eq15(p.C1), 1.0)])
        ctrl = as_backend(
            wbc.ContactQPController(
                models.flight,
                [wbc.PointContact(TOE_FRAME, "toe", moment=True)],
                entries,
                limits=toe_limits(params, False),
            ),
            backend,
        )
        return ctrl, com_z

    (py, z_py), (cc, z_cc) = make("python"), make("compiled")
    q0 = initial_crouch(models, p.crouch)
    rng = np.random.default_rng(3)
    compared = binding = 0
    for _ in range(30):
        q = np.concatenate(([models.toe_x, 0.0], q0 + rng.normal(scale=0.05, size=4)))
        v = np.concatenate(([0.0, 0.0], rng.normal(scale=0.5, size=4)))
        acc = float(rng.uniform(5.0, 20.0))
        z_py.set_reference(acc)
        z_cc.set_reference(acc)
        try:
            a = py.solve(q, v)
        except wbc.LimitsInfeasible:
            with pytest.raises(wbc.LimitsInfeasible):
                cc.solve(q, v)
            continue
        b = cc.solve(q, v)
        compared += 1
        binding += sum(a.active_limits.values()) > 0
        assert a.status == b.status
        for la, lb in zip(a.levels, b.levels, strict=True):
            assert la.priority == lb.priority and la.status == lb.status
            assert lb.residual == pytest.approx(la.residual, rel=1e-8, abs=1e-8)
        np.testing.assert_allclose(b.x, a.x, rtol=1e-6, atol=1e-6)
    assert compared >= 20 and binding >= 10
