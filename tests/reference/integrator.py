"""The reference RK4 in Python (Pinocchio's ABA from its Python bindings): the engine's is C++.

The same computation as ``wbc._core.Integrator`` (classical RK4 of ``ẋ = (v, ABA(q, v, τ))``,
torques held, ``substeps`` steps per call), kept as an independent second computation for the
tests.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin


class ReferenceRK4:
    """``substeps`` RK4 steps of ``ẋ = (v, ABA(q, v, τ))`` per call, τ held (``nq == nv``)."""

    def __init__(self, model: pin.Model, substeps: int):
        self.model = model
        self.data = model.createData()
        self.substeps = substeps

    def step(self, q, v, tau, h: float, a=None) -> tuple[np.ndarray, np.ndarray]:
        """Integrate over ``h`` [s]: ``substeps`` RK4 steps of h / substeps."""
        n = self.substeps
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


class ReferenceIntegrator:
    """The engine's ``Integrator`` interface on :class:`ReferenceRK4` (``use_reference``)."""

    def __init__(self, model: pin.Model):
        if model.nq != model.nv:
            raise ValueError(f"nq {model.nq} != nv {model.nv}")
        self.model = model

    def step(self, q, v, tau, h: float, substeps: int, a=None):
        """``substeps`` RK4 steps of h / substeps, as ``wbc._core.Integrator.step``."""
        return ReferenceRK4(self.model, substeps).step(q, v, tau, h, a)
