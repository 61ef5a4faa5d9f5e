"""The prescribed vertical COM motion of the push-off (the paper's ÿ_com of Eq. 7).

A quintic (minimum-jerk family) COM height over the push-off duration T, with
``τ = t / T``::

    z(t) = z0 + a3 τ^3 + a4 τ^4 + a5 τ^5

from rest in the crouch (``z = z0``, ``ż = 0``, ``z̈ = 0``) to take-off after a stroke ``s``
(``z = z0 + s``) with the velocity that reaches the jump height h (``ż = sqrt(2 g h)``) and
with ``z̈ = -g`` (the ground's normal force falls to zero at t = T). Past T the acceleration
keeps falling at the end slope (``z̈ = -g + z⃛(T) (t - T)``, ``z⃛(T) < 0``) so that the normal
force turns negative there and take-off is found inside the step. Jump height is then h
(ballistic flight: apex minus take-off COM height is ż(T)^2 / 2g).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from wbc.robot import GRAVITY

from .exceptions import InvalidParameter


def _coefficients(jump_height: float, duration: float, stroke: float) -> np.ndarray:
    T = duration
    M = np.array([[1, 1, 1], [3 / T, 4 / T, 5 / T], [6 / T**2, 12 / T**2, 20 / T**2]])
    return np.linalg.solve(M, [stroke, np.sqrt(2.0 * GRAVITY * jump_height), -GRAVITY])


def _monotone(coeffs: np.ndarray, duration: float) -> bool:
    a3, a4, a5 = coeffs
    tau = np.linspace(0.0, 1.0, 401)
    return bool(np.min(3 * a3 * tau**2 + 4 * a4 * tau**3 + 5 * a5 * tau**4) >= -1e-9)


def max_jump_height(duration: float, stroke: float) -> float:
    """Largest jump height [m] whose profile keeps the COM rising over the push-off."""
    lo, hi = 1e-4, 2.0
    if not _monotone(_coefficients(lo, duration, stroke), duration):
        return 0.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if _monotone(_coefficients(mid, duration, stroke), duration):
            lo = mid
        else:
            hi = mid
    return lo


@dataclass(frozen=True)
class VerticalProfile:
    """Quintic vertical COM profile; see the module docstring.

    Attributes:
        jump_height: h [m].
        duration: T [s].
        stroke: s [m].
        z0: crouch COM height [m].
    """

    jump_height: float
    duration: float
    stroke: float
    z0: float = 0.0
    if TYPE_CHECKING:  # set by __post_init__, not a field at run time
        _c: tuple[float, float, float] = field(init=False)

    def __post_init__(self):
        if not (_finite(self.jump_height) and 0.0 < self.jump_height <= 2.0):
            raise InvalidParameter("jump_height", self.jump_height, "a height in (0, 2] m")
        if not (_finite(self.duration) and 0.05 <= self.duration <= 2.0):
            raise InvalidParameter("pushoff_duration", self.duration, "a duration in [0.05, 2] s")
        if not (_finite(self.stroke) and 0.02 <= self.stroke <= 1.0):
            raise InvalidParameter("stroke", self.stroke, "a COM rise in [0.02, 1] m")
        if not _finite(self.z0):
            raise InvalidParameter("z0", self.z0, "a finite crouch COM height [m]")
        T = self.duration
        coeffs = _coefficients(self.jump_height, T, self.stroke)
        object.__setattr__(self, "_c", tuple(coeffs.tolist()))  # Python floats: fast scalar math
        if not _monotone(coeffs, T):
            raise InvalidParameter(
                "jump_height",
                self.jump_height,
                # rounded down: the bound shown is one the height asked for exceeds
                f"at most {math.floor(max_jump_height(T, self.stroke) * 1e3) / 1e3:.3f} m with "
                f"this stroke "
                f"({self.stroke} m) and push-off duration ({T} s), for an upward COM velocity "
                "throughout (a longer stroke or a shorter push-off reaches higher)",
            )
        if self.end_jerk >= 0.0:
            raise InvalidParameter(
                "jump_height",
                self.jump_height,
                f"a height whose profile ends with the normal force falling (with stroke "
                f"{self.stroke} m and push-off {T} s, z⃛(T) = {self.end_jerk:.1f} m/s^3 >= 0: "
                "ask for a higher jump or a longer push-off)",
            )

    @property
    def takeoff_velocity(self) -> float:
        """``sqrt(2 g h)`` [m/s]."""
        return float(np.sqrt(2.0 * GRAVITY * self.jump_height))

    def _velocity(self, tau):
        a3, a4, a5 = self._c
        return (3 * a3 * tau**2 + 4 * a4 * tau**3 + 5 * a5 * tau**4) / self.duration

    @property
    def end_jerk(self) -> float:
        """``z⃛(T)`` [m/s^3] (negative)."""
        a3, a4, a5 = self._c
        return float((6 * a3 + 24 * a4 + 60 * a5) / self.duration**3)

    def position(self, t: float) -> float:
        """COM height z(t) [m] (within the push-off)."""
        tau = min(max(t / self.duration, 0.0), 1.0)
        a3, a4, a5 = self._c
        return float(self.z0 + a3 * tau**3 + a4 * tau**4 + a5 * tau**5)

    def velocity(self, t: float) -> float:
        """ż(t) [m/s]."""
        tau = min(max(t / self.duration, 0.0), 1.0)
        return float(self._velocity(tau))

    def acceleration(self, t: float) -> float:
        """z̈(t) [m/s^2]; past T it keeps falling at the end slope."""
        T = self.duration
        if t >= T:
            return float(-GRAVITY + self.end_jerk * (t - T))
        tau = max(t / T, 0.0)
        a3, a4, a5 = self._c
        return float((6 * a3 * tau + 12 * a4 * tau**2 + 20 * a5 * tau**3) / T**2)

    def peak_acceleration(self) -> float:
        """Largest z̈ over the push-off [m/s^2]."""
        return max(self.acceleration(t) for t in np.linspace(0, self.duration, 601))

    @classmethod
    def for_jump_height(
        cls, jump_height: float, duration: float = 0.3, stroke: float = 0.4, z0: float = 0.0
    ) -> VerticalProfile:
        """The inverse problem: the profile that gives ``jump_height`` [m] (ballistic flight)."""
        return cls(jump_height=jump_height, duration=duration, stroke=stroke, z0=z0)


def _finite(value) -> bool:
    """A real, finite number (not a bool; an int beyond float's range, 10**400, is not)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        return False
    try:
        return math.isfinite(float(value))
    except OverflowError:
        return False
