"""Humanoids (talos, g1 from example-robot-data) on the whole-body controller: stand, squat, push.

:func:`load_humanoid` gives a model standing on the ground with its soles;
:func:`simulate_balance` runs a balance scenario with Pinocchio's constrained dynamics
(:mod:`sim.humanoid.balance`).
"""

from .balance import BalanceRun, balance_controller, simulate_balance
from .robots import HUMANOIDS, Humanoid, Sole, load_humanoid

__all__ = [
    "HUMANOIDS",
    "BalanceRun",
    "Humanoid",
    "Sole",
    "balance_controller",
    "load_humanoid",
    "simulate_balance",
]
