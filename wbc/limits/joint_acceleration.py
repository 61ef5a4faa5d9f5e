"""Joint acceleration bounds: ``lower_j <= q̈_j <= upper_j`` for named 1-DoF joints."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..checks import interval, mapping
from ..exceptions import InvalidInput
from ..state import RobotState
from .base import Limit, LimitRows


class JointAccelerationLimit(Limit):
    """Bounds on the accelerations of named 1-DoF joints [rad/s^2] (or [m/s^2]).

    Args:
        bounds: joint name -> (lower, upper), ``lower <= upper``; an infinite side is open.
    """

    constant = True

    def __init__(self, bounds: Mapping[str, tuple[float, float]], name: str = "qdd_bounds"):
        bounds = mapping("bounds", bounds)
        if not bounds:
            raise InvalidInput("bounds", bounds, "at least one joint name -> (lower, upper)")
        bounds = {
            j: interval(f"bounds[{j!r}]", pair, "(lower, upper) with lower <= upper")
            for j, pair in bounds.items()
        }
        self.joints = tuple(bounds)
        self.lower = np.array([float(bounds[j][0]) for j in self.joints])
        self.upper = np.array([float(bounds[j][1]) for j in self.joints])
        self.name = name
        self.dim = len(self.joints)
        self._C: tuple[int, np.ndarray] | None = None

    def rows(self, state: RobotState) -> LimitRows:
        """Selection rows and the bounds (constant)."""
        key = id(state.model)
        if self._C is None or self._C[0] != key:
            C = np.zeros((self.dim, state.model.nv))
            for k, joint in enumerate(self.joints):
                C[k, state.velocity_index(joint)] = 1.0
            self._C = (key, C)
        return LimitRows(self._C[1], self.lower, self.upper)
