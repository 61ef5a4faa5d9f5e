"""The reference of the engine's flight controls (``wbc._core.Dynamics.flight_controls``)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from wbc.exceptions import InvalidInput


def flight_accelerations(
    model: pin.Model, data: pin.Data, q, v, joint_qdd, n_base: int = 3
) -> tuple[np.ndarray, np.ndarray]:
    """Flight: base accelerations from the unactuated rows, then the joint torques.

    The first ``n_base`` rows of ``H q̈ + C + g = S^T τ`` carry no torque:
    ``H_bb q̈_b = -(H_bj q̈_j + h_b)``. Returns ``(q̈, τ_j)``, with q̈ the full (nv,) vector.
    """
    joint_qdd = np.asarray(joint_qdd, dtype=float)
    if joint_qdd.shape != (model.nv - n_base,):
        raise InvalidInput("joint_qdd", joint_qdd.shape, f"shape ({model.nv - n_base},)")
    pin.computeAllTerms(model, data, q, v)  # H (both triangles) and h = C + g in one call
    H, h = data.M, data.nle
    base_qdd = np.linalg.solve(H[:n_base, :n_base], -(H[:n_base, n_base:] @ joint_qdd + h[:n_base]))
    qdd = np.concatenate((base_qdd, joint_qdd))
    tau = H[n_base:] @ qdd + h[n_base:]
    return qdd, tau


class ReferenceDynamics:
    """The engine's ``Dynamics.flight_controls`` in Python (``use_reference``)."""

    def __init__(self, model: pin.Model):
        self.model = model
        self.data = model.createData()

    def flight_controls(
        self,
        q,
        v,
        posture,
        kp: float,
        kd: float,
        n_base: int = 3,
        range_rate: float = 0.0,
        lower=(),
        upper=(),
        vmax=(),
    ):
        """Joint PD accelerations within the range barrier, base accelerations from the
        dynamics, joint torques."""
        q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
        joint_qdd = kp * (np.asarray(posture) - q[n_base:]) - kd * v[n_base:]
        if range_rate > 0.0:  # wbc.JointRangeLimit's barrier, written out (its docstring)
            k = range_rate
            qj, vj = q[n_base:], v[n_base:]
            lo_q, up_q, vmax = (np.asarray(x, dtype=float) for x in (lower, upper, vmax))
            up = np.minimum(k * k * (up_q - qj) - 2 * k * vj, k * (vmax - vj))
            lo = np.maximum(-k * k * (qj - lo_q) - 2 * k * vj, -k * (vmax + vj))
            joint_qdd = np.minimum(np.maximum(joint_qdd, lo), up)
        qdd, tau_j = flight_accelerations(self.model, self.data, q, v, joint_qdd, n_base)
        return qdd, np.concatenate((np.zeros(n_base), tau_j))
