"""The integrator: classical RK4 on the forward dynamics (ABA), torques held over the step.

Classical fourth-order Runge-Kutta rather than semi-implicit Euler: flight must conserve angular
momentum about the COM to 1e-8 relative and keep the COM acceleration at -g; RK4's local error
is O(dt^5), semi-implicit Euler's O(dt^2). The torques are held over each control step
(zero-order hold, as a digital controller does), integrated in ``substeps`` RK4 steps, in the
engine (``wbc._core.Integrator``, Pinocchio's ABA in C++).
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

    Raises:
        CompiledBackendError: ``nq != nv``, or the engine is not built.
    """

    def __init__(self, model: pin.Model, substeps: int):
        self.model = model
        self.substeps = substeps
        self._engine = wbc._compiled.integrator(model)

    def step(self, q, v, tau, h: float, a=None) -> tuple[np.ndarray, np.ndarray]:
        """Integrate over ``h`` [s] with the torque held: ``substeps`` RK4 steps of h / substeps.

        ``a``: the forward dynamics' answer at ``(q, v, τ)`` where the caller already has it:
        the first RK4 stage uses it instead of one more ABA.
        """
        return self._engine.step(q, v, tau, h, self.substeps, a)
