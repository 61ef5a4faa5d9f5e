"""Angular momentum task: the centroidal angular momentum's rate (rows in the engine)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..checks import Gain
from ..exceptions import InvalidInput
from ..state import RobotState
from .base import Task, TaskRows


class AngularMomentumTask(Task):
    """``L̇ = A_G,ang q̈ + (Ȧ_G q̇)_ang = rate + kp (reference - L)`` about the COM.

    ``L`` is the centroidal angular momentum (kg m²/s, world axes, about the COM), ``A_G`` the
    centroidal momentum matrix (Orin and Goswami), both Pinocchio's (``ccrba``,
    ``computeCentroidalMomentumTimeVariation``). The default reference 0 with ``kp`` damps the
    whole body's spin (TSID's ``TaskAMEquality``, Wensing and Orin's momentum control).

    Args:
        axes: the world axes kept, a subset of "xyz" (default all).
        kp [1/s]: gain of the momentum error, >= 0 (default 10).
        reference: L_ref (one per axis) [kg m²/s], default 0.
        rate: the feed-forward L̇_ref [N m], default 0.
        name: a label (default ``angular_momentum``).
    """

    engine_kind = "MOMENTUM"
    engine_fields = ("_kp",)
    engine_array = "_values"

    kp = Gain("Momentum gain [1/s], >= 0.")

    def __init__(
        self,
        axes: str = "xyz",
        kp: float = 10.0,
        reference: Sequence[float] | None = None,
        rate: Sequence[float] | None = None,
        name: str = "angular_momentum",
    ):
        if (
            not isinstance(axes, str)
            or not axes
            or len(set(axes)) != len(axes)
            or any(a not in "xyz" for a in axes)
        ):
            raise InvalidInput("angular momentum axes", axes, 'distinct letters of "xyz"')
        self._axes = tuple("xyz".index(a) for a in axes)
        self.dim = len(self._axes)
        self.kp = kp
        self.name = name
        self._values = np.zeros(2 * self.dim)  # reference, then rate (the engine reads both)
        self.set_reference(reference, rate)

    @property
    def axes(self) -> tuple[int, ...]:
        """The world axes kept, 0-2 (read-only)."""
        return self._axes

    @property
    def reference_values(self) -> tuple[float, ...]:
        """L_ref along :attr:`axes` [kg m²/s]."""
        return tuple(self._values[: self.dim])

    @property
    def rate_values(self) -> tuple[float, ...]:
        """L̇_ref along :attr:`axes` [N m]."""
        return tuple(self._values[self.dim :])

    def set_reference(
        self, reference: Sequence[float] | None = None, rate: Sequence[float] | None = None
    ) -> None:
        """Set L_ref and L̇_ref (one value per axis; None: 0)."""
        values = np.zeros(2 * self.dim)
        for label, value, start in (("reference", reference, 0), ("rate", rate, self.dim)):
            if value is None:
                continue
            try:
                arr = np.asarray(value, dtype=float)
            except (TypeError, ValueError):
                arr = None
            if arr is None or arr.shape != (self.dim,) or not np.isfinite(arr).all():
                raise InvalidInput(
                    f"task {self.name!r} {label}", value, f"{self.dim} finite values"
                )
            values[start : start + self.dim] = arr
        self._values = values

    def rows(self, state: RobotState) -> TaskRows:
        """``(A_G,ang[axes], rate + kp (reference - L) - (Ȧ_G q̇)_ang[axes])``, by the engine."""
        from ..backends.rows import engine_rows

        return engine_rows(self, state)
