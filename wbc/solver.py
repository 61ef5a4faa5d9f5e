"""The one ProxSuite wrapper: its settings, warm start, least-squares fallback, typed status.

Both backends solve with the same settings (:class:`SolverSettings`, defined here once: the
compiled backend receives them as ``wbc._core.SolverSettings``) and report the same
:class:`SolveStatus`:

- ``SOLVED``: ProxSuite solved the QP, and its hard rows are met to the tolerance
  (``|A x - b|_inf <= hard_residual_factor * eps_abs * max(1, |b|_inf)``);
- ``LEAST_SQUARES``: the hard rows are inconsistent (the closed form is singular there), so the
  answer is ProxSuite's ``primal_infeasibility_solving`` fallback: the ``x`` whose hard
  residual is minimal in the least-squares sense, then the objective over that set; or the
  first solve stopped with hard rows not met;
- ``NOT_CONVERGED``: the iteration limit was reached, even by the fallback;
- ``INFEASIBLE``: no answer, not even in the least-squares sense (or a non-finite one).

The ProxSuite objects (main and fallback) are built at their first solve and updated and
warm-started (``WARM_START_WITH_PREVIOUS_RESULT``) at every later one: no QP object per step.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from .exceptions import InvalidInput


class SolveStatus(enum.StrEnum):
    """How a solve ended (a ``str``: ``SolveStatus.SOLVED == "solved"``)."""

    SOLVED = "solved"
    LEAST_SQUARES = "least_squares"
    NOT_CONVERGED = "not_converged"
    INFEASIBLE = "infeasible"


@dataclass(frozen=True)
class SolverSettings:
    """ProxSuite's settings for the task stack (both backends, main and fallback QP).

    Attributes:
        eps_abs: absolute tolerance.
        max_iter: ProxSuite's limit on its outer iterations (each of up to 1500 inner ones;
            the contact QP's first tuned attempt has 20, wbc.backends.contact_base).
        rho: proximal step of the main QP; with ``mu_eq`` below ProxSuite's defaults, a task
            stack's equality-constrained problems converge in fewer iterations and closer to
            the closed form. The least-squares fallback keeps the defaults its search needs.
        mu_eq: equality penalty of the main QP.
        hard_residual_factor: a "solved" answer whose hard rows miss by more than this times
            ``eps_abs`` (scaled by ``max(1, |b|_inf)``) is reported as least squares.
        eps_dual_inf: ProxSuite's dual-infeasibility tolerance: below its default (1e-4) since
            a stack's Hessian can have an eigenvalue far below 1e-4 and is not dual infeasible.
        mu_in: inequality penalty of the main QP: below its default (1e-1), at which a contact
            QP near its torque limits can be called "primal infeasible" when it is not.
        eps_primal_inf: ProxSuite's primal-infeasibility tolerance (its default, 1e-4); the
            contact QP uses 1e-8 (:mod:`wbc.backends.contact_base`).
        eps_rel: relative tolerance, >= 0 (0: ``eps_abs`` alone). ProxSuite stops when each
            residual is within ``eps_abs + eps_rel * (the largest of its terms)``; the contact
            QP's rows (forces and torques of ~1e3 N) round at ~1e-11, where an ``eps_abs`` of
            1e-11 alone cannot be reached, and it uses 1e-12 (:mod:`wbc.backends.contact_base`).

    Each value's measurements: ``docs/tolerances.md``.
    """

    eps_abs: float = 1e-11
    max_iter: int = 1000
    rho: float = 1e-9
    mu_eq: float = 1e-8
    hard_residual_factor: float = 1e3
    eps_dual_inf: float = 1e-8
    mu_in: float = 1e-4
    eps_primal_inf: float = 1e-4
    eps_rel: float = 0.0

    def __post_init__(self):
        names = ("eps_abs", "rho", "mu_eq", "hard_residual_factor", "eps_dual_inf", "mu_in")
        for name in (*names, "eps_primal_inf"):
            value = getattr(self, name)
            real = isinstance(value, int | float | np.floating | np.integer)
            if isinstance(value, bool) or not (real and math.isfinite(value) and value > 0.0):
                raise InvalidInput(name, value, "a finite value > 0")
            object.__setattr__(self, name, float(value))
        rel = self.eps_rel
        real = isinstance(rel, int | float | np.floating | np.integer)
        if isinstance(rel, bool) or not (real and math.isfinite(rel) and rel >= 0.0):
            raise InvalidInput("eps_rel", rel, "a finite value >= 0")
        object.__setattr__(self, "eps_rel", float(rel))
        n = self.max_iter
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or not 0 <= n <= 2**31 - 1:
            raise InvalidInput("max_iter", n, "an integer in [0, 2**31 - 1]")
        object.__setattr__(self, "max_iter", int(n))
