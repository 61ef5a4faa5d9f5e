"""A humanoid jump's events: how a run ends, a touchdown's impact, and where a crossing is."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

BISECTION_STEPS = 40
"""Bisection steps that locate an event inside a step (dt / 2^40)."""


class End(Exception):
    """The run ended: its status ("landed", "fallen", "timed out", "stopped") and why."""

    def __init__(self, status: str, reason: str):
        super().__init__(reason)
        self.status, self.reason = status, reason


@dataclass
class Impact:
    """A touchdown: the closing soles, the time, the velocities around it, the impulses.

    ``impulses``: sole -> the 6-D impulse (LOCAL axes at the sole's centre) [N s, N m s] of
    every contact closed after it.
    """

    t: float
    closing: tuple[str, ...]
    q: np.ndarray
    v_minus: np.ndarray
    v_plus: np.ndarray
    impulses: dict


def _bisect(crossing, n: int = BISECTION_STEPS) -> float:
    """The least s in (0, 1] where ``crossing(s) <= 0``; ``crossing(0) > 0 >= crossing(1)``."""
    lo, hi = 0.0, 1.0
    for _ in range(n):
        mid = 0.5 * (lo + hi)
        if crossing(mid) > 0.0:
            lo = mid
        else:
            hi = mid
    return hi
