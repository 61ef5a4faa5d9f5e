"""Contacts (a point in the sagittal plane or in 3-D, a rectangular sole) and their state.

A :class:`PointContact` at a frame of a floating model applies the ground's force
``(f_x, f_z)`` (world axes) at the frame's origin and, with ``moment=True``, a moment ``m_y``
about +y: the paper's "required toe torque" of an ideal contact. With ``axes="xyz"`` it is a 3-D
point contact, ``f = (f_x, f_y, f_z)``. A :class:`SurfaceContact` is a rectangular sole at a
frame: its force is the wrench ``(f, τ)`` at the frame's origin in the frame's own axes, and its
six acceleration rows hold the sole flat on the ground. A :class:`LineContact` is a segment: the
same without the moment about the line (five variables, five held rows). The acceleration rows
hold the point on the ground::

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

import math
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from .checks import gain
from .exceptions import InvalidInput
from .state import RobotState

_LWA = pin.LOCAL_WORLD_ALIGNED


class Contact:
    """What every contact shares: a frame, a name, the stabilization gains and reference.

    Attributes (set by the subclasses):
        force_rows: the rows of the frame's 6-D Jacobian (0-2 linear x, y, z; 3-5 angular)
            its force variables act through, in the order of the variables.
        motion_rows: the rows of that Jacobian its acceleration holds.
        local: True when those are the LOCAL Jacobian's rows (the frame's axes; its held
            acceleration the spatial one), False for LOCAL_WORLD_ALIGNED (world axes, the
            classical acceleration of the point).
        dim: force variables, ``len(force_rows)``.
    """

    force_rows: tuple[int, ...] = ()
    motion_rows: tuple[int, ...] = ()
    local = False

    def __init__(self, frame, name, kp, kd, reference):
        if not isinstance(frame, str) or not frame:
            raise InvalidInput("frame", frame, "a frame name")
        if name is not None and (not isinstance(name, str) or not name):
            raise InvalidInput("contact name", name, "a non-empty string")
        self.frame = frame
        self.name = name or frame
        self.kp, self.kd = kp, kd
        self.dim = len(self.force_rows)
        self.reference = None
        if reference is not None:
            self.set_reference(reference)

    @property
    def reference_axes(self) -> str:
        """The world axes of :attr:`reference`: one per linear motion row ("xz", "xyz")."""
        return "".join("xyz"[r] for r in self.motion_rows if r < 3)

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
        """Set the point the stabilization holds the contact at (:attr:`reference_axes`, [m])."""
        axes = self.reference_axes
        ref = np.asarray(reference, dtype=float)
        if ref.shape != (len(axes),) or not np.all(np.isfinite(ref)):
            raise InvalidInput(
                f"contact {self.name!r} reference", reference, f"finite ({', '.join(axes)}) [m]"
            )
        self.reference = ref


class PointContact(Contact):
    """A point contact at the origin of ``frame``: force (x, z), and a moment about +y if asked.

    Args:
        frame: the Pinocchio frame whose origin touches the ground.
        name: a label for results (default: the frame's name).
        moment: True for a contact that also gives a moment about +y (the ideal toe of the
            paper); False for a point contact (the passive toe: no moment). Planar only.
        kp [1/s^2], kd [1/s]: optional stabilization of the contact point towards
            :attr:`reference` (0: the acceleration rows are ``J_c q̈ + J̇_c q̇ = 0``).
        reference: the contact point's position ((x, z), or (x, y, z) in 3-D) [m]; None: where
            it is at the first update of the state.
        axes: "xz" (the sagittal plane: force and held acceleration along world x and z) or
            "xyz" (a 3-D point: ``f = (f_x, f_y, f_z)``, the point held in 3-D).

    Attributes:
        dim: force variables (2, or 3 with the moment or in 3-D).
    """

    def __init__(
        self,
        frame: str,
        name: str | None = None,
        moment: bool = False,
        kp: float = 0.0,
        kd: float = 0.0,
        reference: Sequence[float] | None = None,
        axes: str = "xz",
    ):
        if axes not in ("xz", "xyz"):
            raise InvalidInput("point contact axes", axes, '"xz" (planar) or "xyz" (3-D)')
        if not isinstance(moment, bool | np.bool_):
            raise InvalidInput("moment", moment, "True or False")
        if moment and axes != "xz":
            raise InvalidInput("moment", moment, 'False for a 3-D point (a moment: axes="xz")')
        self.axes = axes
        self.moment = bool(moment)
        self.motion_rows = (0, 2) if axes == "xz" else (0, 1, 2)
        self.force_rows = (0, 2, 4) if self.moment else self.motion_rows
        super().__init__(frame, name, kp, kd, reference)

    def __repr__(self) -> str:
        return (
            f"PointContact({self.frame!r}, name={self.name!r}, moment={self.moment}, "
            f"axes={self.axes!r})"
        )


class SurfaceContact(Contact):
    """A flat rectangular sole at ``frame``: the wrench at the frame's origin, the sole held.

    The frame is the sole's centre, its z axis the sole's normal (out of the ground), its x and
    y axes the rectangle's sides. The force variables are the wrench the ground applies,
    ``(f_x, f_y, f_z, τ_x, τ_y, τ_z)`` in the frame's own axes at its origin (so the friction
    cone, the CoP rectangle and the yaw bound are constant rows:
    :class:`~wbc.limits.SurfaceWrenchLimit`); the six acceleration rows hold the sole (its
    spatial acceleration, LOCAL, ``J q̈ + J̇ q̇ = a_des``, 0 with the default gains).

    Args:
        frame: the sole's frame (e.g. talos' ``left_sole_link``).
        length, width: the rectangle's sides along the frame's x and y [m], > 0.
        name: a label for results (default: the frame's name).
        kp [1/s^2], kd [1/s]: optional stabilization: ``-kp Rᵀ (p - p_ref) - kd v`` on the
            linear rows, ``-kd ω`` on the angular ones.
        reference: the sole centre's position (x, y, z) in the world [m]; None: where it is at
            the first update.
    """

    force_rows = (0, 1, 2, 3, 4, 5)
    motion_rows = (0, 1, 2, 3, 4, 5)
    local = True

    def __init__(
        self,
        frame: str,
        length: float,
        width: float,
        name: str | None = None,
        kp: float = 0.0,
        kd: float = 0.0,
        reference: Sequence[float] | None = None,
    ):
        for label, value in (("length", length), ("width", width)):
            if (
                isinstance(value, bool)
                or not isinstance(value, int | float | np.floating)
                or not math.isfinite(value)
                or value <= 0.0
            ):
                raise InvalidInput(f"sole {label}", value, "a finite size > 0 [m]")
        self.length, self.width = float(length), float(width)
        super().__init__(frame, name, kp, kd, reference)

    def corners(self) -> np.ndarray:
        """The sole's four corners in its frame, (4, 3) [m] (x, y, 0), counter-clockwise."""
        x, y = self.length / 2.0, self.width / 2.0
        return np.array([[x, y, 0.0], [-x, y, 0.0], [-x, -y, 0.0], [x, -y, 0.0]])

    def __repr__(self) -> str:
        return (
            f"SurfaceContact({self.frame!r}, length={self.length}, width={self.width}, "
            f"name={self.name!r})"
        )


class LineContact(Contact):
    """A segment of ``length`` along ``frame``'s x axis, centred at its origin (a foot's edge).

    The force variables are the wrench at the frame's origin in its own axes without the
    moment about the line, ``(f_x, f_y, f_z, τ_y, τ_z)``: a line cannot resist rolling about
    itself, and its acceleration rows hold everything but that rotation (LOCAL rows 0, 1, 2, 4,
    5). :class:`~wbc.limits.SurfaceWrenchLimit` bounds it as a sole of width 0: the CoP on the
    segment, friction and yaw; the wrenches it admits are those of two end-point forces inside
    their pyramids. The planar foot's toe and heel are such a segment's ends.

    Args:
        frame: the frame at the segment's centre, x along it and z the ground's normal.
        length: the segment's length [m], > 0.
        name, kp, kd, reference: as :class:`SurfaceContact`'s.
    """

    force_rows = (0, 1, 2, 4, 5)
    motion_rows = (0, 1, 2, 4, 5)
    local = True

    def __init__(
        self,
        frame: str,
        length: float,
        name: str | None = None,
        kp: float = 0.0,
        kd: float = 0.0,
        reference: Sequence[float] | None = None,
    ):
        if (
            isinstance(length, bool)
            or not isinstance(length, int | float | np.floating)
            or not math.isfinite(length)
            or length <= 0.0
        ):
            raise InvalidInput("line length", length, "a finite size > 0 [m]")
        self.length, self.width = float(length), 0.0
        super().__init__(frame, name, kp, kd, reference)

    def corners(self) -> np.ndarray:
        """The segment's two ends in its frame, (2, 3) [m]."""
        x = self.length / 2.0
        return np.array([[x, 0.0, 0.0], [-x, 0.0, 0.0]])

    def __repr__(self) -> str:
        return f"LineContact({self.frame!r}, length={self.length}, name={self.name!r})"


class ContactState(RobotState):
    """A robot state with point contacts: the terms of the inverse-dynamics QP at ``(q, v)``.

    The QP's variable is ``x = (q̈, f)``: ``nv`` accelerations then each contact's force
    variables (its :attr:`~Contact.force_rows`: ``f_x, f_z`` and, for a moment contact,
    ``m_y``; a sole's wrench), in the order of ``contacts``.

    Args:
        model: a floating-base model (the jumper's flight model).
        contacts: the :class:`Contact` objects (:class:`PointContact`,
            :class:`SurfaceContact`), names unique.
        unactuated: joints that carry no torque (default: the model's root joint, the floating
            base).

    Attributes (after :meth:`update`, besides :class:`RobotState`'s; buffers overwritten in
    place by the next update):
        n_x: variables, ``nv + nf``; nf: force variables.
        force_jacobian: (nf, nv) ``J_f``: the rows each force acts through.
        contact_jacobian: (n_c, nv) the contacts' held rows (each contact's
            :attr:`~Contact.motion_rows`; a planar point's (x, z)).
        contact_rhs: (n_c,) ``a_des - J̇_c q̇``.
        contact_position: contact name -> its position along its
            :attr:`~Contact.reference_axes` [m] (a view, updated in place).
        actuated: velocity indices of the actuated joints; unactuated_rows: the others.
        torque_map, torque_offset: ``τ = torque_map x + torque_offset`` (the actuated rows of
            ``M q̈ + h - J_fᵀ f``).
    """

    def __init__(
        self,
        model: pin.Model,
        contacts: Sequence[Contact],
        unactuated: Sequence[str] | None = None,
    ):
        if not isinstance(model, pin.Model):
            raise InvalidInput("model", type(model).__name__, "a pinocchio.Model")
        contacts = tuple(contacts)
        for c in contacts:
            if not isinstance(c, Contact):
                raise InvalidInput("contacts", c, "wbc.PointContact or wbc.SurfaceContact objects")
            if not model.existFrame(c.frame):
                from .tasks.frame import frame_hint

                raise InvalidInput("contact frame", c.frame, frame_hint(model))
        names = [c.name for c in contacts]
        if len(set(names)) != len(names):
            raise InvalidInput("contact names", names, "unique names")
        self.contacts = contacts
        self._frame_ids = [model.getFrameId(c.frame) for c in contacts]
        nv = model.nv
        if unactuated is None:
            unactuated = (model.names[1],)
        rows: list[int] = []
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
        n_c = sum(len(c.motion_rows) for c in contacts)
        self.contact_jacobian = np.zeros((n_c, nv))
        self.contact_rhs = np.zeros(n_c)
        self.contact_position = {c.name: np.zeros(len(c.reference_axes)) for c in contacts}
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
        row = crow = 0
        for contact, fid in zip(self.contacts, self._frame_ids, strict=True):
            pin.updateFramePlacement(model, kin, fid)
            frame = pin.LOCAL if contact.local else _LWA
            J = pin.getFrameJacobian(model, kin, fid, frame)
            if contact.local:  # the spatial acceleration, in the frame's axes
                acc = pin.getFrameAcceleration(model, kin, fid, frame).vector
            else:  # the classical acceleration of the point, world axes
                acc = pin.getFrameClassicalAcceleration(model, kin, fid, frame).vector
            vel = pin.getFrameVelocity(model, kin, fid, frame).vector
            pos = kin.oMf[fid].translation
            linear = [r for r in contact.motion_rows if r < 3]
            self.contact_position[contact.name][:] = pos[linear]
            for r in contact.force_rows:
                self.force_jacobian[row] = J[r]
                row += 1
            err = np.zeros(3)  # p - p_ref, in the rows' axes
            if contact.kp or contact.kd:
                if contact.reference is None:
                    contact.set_reference(pos[linear].copy())
                ref = pos.copy()
                ref[linear] = contact.reference
                err = pos - ref
                if contact.local:
                    err = kin.oMf[fid].rotation.T @ err
            for r in contact.motion_rows:
                self.contact_jacobian[crow] = J[r]
                desired = (-contact.kp * err[r] if r < 3 else 0.0) - contact.kd * vel[r]
                self.contact_rhs[crow] = desired - acc[r]
                crow += 1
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
