"""The paper's closed forms, Eq. 11, 14 and 17: substitute the coupling, invert the matrix.

Notation of Eq. 4-7: ``c̈_x = k1 q̈ + d1``, ``c̈_z = k2 q̈ + d2`` (the paper's ÿ_com) and the ZMP
condition ``0 = k3 q̈ + d3`` (Eq. 6), with ``q̈ = (α̈, β̈, γ̈, δ̈)``. Here ``k1, k2`` are rows of
Pinocchio's COM Jacobian and ``d1, d2`` its drift; ``k3, d3`` are the rows of
:class:`~wbc.tasks.ZmpTask` at p = F (``k3 = A``, ``d3 = -b``, in metres).

Two corrections to the paper's text, implemented here:

- Eq. 7's vector of unknowns is garbled (it lists "α, β̈, γ̈, δ̈, δ̈"); it is
  ``(α̈, β̈, γ̈, δ̈)``, four unknowns against three rows.
- Eq. 14's right-hand side reads ``[ẍ_com; ÿ_com] - [d2; d3]``, a typo: the rows of Eq. 13
  are ``ÿ_com`` and the ZMP, so it is ``[ÿ_com; 0] - [d2; d3]``.

A matrix whose 2-norm condition number exceeds :data:`CONDITION_THRESHOLD` raises
:class:`~wbc.exceptions.SingularTaskMatrix`: beyond it a double-precision solve loses more than
half of its 16 digits, and the accelerations are dominated by rounding.

The matrices are 2x2 or 3x3, so they are inverted in plain Python floats (adjugate over
determinant, one step of iterative refinement): numpy's per-call overhead is far above the few
dozen multiplications (docs/tolerances.md). The 2-norm condition number is ``σ_max(M) / σ_min(M) =
sqrt(λ_max(MᵀM) · λ_max(M⁻ᵀM⁻¹))``, both largest eigenvalues of a symmetric 2x2 / 3x3 matrix in
closed form (well conditioned, unlike the smallest one of ``MᵀM``). Where that estimate exceeds
:data:`FAST_PATH_CONDITION` (near-singular matrices) the check and the solve are LAPACK's
(``np.linalg.cond``, ``np.linalg.solve``), exactly as before.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .checks import real
from .exceptions import InvalidInput, SingularTaskMatrix
from .state import RobotState

CONDITION_THRESHOLD = 1e8
"""Largest accepted condition number of the closed forms' 2x2 / 3x3 matrices."""


@dataclass(frozen=True)
class ClosedFormResult:
    """The accelerations of one closed form.

    Attributes:
        equation: "Eq. 11", "Eq. 14" or "Eq. 17".
        qdd: (4,) ``(α̈, β̈, γ̈, δ̈)`` [rad/s^2].
        matrix: the square matrix that was inverted.
        rhs: its right-hand side.
        condition_number: of ``matrix``.
    """

    equation: str
    qdd: np.ndarray
    matrix: np.ndarray
    rhs: np.ndarray
    condition_number: float


def _check(name: str, value: float) -> float:
    return real(name, value)


def task_coefficients(state: RobotState, zmp_point: float) -> tuple[np.ndarray, np.ndarray]:
    """Return ``K`` (3, 4) and ``d`` (3,) of Eq. 7: rows COM x, COM z, ZMP at ``zmp_point``."""
    k1, k2, k3, d = _coefficients(state, zmp_point)
    return np.array((k1, k2, k3)), np.array(d)


def _coefficients(state: RobotState, zmp_point: float):
    """Rows k1, k2, k3 and drifts (d1, d2, d3) of Eq. 7 as Python lists."""
    if not isinstance(state, RobotState):
        raise InvalidInput("state", type(state).__name__, "a wbc.RobotState (updated)")
    if state.model.nv != 4:
        raise InvalidInput("model.nv", state.model.nv, "4 (the jumper's stance model)")
    k3, d3 = _zmp_coefficients(state, zmp_point)
    jc = state.com_jacobian.tolist()
    drift = state.com_drift.tolist()
    return jc[0], jc[2], k3, (drift[0], drift[2], d3)


