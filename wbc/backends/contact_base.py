"""What both backends of :class:`~wbc.ContactQPController` share: config, result, constants."""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
import scipy.linalg

from ..contacts import ContactState
from ..formulation import StackLayout
from ..limits.base import Limit
from ..solver import SolverSettings
from .base import QPResult

EPS_PRIMAL_INF = 1e-8
"""ProxSuite's primal-infeasibility tolerance in both stages of the contact QP. Measured on 57
feasible random second stages (daqp finds their points): at ProxSuite's 1e-4 one ended as
"primal infeasible", at 1e-8 none (median 2 iterations, at most 16); at 1e-12 truly infeasible
problems run to the iteration limit (5x slower)."""


def contact_settings(settings: SolverSettings) -> SolverSettings:
    """The contact QP's solver settings: the user's, with :data:`EPS_PRIMAL_INF`."""
    return dataclasses.replace(settings, eps_primal_inf=EPS_PRIMAL_INF)


RETRY_EPS_PRIMAL_INF = 1e-6
"""ProxSuite's primal-infeasibility tolerance of the first stage's retry (ProxSuite's defaults
after the settings failed). At :data:`EPS_PRIMAL_INF` an infeasible first stage (hard tasks the
limits cannot give) ran to the iteration limit before a verdict: 18 ms a tick, where the
settings had said "infeasible" in 2 iterations (the benchmark's problem at half the efforts).
At 1e-6: 7 iterations. Measured on 602 first stages (the benchmark's 200 states, efforts
x 0.2-0.8) and checked with daqp: at 1e-6 every verdict right (536 infeasible, 66 solved); at
1e-8 the same, but 25 of the infeasible ones undecided after 1000 iterations. A wrong verdict
here would only send the tick to the second stage (least squares); the second stage, which
decides LimitsInfeasible, keeps 1e-8."""


def retry_settings(settings: SolverSettings) -> SolverSettings:
    """The first stage's retry: the contact QP's settings with :data:`RETRY_EPS_PRIMAL_INF`."""
    return dataclasses.replace(settings, eps_primal_inf=RETRY_EPS_PRIMAL_INF)


PIVOT_RATIO_MIN = 1e-10
"""Stage 0 answers only where its LU's pivots ``|u_ii|`` are all at least this times the largest:
a unique minimizer. Measured: the jumper's push-off and landing QPs 1e-4; a singular system
(rank-deficient hard rows, or an objective flat along the rows' null space, where the minimizer
is not unique and ProxSuite's proximal steps pick one near the last answer) 1e-18 and below."""


class EqualityStage:
    """Stage 0 of the contact QP: the equality-constrained optimum, by one KKT solve.

    The QP is convex, so where the minimizer of the objective under the equality rows alone
    (hard tasks, dynamics, contacts) already meets every limit row, it is the minimizer of the
    whole QP: no limit is active and none needs ProxSuite. That point solves the KKT system
    ``[[H, Aᵀ], [A, 0]] (x, ν) = (-g, b)`` (one LU factorization with partial pivoting: LAPACK's
    here, Eigen's in C++). It is the answer when the system is regular (its pivots,
    :data:`PIVOT_RATIO_MIN`), the point is certified as ProxSuite's own answers are, by its
    residuals (the equality rows ``|A x - b|_inf`` and the stationarity
    ``|H x + g + Aᵀ ν|_inf`` within ``hard_residual_factor * eps_abs``, times ``max(1, |b|_inf)``
    and ``max(1, |g|_inf)``), and every limit row holds to ``eps_abs`` (times
    ``max(1, |bound|)``). Otherwise (a singular system, a limit that would be violated) the
    ProxSuite stages run as before. Active-set solvers start the
    same way (the unconstrained optimum, then the violated rows): TSID's eiquadprog, daqp.
    """

    def __init__(self, n: int, n_eq: int, eps_abs: float, hard_tolerance: float):
        self.n = n
        self.K = np.zeros((n + n_eq, n + n_eq))
        self.rhs = np.zeros(n + n_eq)
        self.eps_abs = eps_abs
        self.hard_tolerance = hard_tolerance

    def solve(self, H, g, A, b, C, lo, up) -> np.ndarray | None:
        """The QP's answer x where stage 0 finds it, else None (then ProxSuite)."""
        n, K, rhs, tol = self.n, self.K, self.rhs, self.hard_tolerance
        K[:n, :n] = H
        K[:n, n:] = A.T
        K[n:, :n] = A
        np.negative(g, out=rhs[:n])
        rhs[n:] = b
        with warnings.catch_warnings():  # an exactly zero pivot: refused below, not a warning
            warnings.simplefilter("ignore", scipy.linalg.LinAlgWarning)
            lu = scipy.linalg.lu_factor(K, check_finite=False)
        pivots = np.abs(np.diagonal(lu[0]))
        if not pivots.min() >= PIVOT_RATIO_MIN * pivots.max():  # also NaN
            return None
        z = scipy.linalg.lu_solve(lu, rhs, check_finite=False)
        x, nu = z[:n], z[n:]
        stationarity = float(np.abs(H @ x + g + A.T @ nu).max(initial=0.0))
        if not stationarity <= tol * max(1.0, float(np.abs(g).max(initial=0.0))):
            return None  # also NaN
        if b.size and not float(np.abs(A @ x - b).max()) <= tol * max(1.0, float(np.abs(b).max())):
            return None
        if C is not None and C.shape[0]:
            y = C @ x
            eps = self.eps_abs  # an open side (inf) stays open
            below = y < lo - eps * np.maximum(1.0, np.abs(lo))
            above = y > up + eps * np.maximum(1.0, np.abs(up))
            if below.any() or above.any():
                return None
        return x


