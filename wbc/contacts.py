"""Point contacts in the sagittal plane and the state that carries their terms.

A :class:`PointContact` at a frame of a floating model applies the ground's force
``(f_x, f_z)`` (world axes) at the frame's origin and, with ``moment=True``, a moment ``m_y``
about +y: the paper's "required toe torque" of an ideal contact. Its acceleration rows hold the
point on the ground::

    J_c q̈ + J̇_c q̇ = a_des,   a_des = -kp (p - p_ref) - kd ṗ   (0 with the default gains)

and the force enters the dynamics as ``M q̈ + h = Sᵀ τ + J_fᵀ f``, with ``J_f`` the rows of the
frame's world-aligned Jacobian that the force acts on (linear x, z; angular y for the moment).
The moment has no acceleration row: the foot can still rotate about the contact point (the
toe hinge), the moment is the torque the ground would have to give there.

:class:`ContactState` is a :class:`~wbc.state.RobotState` that also computes, at each
:meth:`~ContactState.update`, every contact's Jacobian, drift and position, and the variable
layout ``x = (q̈, f)`` of the inverse-dynamics QP (:class:`wbc.ContactQPController`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from .checks import gain
from .exceptions import InvalidInput
from .state import RobotState

_LWA = pin.LOCAL_WORLD_ALIGNED


class PointContact:
    """A point contact at the origin of ``frame``: force (x, z), and a moment about +y if asked.

    Args:
        frame: the Pinocchio frame whose origin touches the ground.
        name: a label for results (default: the frame's name).
        moment: True for a contact that also gives a moment about +y (the ideal toe of the
            paper); False for a point contact (the passive toe: no moment).
        kp [1/s^2], kd [1/s]: optional stabilization of the contact point towards
            :attr:`reference` (0: the acceleration rows are ``J_c q̈ + J̇_c q̇ = 0``).
        reference: the contact point's position (x, z) [m]; None: where it is at the first
            update of the state.

    Attributes:
        dim: force variables (2, or 3 with the moment).
    """

    def __init__(
        self,
        frame: str,
        name: str | None = None,
        moment: bool = False,
        kp: float = 0.0,
        kd: float = 0.0,
        reference: Sequence[float] | None = None,
    ):
        if not isinstance(frame, str) or not frame:
            raise InvalidInput("frame", frame, "a frame name")
        self.frame = frame
        self.name = name or frame
        self.moment = bool(moment)
        self.kp, self.kd = kp, kd
        self.dim = 3 if self.moment else 2
        self.reference = None
        if reference is not None:
            self.set_reference(reference)

    @property
    def kp(self) -> float:
        """Stabilization stiffness [1/s^2], >= 0 (checked where it is set)."""
        return self._kp

    @kp.setter
    def kp(self, value: float) -> None:
        self._kp = gain(f"contact {self.frame!r} kp", value)

    @property
    def kd(self) -> float:
        """Stabilization damping [1/s], >= 0."""
        return self._kd

    @kd.setter
    def kd(self, value: float) -> None:
        self._kd = gain(f"contact {self.frame!r} kd", value)

    def set_reference(self, reference: Sequence[float]) -> None:
        """Set the point the stabilization holds the contact at ((x, z) [m])."""
        ref = np.asarray(reference, dtype=float)
        if ref.shape != (2,) or not np.all(np.isfinite(ref)):
            raise InvalidInput(f"contact {self.name!r} reference", reference, "finite (x, z) [m]")
        self.reference = ref

    def __repr__(self) -> str:
        return f"PointContact({self.frame!r}, name={self.name!r}, moment={self.moment})"


class ContactState(RobotState):
    """A robot state with point contacts: the terms of the inverse-dynamics QP at ``(q, v)``.

    The QP's variable is ``x = (q̈, f)``: ``nv`` accelerations then each contact's force
    (``f_x, f_z`` and, for a moment contact, ``m_y``), in the order of ``contacts``.

    Args:
        model: a floating-base model (the jumper's flight model).
        contacts: the :class:`PointContact` objects, names unique.
        unactuated: joints that carry no torque (default: the model's root joint, the floating
            base).

    Attributes (after :meth:`update`, besides :class:`RobotState`'s; buffers overwritten in
    place by the next update):
        n_x: variables, ``nv + nf``; nf: force variables.
        force_jacobian: (nf, nv) ``J_f``: the rows each force acts through.
        contact_jacobian: (2 nc, nv) the contact points' (x, z) Jacobian (acceleration rows).
        contact_rhs: (2 nc,) ``a_des - J̇_c q̇``.
        contact_position: contact name -> its (x, z) [m] (a view, updated in place).
        actuated: velocity indices of the actuated joints; unactuated_rows: the others.
        torque_map, torque_offset: ``τ = torque_map x + torque_offset`` (the actuated rows of
            ``M q̈ + h - J_fᵀ f``).
    """

    def __init__(
        self,
        model: pin.Model,
        contacts: Sequence[PointContact],
        unactuated: Sequence[str] | None = None,
    ):
        if not isinstance(model, pin.Model):
            raise InvalidInput("model", type(model).__name__, "a pinocchio.Model")
        contacts = tuple(contacts)
        if not contacts:
            raise InvalidInput("contacts", contacts, "at least one PointContact")
        names = [c.name for c in contacts]
        for c in contacts:
            if not isinstance(c, PointContact):
                raise InvalidInput("contacts", c, "wbc.PointContact objects")
            if not model.existFrame(c.frame):
                frames = [f.name for f in model.frames]
                raise InvalidInput("contact frame", c.frame, f"a frame of the model {frames}")
        if len(set(names)) != len(names):
            raise InvalidInput("contact names", names, "unique names")
        self.contacts = contacts
        self._frame_ids = [model.getFrameId(c.frame) for c in contacts]
        nv = model.nv
        if unactuated is None:
            unactuated = (model.names[1],)
        rows = []
        for joint in unactuated:
            if not model.existJointName(joint) or joint == "universe":
                valid = list(model.names)[1:]
                raise InvalidInput("unactuated joint", joint, f"one of {valid}")
            j = model.joints[model.getJointId(joint)]
            rows.extend(range(j.idx_v, j.idx_v + j.nv))
        self.unactuated_rows = np.array(sorted(set(rows)), dtype=int)
        self.actuated = np.array([i for i in range(nv) if i not in set(rows)], dtype=int)
        self.nf = sum(c.dim for c in contacts)
        self.n_x = nv + self.nf
        self.force_slices = {}
        r = nv
        for c in contacts:
            self.force_slices[c.name] = slice(r, r + c.dim)
            r += c.dim
        self.force_jacobian = np.zeros((self.nf, nv))
        self.contact_jacobian = np.zeros((2 * len(contacts), nv))
        self.contact_rhs = np.zeros(2 * len(contacts))
        self._positions = np.zeros((len(contacts), 2))
        self.contact_position = {c.name: self._positions[k] for k, c in enumerate(contacts)}
        self.torque_map = np.zeros((len(self.actuated), self.n_x))
        self.torque_offset = np.zeros(len(self.actuated))
        self._kin = model.createData()  # second-order kinematics at zero q̈ (the drifts)
        self._J6 = np.zeros((6, nv))
        super().__init__(model)

    def update(self, q: np.ndarray, v: np.ndarray) -> ContactState:
        """Recompute the robot terms and every contact's Jacobian and drift; returns self."""
        super().update(q, v)
        model, kin = self.model, self._kin
        pin.forwardKinematics(model, kin, self.q, self.v, self._zero_v)
        pin.computeJointJacobians(model, kin, self.q)
        row = 0
        for k, (contact, fid) in enumerate(zip(self.contacts, self._frame_ids, strict=True)):
            pin.updateFramePlacement(model, kin, fid)
            J = pin.getFrameJacobian(model, kin, fid, _LWA)
            acc = pin.getFrameClassicalAcceleration(model, kin, fid, _LWA).linear
            vel = pin.getFrameVelocity(model, kin, fid, _LWA).linear
            pos = kin.oMf[fid].translation
            self._positions[k] = (pos[0], pos[2])
            self.contact_jacobian[2 * k] = J[0]
            self.contact_jacobian[2 * k + 1] = J[2]
            self.force_jacobian[row] = J[0]
            self.force_jacobian[row + 1] = J[2]
            if contact.moment:
                self.force_jacobian[row + 2] = J[4]
            row += contact.dim
            desired = np.zeros(2)
            if contact.kp or contact.kd:
                if contact.reference is None:
                    contact.set_reference(self._positions[k].copy())
                desired = -contact.kp * (self._positions[k] - contact.reference)
                desired -= contact.kd * np.array((vel[0], vel[2]))
            self.contact_rhs[2 * k] = desired[0] - acc[0]
            self.contact_rhs[2 * k + 1] = desired[1] - acc[2]
        a = self.actuated
        nv = model.nv
        self.torque_map[:, :nv] = self.mass_matrix[a]
        self.torque_map[:, nv:] = -self.force_jacobian[:, a].T
        self.torque_offset[:] = self.bias[a]
        return self

    def contact_index(self, name: str) -> int:
        """The position of the contact ``name`` in :attr:`contacts`."""
        for k, c in enumerate(self.contacts):
            if c.name == name:
                return k
        raise InvalidInput("contact", name, f"one of {[c.name for c in self.contacts]}")
