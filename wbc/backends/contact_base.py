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
    """

    x: np.ndarray = field(default_factory=lambda: np.zeros(0))
    forces: Mapping[str, np.ndarray] = field(default_factory=dict)
    active_limits: Mapping[str, int] = field(default_factory=dict)
    limit_violation: float = 0.0
    dynamics_residual: float = 0.0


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