ACTIVE_TOLERANCE = 1e-6
"""A limit row is active when ``C x`` is within this (times ``max(1, |bound|)``) of a bound."""


def at_bound(y: np.ndarray, lo: np.ndarray) -> np.ndarray:
    """Rows with ``y`` within :data:`ACTIVE_TOLERANCE` of a finite lower bound ``lo``."""
    with np.errstate(invalid="ignore"):  # inf - inf where a side is open
        return np.isfinite(lo) & (y - lo <= ACTIVE_TOLERANCE * np.maximum(1.0, np.abs(lo)))


@dataclass
class ContactQPResult(QPResult):
    """One solve of the inverse-dynamics QP (a :class:`~wbc.QPResult` with forces and limits).

    Attributes (besides QPResult's; ``tau`` has zeros on the unactuated rows and
    ``toe_torque`` is the first moment contact's ``m_y``, 0 without one):
        x: the whole answer ``(q̈, f)``.
        forces: contact name -> its force (``f_x, f_z`` [N], and ``m_y`` [N·m]).
        active_limits: limit name -> number of its rows at a bound (0: inactive).
        limit_violation: the largest amount a limit row leaves its bounds by (0 within).
        dynamics_residual: ``|M q̈ + h - Sᵀ τ - J_fᵀ f|_inf`` [N, N·m].
        com, com_velocity: the COM at the state solved at and its velocity, world (x, y, z)
            [m], [m/s] (tuples of floats, from the same terms).
        levels: with strict priorities (two or more levels below the hard one), one
            :class:`~wbc.hqp.LevelSolution` per priority, in order: its residual, whether it is
            met, its status; empty otherwise.
    """

    x: np.ndarray = field(default_factory=lambda: np.zeros(0))
    forces: Mapping[str, np.ndarray] = field(default_factory=dict)
    active_limits: Mapping[str, int] = field(default_factory=dict)
    limit_violation: float = 0.0
    dynamics_residual: float = 0.0
    com: tuple = ()
    com_velocity: tuple = ()
    levels: tuple = ()


@dataclass(frozen=True)
class ContactStackConfig:
    """What a backend of :class:`~wbc.ContactQPController` is built from.

    ``state`` is the controller's own :class:`~wbc.contacts.ContactState` (the Python backend
    updates it at each solve; the compiled one reads the constant rows and the layout from it
    once); ``limits`` are bound to it. The layout has the tasks only (the limits' rows are over
    ``x = (q̈, f)``, not over q̈).
    """

    model: pin.Model
    state: ContactState
    layout: StackLayout
    limits: Sequence[Limit]
    damping: float
    force_regularization: float
    hard_weight: float
    settings: SolverSettings


def infeasible_what(limits: Sequence[Limit], contacts) -> str:
    """A one-line account of what could not be met (for :class:`~wbc.LimitsInfeasible`)."""
    names = ", ".join(limit.name for limit in limits)
    points = ", ".join(c.name for c in contacts)
    return f"the limits ({names}) with the dynamics and the contacts ({points})"
