"""A level's answer on an active face, certified by the KKT conditions (for :mod:`wbc.hqp`).

A level of the hierarchy is a convex least-squares problem under inequality rows. ProxSuite's
answer to it is exact only to its tolerance; on the face of the rows it holds at their bounds
the level is solved again exactly (SVDs), and that point is the level's optimum where the KKT
conditions hold: it keeps every row, and multipliers of the right signs (non-negative least
squares, which a degenerate face with more rows than it needs also passes) make the gradient
vanish. OSQP polishes its answers the same way.
"""

from __future__ import annotations

import numpy as np
import scipy.optimize

RANK_TOLERANCE = 1e-9
"""A singular value counts where it is above this times the largest of its matrix: the rank
decisions of the null spaces. The jumper's task rows are structurally of full rank or exactly
rank-deficient (singular values 1e-16 relative and below); 1e-9 separates the two with margin
both ways."""


def null_split(M: np.ndarray, scale: float = 0.0):
    """SVD of ``M``: (U_r, s_r, V_r, V_null) with the rank from :data:`RANK_TOLERANCE`.

    A singular value counts above ``RANK_TOLERANCE * max(s_max, scale)``. ``scale`` is the size
    of the rows before a null-space projection (``|A|_F`` for ``M = A Z``): rows that the
    levels above already fix project to rounding (1e-16), and a tolerance relative to that
    rounding alone would count it as rank and divide by it (answers of 1e17).
    """
    U, s, Vt = np.linalg.svd(M, full_matrices=True)
    top = max(float(s[0]), float(scale)) if s.size else 0.0
    rank = int(np.count_nonzero(s > RANK_TOLERANCE * top)) if top > 0.0 else 0
    return U[:, :rank], s[:rank], Vt[:rank].T, Vt[rank:].T


POLISH_ACTIVE = 1e-7
"""After a level's QP, the rows within this (times ``max(1, |bound|)``) of a bound are held at
it and the level's least-squares problem is solved again on that face, exactly (an SVD): the
answer is taken where it keeps every row and its objective is no worse than the QP's (to 1e-8
relative). Otherwise the QP's answer stays (to ProxSuite's ``eps_abs``, :data:`LEVEL_EPS_ABS`).
OSQP polishes its answers the same way."""


def polish(M, r0, cw, Cm, lo, up, w_qp, z_qp, eps: float, scales=(0.0, 0.0)):
    """The QP's answer polished on its active face, and whether the KKT conditions certify it.

    Candidate active sets: the rows ProxSuite's multipliers ``z_qp`` mark (``z > 0``: the
    upper bound, ``z < 0``: the lower), then the rows within :data:`POLISH_ACTIVE` of a
    bound. On a candidate face the level's least-squares problem is solved exactly (an
    SVD); the point is taken where it keeps every row (to ``eps``) and the face's
    multipliers have the right signs and make the gradient vanish (to 1e-9): the KKT
    conditions of the convex level, so it is its optimum. Otherwise ProxSuite's answer,
    where no candidate does better. ``scales`` are the sizes of the objective's and of the
    rows' matrices before their projection (:func:`null_split`).
    """
    d, p = M.shape[1], cw.size
    m = d + p
    F = np.zeros((M.shape[0] + p, m))  # the objective 1/2 |F w + f|^2
    F[: M.shape[0], :d] = M
    F[M.shape[0] :, d:] = np.diag(np.sqrt(cw))
    f = np.concatenate([r0, np.zeros(p)])
    y = Cm @ w_qp
    candidates = []
    if z_qp is not None and z_qp.size:
        threshold = 1e-9 * max(1.0, float(np.abs(z_qp).max()))
        candidates.append((z_qp < -threshold, z_qp > threshold))
    with np.errstate(invalid="ignore"):
        candidates.append(
            (
                np.isfinite(lo) & (y - lo <= POLISH_ACTIVE * np.maximum(1.0, np.abs(lo))),
                np.isfinite(up) & (up - y <= POLISH_ACTIVE * np.maximum(1.0, np.abs(up))),
            )
        )
    fallback = None
    for at_lo, at_up in candidates:
        w = face_point(
            F, f, Cm, lo, up, at_lo & np.isfinite(lo), at_up & np.isfinite(up), w_qp, scales
        )
        if w is None:
            continue
        yw = Cm @ w
        with np.errstate(invalid="ignore"):
            if np.any(yw < lo - eps * np.maximum(1.0, np.abs(lo))) or np.any(
                yw > up + eps * np.maximum(1.0, np.abs(up))
            ):
                continue
        grad = F.T @ (F @ w + f)
        # multipliers of the right signs (>= 0 pushing off each bound), by non-negative least
        # squares: a degenerate face (more rows than it needs) has many, some of them right
        push = np.vstack([-Cm[at_lo], Cm[at_up]])
        if push.shape[0]:
            nu = scipy.optimize.nnls(push.T, -grad)[0]
            stationary = grad + push.T @ nu
        else:
            stationary = grad
        scale = max(1.0, float(np.abs(F.T @ f).max(initial=0.0)))
        if float(np.abs(stationary).max(initial=0.0)) <= 1e-9 * scale:
            return w, True  # a KKT point: the level's optimum
        if fallback is None:
            fallback = w
    if fallback is not None:
        obj = np.sum((F @ fallback + f) ** 2)
        if obj <= np.sum((F @ w_qp + f) ** 2) + 1e-8 * max(1.0, obj):
            return fallback, False
    return w_qp, False


def face_point(F, f, Cm, lo, up, at_lo, at_up, w_qp, scales=(0.0, 0.0)):
    """The least-squares point of ``|F w + f|`` with the given rows at their bounds.

    Along what stays free, the point nearest ``w_qp``. None: the face is empty. ``scales``:
    the sizes of ``F``'s and ``Cm``'s rows before projection (:func:`null_split`).
    """
    m = F.shape[1]
    R = np.vstack([Cm[at_lo], Cm[at_up]])
    t = np.concatenate([lo[at_lo], up[at_up]])
    w0, N = np.zeros(m), np.eye(m)
    if R.shape[0]:
        Ur, sr, Vr, N = null_split(R, scales[1])
        if sr.size:
            w0 = Vr @ ((Ur.T @ t) / sr)
        if not np.abs(R @ w0 - t).max() <= 1e-9 * max(1.0, float(np.abs(t).max())):
            return None
    G = F @ N
    w = w0
    K = N
    if G.shape[0] and G.shape[1]:
        Ug, sg, Vg, Ng = null_split(G, scales[0])
        if sg.size:
            w = w0 - N @ (Vg @ ((Ug.T @ (F @ w0 + f)) / sg))
        K = N @ Ng
    return w + K @ (K.T @ (w_qp - w))
