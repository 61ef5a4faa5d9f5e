"""Frame task: a frame's pose, position or orientation, PD on the Lie group (rows in the engine)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
import pinocchio as pin

from ..checks import Gain, real
from ..exceptions import InvalidInput
from ..state import RobotState
from .base import Task, TaskRows

_MODES = {"pose": 0, "position": 1, "orientation": 2}


class FrameTask(Task):
    """A frame's acceleration: ``J q̈ = a_des - J̇ q̇``, with a PD law on SE(3) or SO(3).

    Three modes, as TSID's ``TaskSE3Equality`` and pink's ``FrameTask`` (split):

    - ``"pose"`` (6 rows, the frame's LOCAL axes, TSID's law): the error is
      ``e = log6(M_ref⁻¹ M)`` (m, rad), and ``a_des = a_ref - kp e - kd (v - v_ref)`` on the
      frame's spatial velocity ``v`` and acceleration (``J``, ``J̇ q̇``: LOCAL);
    - ``"position"`` (world axes): ``p̈_des = p̈_ref + kp (p_ref - p) + kd (ṗ_ref - ṗ)`` on the
      frame origin's classical acceleration (LOCAL_WORLD_ALIGNED);
    - ``"orientation"`` (world axes): ``e = log3(R R_refᵀ)`` and
      ``ω̇_des = ω̇_ref - kp e + kd (ω_ref - ω)``.

    ``axes`` keeps a subset of the rows ("xyz" for position or orientation; for the pose, a
    subset of ``"xyz"`` keeps those linear rows and all three angular rows is not offered: the
    pose has six). References: :meth:`set_reference` (a ``pin.SE3``, or a position (3,) or a
    rotation (3, 3) for the other modes) with its velocity and acceleration (6,: linear, angular,
    world axes; the pose mode turns them into the frame's axes), or a function of time
    (:meth:`follow`, evaluated by :meth:`at_time`).

    Args:
        frame: a Pinocchio frame name (checked when the controller is built).
        mode: "pose", "position" or "orientation".
        axes: the rows kept (position or orientation: a subset of "xyz"; default all).
        kp [1/s^2]: stiffness, default 100 (TSID's demos' 10-100 for feet and hands).
        kd [1/s]: damping, default ``2 sqrt(kp)`` (critically damped).
        name: a label (default ``frame_<frame>``).
    """

    engine_kind = "FRAME"
    engine_fields = ("_kp", "_kd")
    engine_array = "_reference_values"

    kp = Gain("Stiffness [1/s^2], >= 0.")
    kd = Gain("Damping [1/s], >= 0.")

    def __init__(
        self,
        frame: str,
        mode: str = "pose",
        axes: str | None = None,
        kp: float = 100.0,
        kd: float | None = None,
        name: str | None = None,
    ):
        if not isinstance(frame, str) or not frame:
            raise InvalidInput("frame", frame, "a frame name")
        if not isinstance(mode, str) or mode not in _MODES:
            raise InvalidInput("frame task mode", mode, f"one of {sorted(_MODES)}")
        if mode == "pose":
            if axes not in (None, "xyz"):
                raise InvalidInput("pose task axes", axes, 'None (all six rows) or "xyz"')
            rows: tuple[int, ...] = (0, 1, 2, 3, 4, 5)
        else:
            axes = "xyz" if axes is None else axes
            if (
                not isinstance(axes, str)
                or not axes
                or len(set(axes)) != len(axes)
                or any(a not in "xyz" for a in axes)
            ):
                raise InvalidInput(f"{mode} task axes", axes, 'distinct letters of "xyz"')
            rows = tuple("xyz".index(a) for a in axes)
        self._frame, self._mode, self._rows = frame, mode, rows
        self.kp = kp
        self.kd = 2.0 * math.sqrt(self.kp) if kd is None else kd
        self.name = name or f"frame_{frame}"
        self.dim = len(rows)
        self._reference_values = np.zeros(24)  # p (3), R (9, row-major), v (6), a (6)
        self._reference_values[3:12] = np.eye(3).ravel()
        self._trajectory: Callable | None = None

    @property
    def frame(self) -> str:
        """The frame (read-only: the engine's rows are built for it)."""
        return self._frame

    @property
    def mode(self) -> str:
        """The mode: "pose", "position" or "orientation" (read-only)."""
        return self._mode

    @property
    def axes(self) -> tuple[int, ...]:
        """The rows kept, indices into the mode's 6 (pose) or 3 rows (read-only)."""
        return self._rows

    @property
    def reference_values(self) -> np.ndarray:
        """The engine's parameters: position (3), rotation (9, row-major), velocity, acc. (6, 6)."""
        return self._reference_values

    @property
    def reference(self) -> pin.SE3:
        """The reference pose (a copy)."""
        r = self._reference_values
        return pin.SE3(r[3:12].reshape(3, 3).copy(), r[0:3].copy())

    def set_reference(
        self,
        target,
        velocity: Sequence[float] | None = None,
        acceleration: Sequence[float] | None = None,
    ) -> None:
        """Set the reference: a ``pin.SE3``; or a position (3,) [m]; or a rotation (3, 3).

        A position leaves the reference rotation as it is and a rotation the position (the
        other mode's rows ignore them). ``velocity``, ``acceleration``: (6,) linear then angular,
        world axes [m/s, rad/s; m/s^2, rad/s^2] (default 0).
        """
        values = self._reference_values.copy()
        if isinstance(target, pin.SE3):
            values[0:3] = target.translation
            values[3:12] = _rotation(target.rotation).ravel()
        else:
            arr = np.asarray(target, dtype=float) if _numeric(target) else None
            if arr is not None and arr.shape == (3,) and np.isfinite(arr).all():
                values[0:3] = arr
            elif arr is not None and arr.shape == (3, 3):
                values[3:12] = _rotation(arr).ravel()
            else:
                raise InvalidInput(
                    f"task {self.name!r} reference", target, "a pin.SE3, a position (3,) or (3, 3)"
                )
        for label, value, start in (("velocity", velocity, 12), ("acceleration", acceleration, 18)):
            if value is None:
                values[start : start + 6] = 0.0
                continue
            arr = np.asarray(value, dtype=float) if _numeric(value) else None
            if arr is None or arr.shape != (6,) or not np.isfinite(arr).all():
                raise InvalidInput(f"task {self.name!r} reference {label}", value, "finite (6,)")
            values[start : start + 6] = arr
        self._reference_values = values

    def follow(self, trajectory: Callable[[float], tuple] | None) -> None:
        """Take the reference from ``trajectory(t) -> (target, velocity, acceleration)``.

        Evaluated by :meth:`at_time` (None: keep the last reference).
        """
        if trajectory is not None and not callable(trajectory):
            raise InvalidInput(f"task {self.name!r} trajectory", trajectory, "a callable of t")
        self._trajectory = trajectory

    def at_time(self, t: float) -> None:
        """Set the reference to the trajectory's at time ``t`` [s] (nothing without one)."""
        t = real("time t", t, "a finite time [s]")
        if self._trajectory is not None:
            target, velocity, acceleration = self._trajectory(t)
            self.set_reference(target, velocity, acceleration)

    def bind(self, state: RobotState) -> None:
        """Check the frame is the model's (a controller calls this when it is built).

        Raises:
            InvalidInput: the model has no such frame (a few of its frames are named).
        """
        if not state.model.existFrame(self._frame):
            raise InvalidInput(f"task {self.name!r} frame", self._frame, frame_hint(state.model))

    def hold(self, state: RobotState) -> None:
        """Set the reference to where the frame is at ``state``, at rest."""
        self.bind(state)
        model, data = state.model, state.data
        fid = model.getFrameId(self._frame)
        pin.updateFramePlacement(model, data, fid)
        self.set_reference(data.oMf[fid])

    def rows(self, state: RobotState) -> TaskRows:
        """``(J[axes], a_des[axes] - (J̇ q̇)[axes])`` at the state, computed by the engine."""
        from ..backends.rows import engine_rows

        return engine_rows(self, state)

    def error(self, state: RobotState) -> np.ndarray:
        """The PD law's error: ``log6(M_ref⁻¹ M)``, ``p - p_ref`` or ``log3(R R_refᵀ)``."""
        model, data = state.model, state.data
        fid = model.getFrameId(self._frame)
        pin.updateFramePlacement(model, data, fid)
        M, ref = data.oMf[fid], self.reference
        if self._mode == "pose":
            return pin.log6(ref.actInv(M)).vector
        if self._mode == "position":
            return (M.translation - ref.translation)[list(self._rows)]
        return pin.log3(M.rotation @ ref.rotation.T)[list(self._rows)]


def frame_hint(model) -> str:
    """What a frame name should be: a frame of the model (its count, a few names)."""
    names = [f.name for f in model.frames][1:]
    shown = ", ".join(names[:8]) + (", ..." if len(names) > 8 else "")
    return f"a frame of the model ({len(names)} frames: {shown})"


def _numeric(value) -> bool:
    try:
        np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return False
    return not isinstance(value, str | bytes | bool)


def _rotation(R) -> np.ndarray:
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3) or not np.isfinite(R).all():
        raise InvalidInput("reference rotation", R, "a finite (3, 3) rotation")
    if np.abs(R.T @ R - np.eye(3)).max() > 1e-9 or np.linalg.det(R) < 0.0:
        raise InvalidInput("reference rotation", R.tolist(), "a rotation matrix (RᵀR = I, det 1)")
    return R
