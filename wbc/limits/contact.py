"""Limits on a contact's force: a minimum normal force, Coulomb friction, the CoP in a segment.

Each reads its contact's force variables in ``x = (q̈, f)`` (a
:class:`~wbc.contacts.ContactState`): ``f_x``, ``f_z`` (world) and, for a moment contact,
``m_y``. The rows depend on the layout only, never on the state (``constant``).
"""

from __future__ import annotations

import math

import numpy as np

from ..exceptions import InvalidInput
from .base import Limit, LimitRows


def _columns(state, contact: str) -> slice:
    slices = getattr(state, "force_slices", None)
    if slices is None:
        raise InvalidInput("state", type(state).__name__, "a wbc.ContactState (contact forces)")
    if contact not in slices:
        raise InvalidInput("contact", contact, f"one of the state's contacts {sorted(slices)}")
    return slices[contact]


class _ContactLimit(Limit):
    constant = True

    def __init__(self, contact: str, name: str):
        if not isinstance(contact, str):
            raise InvalidInput("contact", contact, "a contact name")
        self.contact = contact
        self.name = name
        self._rows: tuple[int, LimitRows] | None = None

    def rows(self, state) -> LimitRows:
        """The constant rows over ``x`` (built once per state layout)."""
        key = id(state)
        if self._rows is None or self._rows[0] != key:
            cols = _columns(state, self.contact)
            self._rows = (key, self._build(state.n_x, cols))
        return self._rows[1]


class NormalForceLimit(_ContactLimit):
    """The ground only pushes: ``f_z >= minimum`` [N] (``minimum >= 0``)."""

    dim = 1

    def __init__(self, contact: str, minimum: float = 0.0, name: str | None = None):
        if not isinstance(minimum, int | float) or not math.isfinite(minimum) or minimum < 0.0:
            raise InvalidInput("minimum normal force", minimum, "a finite force >= 0 [N]")
        super().__init__(contact, name or f"normal_{contact}")
        self.minimum = float(minimum)

    def _build(self, n: int, cols: slice) -> LimitRows:
        C = np.zeros((1, n))
        C[0, cols.start + 1] = 1.0
        return LimitRows(C, np.array([self.minimum]), np.array([math.inf]))


class FrictionLimit(_ContactLimit):
    """Coulomb friction in the plane: ``|f_x| <= mu f_z`` (two rows: ``f_x ∓ mu f_z <= 0``)."""

    dim = 2

    def __init__(self, contact: str, mu: float, name: str | None = None):
        if not isinstance(mu, int | float) or not math.isfinite(mu) or mu < 0.0:
            raise InvalidInput("friction coefficient mu", mu, "a finite number >= 0")
        super().__init__(contact, name or f"friction_{contact}")
        self.mu = float(mu)

    def _build(self, n: int, cols: slice) -> LimitRows:
        C = np.zeros((2, n))
        fx, fz = cols.start, cols.start + 1
        C[0, fx], C[0, fz] = 1.0, -self.mu
        C[1, fx], C[1, fz] = -1.0, -self.mu
        return LimitRows(C, np.full(2, -math.inf), np.zeros(2))


class CopLimit(_ContactLimit):
    """The centre of pressure of a moment contact within ``[lower, upper]`` of the point (x).

    The CoP of the contact's wrench is ``p_x = c_x - m_y / f_z``; with ``f_z >= 0`` the bound
    ``lower <= p_x - c_x <= upper`` is two linear rows, ``-m_y - lower f_z >= 0`` and
    ``m_y + upper f_z >= 0``. For the toe of a flat foot: ``lower = -(foot length)``,
    ``upper = 0``.

    Args:
        contact: a contact with ``moment=True``.
        lower, upper: offsets from the contact point along world x [m], ``lower <= upper``.
    """

    dim = 2

    def __init__(self, contact: str, lower: float, upper: float, name: str | None = None):
        for label, value in (("lower", lower), ("upper", upper)):
            if not isinstance(value, int | float) or not math.isfinite(value):
                raise InvalidInput(f"CoP {label}", value, "a finite offset [m]")
        if lower > upper:
            raise InvalidInput("CoP segment", (lower, upper), "lower <= upper")
        super().__init__(contact, name or f"cop_{contact}")
        self.lower, self.upper = float(lower), float(upper)

    def _build(self, n: int, cols: slice) -> LimitRows:
        if cols.stop - cols.start != 3:
            raise InvalidInput("CoP contact", self.contact, "a contact with moment=True")
        C = np.zeros((2, n))
        fz, my = cols.start + 1, cols.start + 2
        C[0, fz], C[0, my] = -self.lower, -1.0
        C[1, fz], C[1, my] = self.upper, 1.0
        return LimitRows(C, np.zeros(2), np.full(2, math.inf))