def _zmp_coefficients(state: RobotState, p: float) -> tuple[list[float], float]:
    """Eq. 7's third row: ``(N - p D) / (m g) = k3 q̈ + d3`` from Pinocchio's centroidal terms.

    The paper's own derivation (Eq. 2, 3, 6), written here on purpose beside the engine's ZMP
    task: the closed forms are the QP's independent check. With ``c̈ = A_G,lin q̈ / m + ...``
    and ``L̇_G = A_G,ang q̈ + Ȧ_G,ang q̇``: ``N - p D = m g (c_x - p) - L̇_G,y - m z_c c̈_x +
    m (c_x - p) c̈_z``, so ``k3`` is a weighted sum of the rows of ``A_G`` and ``d3`` the same
    sum of the centroidal drift, plus ``c_x - p``.
    """
    s = 1.0 / (state.mass * state.gravity)
    cx, _, zc = state.com.tolist()
    off = cx - p
    w = (-zc * s, 0.0, off * s, 0.0, -s, 0.0)  # on A_G's rows m ċ_x, m ċ_z and L_G,y
    k3 = (np.array((w,)) @ state.centroidal_map)[0].tolist()
    d = state.centroidal_drift.tolist()
    wd = w[0] * d[0] + w[1] * d[1] + w[2] * d[2] + w[3] * d[3] + w[4] * d[4]
    return k3, -(-off - wd)


def _lambda_max(a: list[list[float]]) -> float:
    """Largest eigenvalue of a symmetric 2x2 or 3x3 matrix (closed form)."""
    if len(a) == 2:
        return 0.5 * (a[0][0] + a[1][1]) + math.hypot(0.5 * (a[0][0] - a[1][1]), a[0][1])
    (a00, a01, a02), (_, a11, a12), (_, _, a22) = a
    p1 = a01 * a01 + a02 * a02 + a12 * a12
    q = (a00 + a11 + a22) / 3.0
    b00, b11, b22 = a00 - q, a11 - q, a22 - q
    p2 = b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * p1
    if p2 == 0.0:
        return q
    p = math.sqrt(p2 / 6.0)
    det_b = (
        b00 * (b11 * b22 - a12 * a12)
        - a01 * (a01 * b22 - a12 * a02)
        + a02 * (a01 * a12 - b11 * a02)
    )
    r = max(-1.0, min(1.0, det_b / (2.0 * p * p * p)))
    return q + 2.0 * p * math.cos(math.acos(r) / 3.0)


def _gram(m: list[list[float]]) -> list[list[float]]:
    """``MᵀM`` of a 2x2 or 3x3 matrix given as rows."""
    if len(m) == 2:
        (a, b), (c, d) = m
        return [[a * a + c * c, a * b + c * d], [a * b + c * d, b * b + d * d]]
    (a, b, c), (d, e, f), (g, h, i) = m
    ab = a * b + d * e + g * h
    ac = a * c + d * f + g * i
    bc = b * c + e * f + h * i
    return [
        [a * a + d * d + g * g, ab, ac],
        [ab, b * b + e * e + h * h, bc],
        [ac, bc, c * c + f * f + i * i],
    ]


def _adjugate_inverse(m: list[list[float]]) -> list[list[float]] | None:
    """Inverse of a 2x2 or 3x3 matrix as adjugate over determinant; None if singular."""
    if len(m) == 2:
        (a, b), (c, d) = m
        det = a * d - b * c
        if det == 0.0 or not math.isfinite(det):
            return None
        r = 1.0 / det
        return [[d * r, -b * r], [-c * r, a * r]]
    (a, b, c), (d, e, f), (g, h, i) = m
    c00, c01, c02 = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * c00 + b * c01 + c * c02
    if det == 0.0 or not math.isfinite(det):
        return None
    r = 1.0 / det
    return [
        [c00 * r, (c * h - b * i) * r, (b * f - c * e) * r],
        [c01 * r, (a * i - c * g) * r, (c * d - a * f) * r],
        [c02 * r, (b * g - a * h) * r, (a * e - b * d) * r],
    ]


def _matvec(m: list[list[float]], x: list[float]) -> list[float]:
    if len(x) == 2:
        return [m[0][0] * x[0] + m[0][1] * x[1], m[1][0] * x[0] + m[1][1] * x[1]]
    return [row[0] * x[0] + row[1] * x[1] + row[2] * x[2] for row in m]


def _condition(m: list[list[float]], inv: list[list[float]] | None) -> float:
    if inv is None:
        return math.inf
    value = math.sqrt(max(_lambda_max(_gram(m)), 0.0) * max(_lambda_max(_gram(inv)), 0.0))
    return value if math.isfinite(value) else math.inf


FAST_PATH_CONDITION = 1e4
"""Below this (estimated) condition number the closed forms use the adjugate inverse."""


def condition_number(matrix) -> float:
    """2-norm condition number of a 2x2 or 3x3 matrix (inf if singular or not finite)."""
    m = np.asarray(matrix, dtype=float)
    estimate = _condition(m.tolist(), _adjugate_inverse(m.tolist()))
    if estimate <= FAST_PATH_CONDITION:
        return estimate
    value = float(np.linalg.cond(m))
    return value if math.isfinite(value) else math.inf


