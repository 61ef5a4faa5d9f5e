"""A robot state that updates Pinocchio's kinematics and dynamics once per control tick."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from .exceptions import InvalidInput

_CONSTANT_SUBSPACE_JOINTS = frozenset(
    "JointModel" + name
    for name in (
        "RX RY RZ RevoluteUnaligned RUBX RUBY RUBZ RevoluteUnboundedUnaligned "
        "PX PY PZ PrismaticUnaligned FreeFlyer Spherical Translation"
    ).split()
)
"""Joints whose motion subspace is constant in their own frame (zero bias ``c_J``): for a model
made only of these, ``Ȧ_G q̇`` is the rate of centroidal momentum at zero q̈."""


_F64 = np.dtype(np.float64)
_REAL = frozenset("iuf")
"""numpy dtype kinds of real numbers (int, unsigned, float): not bool (True is no angle),
complex, str or object."""


def real_arrays(q, v) -> tuple[np.ndarray, np.ndarray]:
    """``(q, v)`` as arrays of real numbers, or :class:`InvalidInput` naming the one that is not.

    The one check of a state's element type, for the Python state and the engine alike (the
    engine's arrays convert anything numpy can cast, complex and bool included, in silence).
    float64 arrays (every tick of the simulator) pass as they are; anything else (lists, bool,
    str, object, complex) is checked before it is converted.
    """
    if type(q) is np.ndarray and q.dtype is _F64 and type(v) is np.ndarray and v.dtype is _F64:
        return q, v
    q, v = np.asarray(q), np.asarray(v)
    for name, arr in (("q", q), ("v", v)):
        if arr.dtype.kind not in _REAL:
            raise InvalidInput(name, f"an array of {arr.dtype}", "an array of real numbers")
    return q, v


class RobotState:
    """Model, own ``data`` and the current ``(q, v)``; every task of one tick reads from it.

    :meth:`update` makes one Pinocchio call, ``computeAllTerms``: forward kinematics, the joint
    Jacobians, the COM, its velocity and Jacobian, the centroidal map ``A_G`` and its time
    derivative, the joint-space inertia ``H`` (CRBA, both triangles) and the bias ``C + g``
    (Eq. 18). The COM Jacobian is ``A_G``'s linear rows over the mass, the COM drift ``J̇ q̇``
    (Eq. 4, 5) is the centroidal drift's linear rows over the mass (the rate of linear momentum
    is ``m c̈``). The centroidal drift is ``Ȧ_G q̇``, or, on models with a joint whose motion
    subspace moves (the flight model's composite planar base), one more call,
    ``computeCentroidalMomentumTimeVariation`` at zero q̈.

    Attributes (valid after :meth:`update`, until the next one: every array below except q
    and v is the same object at every tick, a view into :attr:`data` or a buffer of the state,
    overwritten in place by the next :meth:`update`; copy one to keep it past the tick):
        q, v: configuration and velocity (copies of the arguments).
        mass: total mass [kg].
        gravity: magnitude of gravity [m/s^2].
        com: COM position, world [m]; com_velocity [m/s].
        com_jacobian: (3, nv) COM Jacobian, world.
        com_drift: (3,) COM acceleration at zero q̈, ``J̇ q̇`` [m/s^2].
        centroidal_map: (6, nv) ``A_G`` (linear rows 0-2, angular rows 3-5, at the COM).
        centroidal_drift: (6,) ``Ȧ_G q̇`` (rate of centroidal momentum at zero q̈).
        centroidal_momentum: (6,) ``h_G = A_G q̇`` (linear, angular).
        mass_matrix: (nv, nv) ``H(q)`` (symmetric).
        bias: (nv,) ``C(q, q̇) + g(q)``.
    """

    def __init__(self, model: pin.Model):
        if not isinstance(model, pin.Model):
            raise InvalidInput("model", type(model).__name__, "a pinocchio.Model")
        self.model = model
        self.data = model.createData()
        self.mass = float(pin.computeTotalMass(model))
        self.gravity = float(np.linalg.norm(model.gravity.linear))
        self._shapes = ((model.nq,), (model.nv,))
        self._zero_v = np.zeros(model.nv)
        self._probe_q = np.full(model.nq, 1e-300)
        self._probe_v = np.full(model.nv, 1e-300)
        # composite (e.g. the planar flight base) and other joints with a bias c_J: Ȧ_G q̇
        # misses it, so take the drift from the centroidal dynamics at zero q̈ instead
        self._drift_from_dag = all(
            j.shortname() in _CONSTANT_SUBSPACE_JOINTS for j in model.joints[1:]
        )
        data = self.data
        # Views into data, bound once: Pinocchio writes its results in place, so after each
        # computeAllTerms these arrays hold the new values (no attribute fetch, no copy).
        self.mass_matrix = data.M  # computeAllTerms fills both triangles
        self.bias = data.nle
        self.centroidal_map = data.Ag
        self.com_jacobian = data.Jcom  # = A_G[:3] / m
        self.centroidal_momentum = data.hg.vector
        self.com = data.com[0]
        self.com_velocity = data.vcom[0]
        self._dAg = data.dAg
        self._dhg = data.dhg.vector
        # derived quantities, in buffers this state owns
        self.centroidal_drift = np.zeros(6)
        self.com_drift = np.zeros(3)
        self._drift_linear = self.centroidal_drift[:3]
        self._inv_mass = 1.0 / self.mass
        self.q = pin.neutral(model)
        self.v = np.zeros(model.nv)
        self.update(self.q, self.v)

    def update(self, q: np.ndarray, v: np.ndarray) -> RobotState:
        """Recompute every quantity at ``(q, v)``; returns self.

        Raises:
            InvalidInput: wrong shapes, or a NaN or infinite entry.
        """
        model, data = self.model, self.data
        q, v = real_arrays(q, v)
        q = np.array(q, dtype=float)
        v = np.array(v, dtype=float)
        if (q.shape, v.shape) != self._shapes:
            raise InvalidInput(
                "state", f"q{q.shape}, v{v.shape}", f"q ({model.nq},) and v ({model.nv},)"
            )
        # x . (1e-300, ...) is finite for every finite x (no overflow: |x| <= 1.8e308) and inf
        # or NaN for ±inf and NaN: one dot product per vector, and no floating-point warning
        # (x * 0 raised "invalid value" for an infinity; only a vector holding both +inf and
        # -inf still does)
        if not (math.isfinite(q.dot(self._probe_q)) and math.isfinite(v.dot(self._probe_v))):
            bad = "q" if not np.all(np.isfinite(q)) else "v"
            raise InvalidInput(bad, (q if bad == "q" else v).tolist(), "finite values")
        self.q = q
        self.v = v
        pin.computeAllTerms(model, data, q, v)
        if self._drift_from_dag:
            np.matmul(self._dAg, v, out=self.centroidal_drift)
        else:
            pin.computeCentroidalMomentumTimeVariation(model, data, q, v, self._zero_v)
            self.centroidal_drift[:] = self._dhg
        np.multiply(self._drift_linear, self._inv_mass, out=self.com_drift)
        return self

    def velocity_index(self, joint_name: str) -> int:
        """Index in ``v`` of a 1-DoF joint.

        Raises:
            UnknownJoint: no such joint, or not a 1-DoF one (``universe``, the flight model's
                planar base); the valid names are listed.
        """
        from .exceptions import UnknownJoint

        model = self.model
        names = [n for i, n in enumerate(model.names) if i > 0 and model.joints[i].nv == 1]
        if joint_name not in names:
            raise UnknownJoint(joint_name, names)
        return model.joints[model.getJointId(joint_name)].idx_v
