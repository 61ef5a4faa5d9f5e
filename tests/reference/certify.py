"""A ProxSuite answer of the contact QP made exact on its active face, and certified (KKT).

ProxSuite's answer is exact only to its tolerance (``eps_abs``), and which point inside that
tolerance it returns depends on where ProxSuite's own workspace lies in memory: the same QP,
solved by two fresh ProxSuite objects, gave answers 1e-7 apart (the human foot's flat
support; runs then differed between processes). On the face of the rows that answer holds at
their bounds, the QP is solved again exactly and deterministically:

    minimize 1/2 xᵀ H x + gᵀ x   subject to   A x = b,   C_a x = t_a   (the active rows)

by the null space of the stacked equality rows (an SVD, ranks decided against the rows' own
size: dependent rows are reduced, not left to the solver), and the reduced Hessian's
eigendecomposition (directions the objective leaves free: the minimum-norm point). The point
is taken where the KKT conditions of the whole QP certify it: every row within its bounds (to
``eps``), and multipliers of the right signs (bounded least squares) that make the gradient
vanish (to 1e-9 of the problem's scale: non-negative least squares on the gradient projected
on the equality rows' null space, where their free multipliers do not act). Otherwise
ProxSuite's answer stays.
"""

from __future__ import annotations

import numpy as np
import scipy.optimize

from .hqp_faces import POLISH_ACTIVE, RANK_TOLERANCE, null_split

STATIONARITY = 1e-9
"""The largest ``|H x + g + Aᵀ y + C_aᵀ z|_inf`` of a certified point, times the problem's
scale ``max(1, |g|_inf, |H x|_inf)``."""


def _candidates(C, lo, up, x, z):
    """Active sets to try: the multipliers' (ProxSuite's sign), then the rows at a bound."""
    y = C @ x
    out = []
    if z is not None and z.size:
        th = 1e-9 * max(1.0, float(np.abs(z).max()))
        out.append((np.isfinite(lo) & (z < -th), np.isfinite(up) & (z > th)))
    with np.errstate(invalid="ignore"):
        out.append(
            (
                np.isfinite(lo) & (y - lo <= POLISH_ACTIVE * np.maximum(1.0, np.abs(lo))),
                np.isfinite(up) & (up - y <= POLISH_ACTIVE * np.maximum(1.0, np.abs(up))),
            )
        )
    return out


def face_optimum(H, g, E, e):
    """The minimum-norm minimizer of the QP's objective on ``E x = e`` (None: no such point)."""
    n = H.shape[0]
    x0, Z = np.zeros(n), np.eye(n)
    if E.shape[0]:
        Ur, sr, Vr, Z = null_split(E)
        if sr.size:
            x0 = Vr @ ((Ur.T @ e) / sr)
        if not np.abs(E @ x0 - e).max() <= 1e-9 * max(1.0, float(np.abs(e).max())):
            return None  # the face is empty
    if not Z.shape[1]:
        return x0
    Hz = Z.T @ H @ Z
    gz = Z.T @ (H @ x0 + g)
    w, V = np.linalg.eigh(0.5 * (Hz + Hz.T))
    top = max(float(np.abs(w).max(initial=0.0)), float(np.linalg.norm(H)))
    keep = w > RANK_TOLERANCE * top
    if np.any(w < -RANK_TOLERANCE * top):
        return None  # not convex on the face (cannot happen for the contact QP's H)
    c = V.T @ gz
    if np.abs(c[~keep]).max(initial=0.0) > 1e-9 * max(1.0, float(np.abs(gz).max())):
        return None  # unbounded along a free direction
    dz = -(V[:, keep] @ (c[keep] / w[keep]))
    return x0 + Z @ dz


def certified_face(H, g, A, b, C, lo, up, x, z, eps: float):
    """ProxSuite's answer ``x`` (multipliers ``z``) solved again on its face, if certified.

    Where a face's optimum keeps every row but a bound's multiplier has the wrong sign (the
    row would rather leave its bound: ProxSuite's answer sat on a face one row too large,
    within its tolerance), that row is released and the smaller face tried, at most once per
    active row. Returns ``(x, True)`` for the certified optimum, ``(x, False)`` for the input.
    """
    if C is None or not C.shape[0]:
        return x, False
    scale_g = float(np.abs(g).max(initial=0.0))
    ZA = null_split(A)[3] if A.shape[0] else np.eye(H.shape[0])  # once: A is every face's
    kkt = (H, g, A, b, C, lo, up, ZA, eps, scale_g)
    for at_lo, at_up in _candidates(C, lo, up, x, z):
        at_lo, at_up = at_lo.copy(), at_up.copy()
        for _ in range(int(at_lo.sum() + at_up.sum()) + 1):
            w, release = _face_kkt(kkt, at_lo, at_up)
            if release is None:
                if w is not None:
                    return _canonical(kkt, w, at_lo, at_up), True
                break
            at_lo[release[0]] = False
            at_up[release[1]] = False
    return x, False


