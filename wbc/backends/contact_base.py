"""What both backends of :class:`~wbc.ContactQPController` share: config, result, constants."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from ..contacts import ContactState
from ..formulation import StackLayout
from ..limits.base import Limit
from ..solver import SolverSettings, SolveStatus
from .base import QPResult

EPS_PRIMAL_INF = 1e-8
"""ProxSuite's primal-infeasibility tolerance in both stages of the contact QP: at its default,
1e-4, a feasible second stage can end as "primal infeasible" (measured: docs/tolerances.md)."""


EPS_REL = 1e-12
"""ProxSuite's relative tolerance in the contact QP. Its rows are forces and torques of ~1e3
(the dynamics' ``M q̈ - J_fᵀ f``, torque bounds of 6250 N m in the relaxed stage), whose
products round at ~1e-11 absolute: at ``eps_abs`` = 1e-11 alone a feasible stage could not
stop (measured: ``--controller zmp --contact physical --limits``'s first landing tick, its
relaxed stage at 9.5e-12 primal residual in one arithmetic and above 1e-11 in the engine's,
20000 iterations without an answer; docs/tolerances.md)."""


def contact_settings(settings: SolverSettings) -> SolverSettings:
    """The contact QP's solver settings: the user's, with the contact QP's tolerances.

    :data:`EPS_PRIMAL_INF`, and :data:`EPS_REL` where the user's ``eps_rel`` is 0.
    """
    rel = settings.eps_rel or EPS_REL
    return dataclasses.replace(settings, eps_primal_inf=EPS_PRIMAL_INF, eps_rel=rel)


RETRY_EPS_PRIMAL_INF = 1e-6
"""ProxSuite's primal-infeasibility tolerance of the first stage's retry (ProxSuite's defaults
after the settings failed): at :data:`EPS_PRIMAL_INF` an infeasible first stage runs to the
iteration limit before its verdict; at 1e-6 it has one in a few iterations, and every verdict
checked with daqp was right (docs/tolerances.md). A wrong one would only send the tick to the
second stage, which decides ``LimitsInfeasible`` at 1e-8."""


FIRST_STAGE_ITERATIONS = 20
"""ProxSuite's ``max_iter`` in the first stage's two attempts on a narrow QP (the planar
jumper's): the tuned one (:func:`first_stage_settings`) and, where it stops, the retry with
ProxSuite's defaults (the engine gives it the tuned attempt's limit); where both stop, the
relaxed stage answers, as after any failed first stage. ``max_iter`` bounds ProxSuite's outer
iterations, each of up to ``max_iter_in`` (its default, 1500) inner ones: at the settings' 1000,
an attempt on a stage the limits made infeasible ran 1.5 million iterations, a tick of 6 s
(docs/performance.md). Warm-started along the jumper's runs, and cold on random states, the
tuned attempts that solve need at most 5 outer iterations and the retries 8; the inner ones are
not bounded (a cold attempt that solves may need more than 20 of them in one outer iteration).
A wide QP (a humanoid's) has no tuned attempt, and its one attempt keeps ``max_iter``."""


def first_stage_settings(settings: SolverSettings) -> SolverSettings:
    """The first stage's tuned attempt: the settings with at most :data:`FIRST_STAGE_ITERATIONS`."""
    return dataclasses.replace(settings, max_iter=min(settings.max_iter, FIRST_STAGE_ITERATIONS))


def retry_settings(settings: SolverSettings) -> SolverSettings:
    """The first stage's retry: the contact QP's settings with :data:`RETRY_EPS_PRIMAL_INF`."""
    return dataclasses.replace(settings, eps_primal_inf=RETRY_EPS_PRIMAL_INF)


PIVOT_RATIO_MIN = 1e-10
"""Stage 0 answers only where its LU's pivots ``|u_ii|`` are all at least this times the largest:
a unique minimizer. The jumper's QPs are near 1e-4, singular ones 1e-18 and below
(docs/tolerances.md)."""


ACTIVE_TOLERANCE = 1e-6
"""A limit row is active when ``C x`` is within this (times ``max(1, |bound|)``) of a bound."""


def at_bound(y: np.ndarray, lo: np.ndarray) -> np.ndarray:
    """Rows with ``y`` within :data:`ACTIVE_TOLERANCE` of a finite lower bound ``lo``."""
    with np.errstate(invalid="ignore"):  # inf - inf where a side is open
        return np.isfinite(lo) & (y - lo <= ACTIVE_TOLERANCE * np.maximum(1.0, np.abs(lo)))


@dataclass
class LevelSolution:
    """How one level ended.

    Attributes:
        residual: ``|A x - b|`` of its equality rows at the answer (2-norm, unweighted).
        slack: ``|s|`` of its inequality rows (2-norm; 0: every row within its bounds).
        met: the level's tasks are all met (residual and slack within the tolerance).
        status: ``solved`` (met) or ``least_squares`` (the best the levels above leave).
        iterations: ProxSuite's iterations (0: solved by the SVD, no QP).
        priority, tasks: the level's priority and its tasks' names (where a controller set
            them: :class:`~wbc.ContactQPController`'s levels).
    """

    residual: float
    slack: float
    met: bool
    status: SolveStatus
    iterations: int
    priority: int = 0
    tasks: tuple[str, ...] = ()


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
        answered_by: the step that gave the answer: "KKT" (stage 0, one KKT solve), "FACE" (a
            QP of 16 variables or more: the last tick's active face, certified), else
            ProxSuite's status of the stage that answered ("" where not known).
    """

    x: np.ndarray = field(default_factory=lambda: np.zeros(0))
    forces: Mapping[str, np.ndarray] = field(default_factory=dict)
    active_limits: Mapping[str, int] = field(default_factory=dict)
    limit_violation: float = 0.0
    dynamics_residual: float = 0.0
    com: tuple = ()
    com_velocity: tuple = ()
    levels: tuple = ()
    answered_by: str = ""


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