def _solve(equation: str, m: list[list[float]], rhs: list[float]) -> tuple[list[float], float]:
    """Solve ``m x = rhs`` (2x2 or 3x3) and return ``(x, condition number)``.

    Fast path: the adjugate inverse, whose determinant carries a relative error up to ~κ² ε;
    below :data:`FAST_PATH_CONDITION` that is < 1e-8 and one step of iterative refinement
    brings the answer to LAPACK's ~κ ε; the condition number from it is as accurate. Above
    it (near-singular matrices, rare): LAPACK's LU and SVD, as ``np.linalg`` gives them.

    Raises:
        SingularTaskMatrix: condition number above :data:`CONDITION_THRESHOLD` or not finite.
    """
    inv = _adjugate_inverse(m)
    cond = _condition(m, inv)
    if inv is not None and cond <= FAST_PATH_CONDITION:  # (cond is inf when inv is None)
        x = _matvec(inv, rhs)
        mx = _matvec(m, x)
        dx = _matvec(inv, [r - y for r, y in zip(rhs, mx, strict=True)])
        x = [a + b for a, b in zip(x, dx, strict=True)]
    else:
        M = np.array(m)
        cond = float(np.linalg.cond(M))
        if not np.isfinite(cond) or cond > CONDITION_THRESHOLD:
            raise SingularTaskMatrix(equation, cond, CONDITION_THRESHOLD)
        x = np.linalg.solve(M, np.array(rhs)).tolist()
    if not all(map(math.isfinite, x)):  # finite references whose answer overflows
        raise InvalidInput(
            f"{equation} references", rhs, "references whose accelerations are finite numbers"
        )
    return x, cond


def com_control(
    state: RobotState, c1: float, c2: float, com_x_acc: float, com_z_acc: float
) -> ClosedFormResult:
    """Eq. 11: COM x and COM z, with Eq. 9 (``γ̈ = c1 β̈``, ``δ̈ = c2 β̈``).

    Args:
        c1, c2: Eq. 9 constants.
        com_x_acc, com_z_acc: desired ``ẍ_com``, ``ÿ_com`` [m/s^2].
    """
    c1, c2 = _check("c1", c1), _check("c2", c2)
    rhs0, rhs1 = _check("com_x_acc", com_x_acc), _check("com_z_acc", com_z_acc)
    k1, k2, _, d = _coefficients(state, 0.0)
    # K S with S = [[1, 0], [0, 1], [0, c1], [0, c2]]
    m = [[k[0], k[1] + c1 * k[2] + c2 * k[3]] for k in (k1, k2)]
    rhs = [rhs0 - d[0], rhs1 - d[1]]
    (a, b), cond = _solve("Eq. 11", m, rhs)
    return ClosedFormResult(
        "Eq. 11", np.array((a, b, c1 * b, c2 * b)), np.array(m), np.array(rhs), cond
    )


def zmp_control(
    state: RobotState, c1: float, c2: float, com_z_acc: float, zmp_point: float
) -> ClosedFormResult:
    """Eq. 14 (corrected right-hand side): COM z and ZMP at ``zmp_point``, with Eq. 9."""
    c1, c2 = _check("c1", c1), _check("c2", c2)
    rhs0 = _check("com_z_acc", com_z_acc)
    _, k2, k3, d = _coefficients(state, _check("zmp_point", zmp_point))
    m = [[k[0], k[1] + c1 * k[2] + c2 * k[3]] for k in (k2, k3)]
    rhs = [rhs0 - d[1], -d[2]]
    (a, b), cond = _solve("Eq. 14", m, rhs)
    return ClosedFormResult(
        "Eq. 14", np.array((a, b, c1 * b, c2 * b)), np.array(m), np.array(rhs), cond
    )


def com_zmp_control(
    state: RobotState, C1: float, com_x_acc: float, com_z_acc: float, zmp_point: float
) -> ClosedFormResult:
    """Eq. 17: COM x, COM z and ZMP at ``zmp_point``, with Eq. 15 (``γ̈ = C1 β̈``)."""
    C1 = _check("C1", C1)
    rhs0, rhs1 = _check("com_x_acc", com_x_acc), _check("com_z_acc", com_z_acc)
    k1, k2, k3, d = _coefficients(state, _check("zmp_point", zmp_point))
    # K S with S = [[1, 0, 0], [0, 1, 0], [0, C1, 0], [0, 0, 1]]
    m = [[k[0], k[1] + C1 * k[2], k[3]] for k in (k1, k2, k3)]
    rhs = [rhs0 - d[0], rhs1 - d[1], -d[2]]
    (a, b, c), cond = _solve("Eq. 17", m, rhs)
    return ClosedFormResult("Eq. 17", np.array((a, b, C1 * b, c)), np.array(m), np.array(rhs), cond)