TIGHT = POLISH_ACTIVE
"""A row is at its bound at a face's optimum within this (times ``max(1, |bound|)``): the
tolerance that picks the faces to try from ProxSuite's point. Two certified points of one QP
found from two ProxSuite points are within ProxSuite's tolerance of each other (1e-9 to
1e-7 here), so the rows within this of a bound are the same at both unless a row's gap falls
within that distance of this tolerance itself."""


def _canonical(kkt, w, at_lo, at_up):
    """The certified point moved to the minimum-norm optimum, on a face named by the point.

    Where the optimum is not unique (a flat objective: a force along which nothing is
    regularized, at a normal force of 0 with both friction rows at their bounds), the faces
    of the optimal set certify with different minimum-norm points, and which face
    ProxSuite's point suggested would decide the answer. From the rows at their bounds at
    ``w`` (within :data:`TIGHT`), each row in turn (by index) is released where the smaller
    face's optimum still keeps every row and certifies with no larger objective: its affine
    set holds the larger face's, so its minimum-norm point is no longer. The answer is the
    optimum of the face that remains, computed from the same rows in the same order
    wherever it is reached (also where the optimum is one point: the faces that certify it
    give it to rounding, and only the same face gives it to the bit).
    """
    H, g, _, _, C, lo, up, _, _, _ = kkt
    y = C @ w
    with np.errstate(invalid="ignore"):
        tight_lo = np.isfinite(lo) & (np.abs(y - lo) <= TIGHT * np.maximum(1.0, np.abs(lo)))
        tight_up = np.isfinite(up) & (np.abs(up - y) <= TIGHT * np.maximum(1.0, np.abs(up)))
    best, best_f = w, _objective(H, g, w)
    if not (np.array_equal(tight_lo, at_lo) and np.array_equal(tight_up, at_up)):
        w2, release = _face_kkt(kkt, tight_lo, tight_up)
        if release is None and w2 is not None:
            best, best_f = w2, _objective(H, g, w2)
        else:
            tight_lo, tight_up = at_lo.copy(), at_up.copy()
    slack = 1e-12 * max(1.0, abs(best_f))
    for mask in (tight_lo, tight_up):
        for i in np.nonzero(mask)[0]:
            mask[i] = False
            w2, release = _face_kkt(kkt, tight_lo, tight_up)
            if release is None and w2 is not None and _objective(H, g, w2) <= best_f + slack:
                best = w2
            else:
                mask[i] = True
    return best


def _objective(H, g, x) -> float:
    return float(0.5 * x @ H @ x + g @ x)


def _face_kkt(kkt, at_lo, at_up):
    """The face's optimum and its certificate.

    Returns ``(w, None)``: certified; ``(None, None)``: the face has no feasible optimum;
    ``(w, (i_lo, i_up))``: the row whose multiplier has the wrong sign, to release (one of the
    two masks, the other empty). ``kkt``: the QP, ``A``'s null space ``ZA``, the tolerances.
    """
    H, g, A, b, C, lo, up, ZA, eps, scale_g = kkt
    E = np.vstack([A, C[at_lo], C[at_up]])
    e = np.concatenate([b, lo[at_lo], up[at_up]])
    w = face_optimum(H, g, E, e)
    if w is None:
        return None, None
    y = C @ w
    with np.errstate(invalid="ignore"):
        if np.any(y < lo - eps * np.maximum(1.0, np.abs(lo))) or np.any(
            y > up + eps * np.maximum(1.0, np.abs(up))
        ):
            return None, None
    grad = H @ w + g
    idx_lo, idx_up = np.nonzero(at_lo)[0], np.nonzero(at_up)[0]
    push = np.vstack([-C[idx_lo], C[idx_up]]).T  # multipliers >= 0 push off each bound
    # A's multipliers are free: the stationarity is that of the gradient projected on A's
    # null space, where only the bounds' multipliers act
    if A.shape[0]:
        B, c = ZA.T @ push, -(ZA.T @ grad)
    else:
        B, c = push, -grad
    tol = STATIONARITY * max(1.0, scale_g, float(np.abs(H @ w).max(initial=0.0)))
    if not B.shape[1]:
        return (w, None) if float(np.abs(c).max(initial=0.0)) <= tol else (None, None)
    nu = scipy.optimize.nnls(B, c)[0] if B.shape[0] else np.zeros(B.shape[1])
    if float(np.abs(B @ nu - c).max(initial=0.0)) <= tol:
        return w, None
    # the signed multipliers: the most negative bound's row leaves the face
    nu = np.linalg.lstsq(B, c, rcond=None)[0]
    if nu.min() >= 0.0:
        return None, None
    k = int(np.argmin(nu))
    rel_lo, rel_up = np.zeros(lo.size, bool), np.zeros(up.size, bool)
    if k < idx_lo.size:
        rel_lo[idx_lo[k]] = True
    else:
        rel_up[idx_up[k - idx_lo.size]] = True
    return w, (rel_lo, rel_up)
