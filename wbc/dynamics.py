"""Torques (Eq. 18) in stance and in flight, ground reaction, and the three ZMP computations."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .checks import real, vector
from .exceptions import InvalidInput


def _checked(model, data, q, v, qdd):
    """The arguments of a dynamics helper, checked: a model, its data, finite (q, v, q̈)."""
    if not isinstance(model, pin.Model):
        raise InvalidInput("model", type(model).__name__, "a pinocchio.Model")
    if not isinstance(data, pin.Data) or len(data.oMi) != model.njoints:
        raise InvalidInput("data", type(data).__name__, "the model's pinocchio.Data")
    return vector("q", q, model.nq), vector("v", v, model.nv), vector("qdd", qdd, model.nv)


def stance_torques(model: pin.Model, data: pin.Data, q, v, qdd) -> np.ndarray:
    """Eq. 18: ``τ = H(q) q̈ + C(q, q̇) + g(q)`` (Pinocchio's RNEA) [N·m].

    On the stance model ``τ[0]`` is the virtual toe torque: the torque the ground would have to
    supply at F (about +y).
    """
    return pin.rnea(model, data, *_checked(model, data, q, v, qdd)).copy()


def ground_reaction(model: pin.Model, data: pin.Data, q, v, qdd) -> tuple[np.ndarray, float]:
    """Stance: the ground's force on the foot at F (world x, z) [N] and the toe torque [N·m].

    From the stance inverse dynamics: the spatial force transmitted by the toe hinge (RNEA's
    ``data.f[1]``, moved to the world frame with ``data.liMi[1]``, which RNEA updates), and
    the hinge's torque ``τ_α``.
    """
    tau = pin.rnea(model, data, *_checked(model, data, q, v, qdd))
    force = data.liMi[1].act(data.f[1])  # joint 1 hangs from the world: liMi = oMi (RNEA sets it)
    return np.array([force.linear[0], force.linear[2]]), float(tau[0])


class GroundReaction:
    """:func:`ground_reaction` bound to one stance model and data, for a loop that calls it often.

    The views of the toe hinge's transmitted force and of its placement are taken once: RNEA
    overwrites them in place, so each call is one RNEA and a 3x3 product.
    """

    def __init__(self, model: pin.Model, data: pin.Data):
        self.model, self.data = model, data
        self._force = data.f[1].vector
        self._rotation = data.liMi[1].rotation

    def __call__(self, q, v, qdd) -> tuple[np.ndarray, float]:
        """Return ``(force [x, z] [N], toe torque [N·m])`` at the state and accelerations."""
        tau = pin.rnea(self.model, self.data, q, v, qdd)
        force = self._rotation @ self._force[:3]  # world-aligned linear part of data.f[1]
        return force[::2], float(tau[0])


def zmp_from_segments(
    model: pin.Model, data: pin.Data, q, v, qdd, ground_height: float = 0.0
) -> float:
    """ZMP x by Eq. 2 with Eq. 3: sums over the segments' COM motion and their own rotation [m].

    Each body's COM acceleration is the classical acceleration of that point; Eq. 3's torque
    term is ``I_i ω̇_i + ω_i × I_i ω_i`` (y component; about +y its sign in Eq. 2 is minus).
    """
    q, v, qdd = _checked(model, data, q, v, qdd)
    ground_height = real("ground_height", ground_height)
    pin.forwardKinematics(model, data, q, v, qdd)
    g = float(np.linalg.norm(model.gravity.linear))
    num = 0.0
    den = 0.0
    for i in range(1, model.njoints):
        inertia = model.inertias[i]
        m = inertia.mass
        if m == 0.0:
            continue
        oMi = data.oMi[i]
        c_local = inertia.lever
        vel = data.v[i]
        acc = data.a[i]
        w = vel.angular
        a_point = (
            acc.linear
            + np.cross(acc.angular, c_local)
            + np.cross(w, vel.linear + np.cross(w, c_local))
        )
        a_world = oMi.rotation @ a_point
        x_world = oMi.act(c_local)
        inertia_local = inertia.inertia
        torque_local = inertia_local @ acc.angular + np.cross(w, inertia_local @ w)
        torque_world = oMi.rotation @ torque_local
        num += m * x_world[0] * (a_world[2] + g)
        num -= m * (x_world[2] - ground_height) * a_world[0]
        num -= torque_world[1]
        den += m * (a_world[2] + g)
    return num / den


def zmp_from_centroidal(
    model: pin.Model, data: pin.Data, q, v, qdd, ground_height: float = 0.0
) -> float:
    """ZMP x from the centroidal dynamics: ``(m g c_x - L̇_O,y) / (ṗ_z + m g)`` [m]."""
    q, v, qdd = _checked(model, data, q, v, qdd)
    ground_height = real("ground_height", ground_height)
    pin.computeCentroidalMomentumTimeVariation(model, data, q, v, qdd)
    m = pin.computeTotalMass(model)
    g = float(np.linalg.norm(model.gravity.linear))
    c = data.com[0]
    dh = data.dhg
    zc = c[2] - ground_height
    ldot_o_y = dh.angular[1] + zc * dh.linear[0] - c[0] * dh.linear[2]
    return (m * g * c[0] - ldot_o_y) / (dh.linear[2] + m * g)


def zmp_from_toe_torque(model: pin.Model, data: pin.Data, q, v, qdd) -> float:
    """Stance ZMP x from the inverse dynamics: ``x_F - τ_α / F_z`` [m]."""
    grf, toe_torque = ground_reaction(model, data, q, v, qdd)
    x_f = model.jointPlacements[1].translation[0]
    return x_f - toe_torque / grf[1]
