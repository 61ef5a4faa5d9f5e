"""The integrator: classical RK4 on the forward dynamics (ABA), torques held over the step.

Classical fourth-order Runge-Kutta rather than semi-implicit Euler: flight must conserve angular
momentum about the COM to 1e-8 relative and keep the COM acceleration at -g; RK4's local error
is O(dt^5), semi-implicit Euler's O(dt^2). The torques are held over each control step
(zero-order hold, as a digital controller does), integrated in ``substeps`` RK4 steps. The
compiled RK4 (``wbc._core``) runs the same computation where it is built, unless
``JUMPER_BACKEND=python``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

import wbc


class RK4:
    """``substeps`` RK4 steps of ``ẋ = (v, ABA(q, v, τ))`` per call, τ held.

    Args:
        model: the Pinocchio model integrated (``nq == nv``: the jumper's planar joints).
        substeps: RK4 steps per :meth:`step`.
        data: the model's data to compute ABA in (a new one by default).

    Attributes:
        compiled: the compiled integrator (``wbc._core``), or None where the Python RK4 runs.
    """

    def __init__(self, model: pin.Model, substeps: int, data: pin.Data | None = None):
        self.model = model
        self.data = data if data is not None else model.createData()
        self.substeps = substeps
        self.compiled = wbc._compiled.integrator(model)

    def step(self, q, v, tau, h: float, a=None) -> tuple[np.ndarray, np.ndarray]:
        """Integrate over ``h`` [s] with the torque held: ``substeps`` RK4 steps of h / substeps.

        ``a``: the forward dynamics' answer at ``(q, v, τ)`` where the caller already has it:
        the first RK4 stage uses it instead of one more ABA.
        """
        n = self.substeps
        if self.compiled is not None:
            return self.compiled.step(q, v, tau, h, n, a)
        x = np.concatenate((q, v))
        for _ in range(n):
            x = self.rk4(x, tau, h / n, a)
            a = None
        nq = self.model.nq
        return x[:nq], x[nq:]

    def rk4(self, x, tau, h: float, a=None) -> np.ndarray:
        """One classical RK4 step of ``ẋ = (v, ABA(q, v, τ))`` on the stacked ``x = (q, v)``."""
        model, data, nq = self.model, self.data, self.model.nq
        aba, cat = pin.aba, np.concatenate
        if a is None:
            a = aba(model, data, x[:nq], x[nq:], tau)
        k1 = cat((x[nq:], a))
        y = x + (0.5 * h) * k1
        k2 = cat((y[nq:], aba(model, data, y[:nq], y[nq:], tau)))
        y = x + (0.5 * h) * k2
        k3 = cat((y[nq:], aba(model, data, y[:nq], y[nq:], tau)))
        y = x + h * k3
        k4 = cat((y[nq:], aba(model, data, y[:nq], y[nq:], tau)))
        k2 += k3
        k2 *= 2.0
        k2 += k1
        k2 += k4
        k2 *= h / 6.0
        k2 += x
        return k2
