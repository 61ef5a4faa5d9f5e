"""wbc.certify: a ProxSuite answer solved again on its active face, checked by KKT.

Random convex QPs with duplicated rows and binding bounds: the certified point keeps every row,
its objective is the optimum that an independent active-set solver (daqp, through qpsolvers)
finds, to 1e-9 relative, and two ProxSuite answers of the same QP certify to the same point.
"""

import numpy as np
import proxsuite
import qpsolvers
from hypothesis import given, settings
from hypothesis import strategies as st

from .reference.certify import certified_face


def prox(H, g, A, b, C, lo, up, eps=1e-6):
    qp = proxsuite.proxqp.dense.QP(H.shape[0], A.shape[0], C.shape[0])
    qp.settings.eps_abs = eps
    qp.settings.eps_rel = 0.0
    qp.init(H, g, A, b, C, lo, up)
    qp.solve()
    return qp.results.x.copy(), qp.results.z.copy(), qp.results.info.status


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(3, 8),
    m_eq=st.integers(0, 2),
    m_in=st.integers(1, 6),
    rank=st.integers(1, 8),
    duplicate=st.booleans(),
)
def test_certified_answer_is_the_optimum_and_does_not_depend_on_proxsuites_point(
    seed, n, m_eq, m_in, rank, duplicate
):
    rng = np.random.default_rng(seed)
    F = rng.normal(size=(min(rank, n), n))
    H = F.T @ F + 1e-3 * np.eye(n)
    g = rng.normal(size=n) * 5
    x_free = rng.normal(size=n)  # a feasible point
    A = rng.normal(size=(m_eq, n))
    b = A @ x_free
    if duplicate and m_eq:
        A, b = np.vstack([A, A[:1]]), np.concatenate([b, b[:1]])
    C = rng.normal(size=(m_in, n))
    lo = C @ x_free - rng.uniform(0.0, 0.5, m_in)
    up = C @ x_free + rng.uniform(0.0, 0.5, m_in)  # a box around a feasible point: binds
    if duplicate:
        C, lo, up = np.vstack([C, C[:1]]), np.r_[lo, lo[:1]], np.r_[up, up[:1]]
    x, z, status = prox(H, g, A, b, C, lo, up)
    assert status == proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED
    w, ok = certified_face(H, g, A, b, C, lo, up, x, z, 1e-9)
    assert ok
    y = C @ w
    assert np.all(y >= lo - 1e-9 * np.maximum(1, abs(lo)))
    assert np.all(y <= up + 1e-9 * np.maximum(1, abs(up)))
    assert np.abs(A @ w - b).max(initial=0.0) <= 1e-9 * max(1.0, np.abs(b).max(initial=0.0))
    ref = qpsolvers.solve_qp(
        H,
        g,
        np.vstack([C, -C]),
        np.r_[up, -lo],
        A if m_eq else None,
        b if m_eq else None,
        solver="daqp",
    )
    assert ref is not None
    f = lambda v: 0.5 * v @ H @ v + g @ v  # noqa: E731
    assert abs(f(w) - f(ref)) <= 1e-9 * max(1.0, abs(f(ref)))
    # a second ProxSuite answer at another tolerance, near the first: the same certified point
    x2, z2, _ = prox(H, g, A, b, C, lo, up, eps=1e-9)
    w2, ok2 = certified_face(H, g, A, b, C, lo, up, x2, z2, 1e-9)
    assert ok2
    np.testing.assert_allclose(w2, w, rtol=0, atol=1e-9 * max(1.0, np.abs(w).max()))
