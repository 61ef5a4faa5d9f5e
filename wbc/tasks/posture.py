"""Joint posture task: PD towards a posture (flight, landing, regularization)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..checks import Gain, real
from ..exceptions import InvalidInput
from ..state import RobotState
from .base import Task, TaskRows


class PostureTask(Task):
    """``q̈_j = kp (q_ref,j - q_j) - kd q̇_j`` for each named 1-DoF joint j.

    The task's joints (:attr:`joints`, one row each, in the order given) are fixed at
    construction. :attr:`reference` stays a dict whose values may be changed between solves;
    they are read by joint name, so removing and re-inserting a key (which moves it to the end
    of the dict) changes nothing. Adding or removing a joint raises :class:`InvalidInput`
    at the next solve (the QP's rows are laid out for these joints).

    Args:
        reference: joint name -> reference angle [rad].
        kp [1/s^2], kd [1/s]: gains, >= 0.
    """

    engine_kind = "POSTURE"
    engine_fields = ("_kp", "_kd")

    constant_matrix = True

    kp = Gain("Position gain [1/s^2], >= 0 (checked where it is set).")
    kd = Gain("Velocity gain [1/s], >= 0.")

    def __init__(
        self,
        reference: Mapping[str, float],
        kp: float = 0.0,
        kd: float = 0.0,
        name: str = "posture",
    ):
        if not isinstance(reference, Mapping):
            raise InvalidInput(
                "reference",
                type(reference).__name__,
                "a dict joint name -> angle [rad] (for an array: "
                "PostureTask.from_configuration(model, q))",
            )
        if not reference:
            raise InvalidInput("reference", reference, "at least one joint name -> angle")
        self.reference = {
            k: real(f"reference[{k!r}]", v, "a finite angle [rad]") for k, v in reference.items()
        }
        self.joints = tuple(self.reference)
        self.kp = kp
        self.kd = kd
        self.name = name
        self.dim = len(self.reference)
        self._checked: tuple = tuple(self.reference.values())

    @classmethod
    def from_configuration(
        cls,
        model,
        q,
        joints=None,
        kp: float = 0.0,
        kd: float = 0.0,
        name: str = "posture",
    ) -> PostureTask:
        """The posture at a configuration array ``q`` (nq,) of ``model``.

        Args:
            joints: the joints held (default: every 1-DoF joint of the model, in model order;
                a free-flyer or any joint of more than one coordinate is left out).
            kp [1/s^2], kd [1/s]: gains, >= 0.

        Raises:
            InvalidInput: ``q`` of another size or not finite, an unknown joint or one of more
                than one degree of freedom.
        """
        arr = np.asarray(q, dtype=float) if not isinstance(q, str) else None
        if arr is None or arr.shape != (model.nq,) or not np.isfinite(arr).all():
            raise InvalidInput("q", q, f"a finite configuration of size nq = {model.nq}")
        names = list(model.names)
        if joints is None:
            joints = [names[j] for j in range(1, model.njoints) if model.joints[j].nq == 1]
        reference = {}
        for joint in joints:
            if joint not in names[1:] or model.joints[model.getJointId(joint)].nq != 1:
                raise InvalidInput("posture joint", joint, "a 1-DoF joint of the model")
            reference[joint] = float(arr[model.joints[model.getJointId(joint)].idx_q])
        return cls(reference, kp=kp, kd=kd, name=name)

    @property
    def reference_values(self) -> tuple[float, ...]:
        """The reference angles in :attr:`joints` order [rad].

        Raises:
            InvalidInput: :attr:`reference` no longer names exactly :attr:`joints`.
        """
        ref = self.reference
        try:
            values = tuple(map(ref.__getitem__, self.joints))
        except KeyError:
            values = ()
        if len(values) != len(ref) or len(values) != self.dim:
            raise InvalidInput(
                "reference",
                sorted(ref),
                f"the task's joints {list(self.joints)} (fixed at "
                "construction: build a new PostureTask for other joints)",
            )
        if values != self._checked:  # a value assigned into the dict: checked once, here
            for joint, value in zip(self.joints, values, strict=True):
                real(f"reference[{joint!r}]", value, "a finite angle [rad]")
            self._checked = values
        return values

    def rows(self, state: RobotState) -> TaskRows:
        """Return selection rows and the PD acceleration.

        Computed by the engine (``wbc._core``'s posture rows, the controllers' own), at the
        state's ``(q, v)``.
        """
        from ..backends.rows import engine_rows

        return engine_rows(self, state)


class CoordinateTask(Task):
    """``q̈_i = kp (ref - q_i) - kd q̇_i`` for one coordinate ``i`` of ``v`` (one row).

    For a direction whose position is one entry of ``q`` at the same index (``nq = nv`` up to
    it): the flight model's planar base ``(x_F, z_F, α)`` (index 0, 1, 2), which
    :class:`PostureTask` cannot name (it is one composite joint). With ``kp = kd = 0`` the row
    is ``q̈_i = 0``, constant (e.g. the foot held flat: ``α̈ = 0``).

    Args:
        index: the coordinate's index in ``v`` (and ``q``).
        reference: its reference [rad or m]; kp [1/s^2], kd [1/s]: gains, >= 0.
    """

    constant_matrix = True
    kp = Gain("Position gain [1/s^2], >= 0 (checked where it is set).")
    kd = Gain("Velocity gain [1/s], >= 0.")
    _kp: float  # the gains' values, where Gain stores them
    _kd: float

    def __init__(
        self,
        index: int,
        reference: float = 0.0,
        kp: float = 0.0,
        kd: float = 0.0,
        name: str | None = None,
    ):
        if not isinstance(index, int) or isinstance(index, bool) or index < 0:
            raise InvalidInput("index", index, "a coordinate index >= 0")
        self.index = index
        self.reference = real("reference", reference, "a finite position")
        self.kp, self.kd = kp, kd
        self.constant = self.kp == 0.0 and self.kd == 0.0
        self.name = name or f"coordinate_{index}"
        self.dim = 1
        self._A: tuple | None = None

    def rows(self, state: RobotState) -> TaskRows:
        """The selection row and the PD acceleration."""
        nv = state.model.nv
        if self.index >= nv or state.model.nq != nv:
            raise InvalidInput("index", self.index, f"a coordinate of a model with nq = nv = {nv}")
        if self._A is None or self._A[0] != nv:
            A = np.zeros((1, nv))
            A[0, self.index] = 1.0
            self._A = (nv, A)
        i = self.index
        b = self._kp * (self.reference - state.q[i]) - self._kd * state.v[i]
        return TaskRows(self._A[1], np.array([b]))
