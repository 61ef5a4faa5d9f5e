"""RK4 on a floating-base model's configuration manifold (Runge-Kutta-Munthe-Kaas).

The engine's integrator (:mod:`sim.integrator`) steps the planar jumper, whose ``nq == nv``.
A free-flyer's configuration is a Lie group (its base a point of SE(3), the quaternion in
``q``), so a step is written in the chart ``q = q_k ⊕ δ`` around the step's start: the classical
RK4 on ``(δ, v)`` with ``δ̇ = J(δ)^-1 v``, ``J = pin.dIntegrate(q_k, δ, ARG1)`` (the right
Jacobian of ``⊕``: identity on the revolute joints), ``v̇ = a(q_k ⊕ δ, v, τ)``; then
``q_{k+1} = q_k ⊕ δ``. The method is of order four on the group (Munthe-Kaas, BIT 1998), as
the planar one is on R^n: flight keeps its momenta to rounding, a held contact does not drift.
The torque is held over the step; ``accel`` is the phase's dynamics (``pin.aba`` in flight,
``pin.constraintDynamics`` with the closed contacts in stance).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin

Accel = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]
"""``accel(q, v, tau) -> a``: the phase's forward dynamics."""


class LieRK4:
    """``substeps`` RK4 steps of ``(q, v)`` on ``model``'s configuration manifold, torque held.

    Args:
        model: a Pinocchio model (any joints: ``pin.integrate`` and ``pin.dIntegrate`` carry
            its Lie groups).
        substeps: RK4 steps per :meth:`step`, >= 1.
    """

    def __init__(self, model: pin.Model, substeps: int = 1):
        self.model = model
        self.substeps = int(substeps)

    def _delta_rate(self, q0: np.ndarray, delta: np.ndarray, v: np.ndarray) -> np.ndarray:
        J = pin.dIntegrate(self.model, q0, delta, pin.ArgumentPosition.ARG1)
        return np.linalg.solve(J, v)

    def step(
        self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, h: float, accel: Accel, a=None
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(q, v)`` after ``h`` [s] under ``tau`` held; ``a``: ``accel(q, v, tau)`` if known."""
        h = h / self.substeps
        for _ in range(self.substeps):
            q, v = self._step(q, v, tau, h, accel, a)
            a = None
        return q, v

    def _step(self, q, v, tau, h: float, accel: Accel, a) -> tuple[np.ndarray, np.ndarray]:
        model = self.model
        k1v = accel(q, v, tau) if a is None else a
        k1d = v
        d2 = 0.5 * h * k1d
        v2 = v + 0.5 * h * k1v
        k2d = self._delta_rate(q, d2, v2)
        k2v = accel(pin.integrate(model, q, d2), v2, tau)
        d3 = 0.5 * h * k2d
        v3 = v + 0.5 * h * k2v
        k3d = self._delta_rate(q, d3, v3)
        k3v = accel(pin.integrate(model, q, d3), v3, tau)
        d4 = h * k3d
        v4 = v + h * k3v
        k4d = self._delta_rate(q, d4, v4)
        k4v = accel(pin.integrate(model, q, d4), v4, tau)
        delta = (h / 6.0) * (k1d + 2.0 * k2d + 2.0 * k3d + k4d)
        v_next = v + (h / 6.0) * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
        return pin.integrate(model, q, delta), v_next
