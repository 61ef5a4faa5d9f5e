"""COM tasks (Eq. 4 and 5): the COM's acceleration along world axes, from its Jacobian and drift."""

from __future__ import annotations

import numpy as np

from ..checks import Gain, real
from ..exceptions import InvalidInput
from ..state import RobotState
from .base import Task, TaskRows

_AXES = {"x": 0, "y": 1, "z": 2}


class ComTask(Task):
    """COM acceleration along world axes: ``J_c[axes] q̈ = c̈_des - J̇_c[axes] q̇``.

    Eq. 4 (axis x) and Eq. 5 (axis z, the paper's vertical y): ``c̈ = k q̈ + d`` with ``k`` the
    rows of Pinocchio's COM Jacobian and ``d`` the drift ``J̇ q̇`` (COM acceleration at q̈ = 0).
    The desired acceleration, per axis, is the feed-forward plus optional PD feedback::

        c̈_des = acceleration + kp (position - c) + kd (velocity - ċ)

    The default ``kp = kd = 0`` is the paper's pure feed-forward. One task has a row per axis
    named, in the order named (``ComTask("xyz")``: a humanoid's COM, three rows); the gains are
    shared by its axes.

    Args:
        axis: "x", "y" or "z" (world), or several of them, each once ("xz", "xyz").
        acceleration: feed-forward COM acceleration [m/s^2].
        position, velocity: references for the feedback [m], [m/s].
        kp [1/s^2], kd [1/s]: feedback gains, >= 0.
        name: the task's label (default ``com_<axis>``).

    The references are numbers for one axis; for several, a number (the same on each) or one
    value per axis, and they read back as arrays.
    """

    engine_kind = "COM"
    engine_fields = ("_kp", "_kd")
    engine_array = "_values"  # per axis: accelerations, positions, velocities

    kp = Gain("Position gain [1/s^2], >= 0 (checked where it is set).")
    kd = Gain("Velocity gain [1/s], >= 0.")
    _kp: float  # the gains' values, where Gain stores them
    _kd: float

    def __init__(
        self,
        axis: str,
        acceleration=0.0,
        position=0.0,
        velocity=0.0,
        kp: float = 0.0,
        kd: float = 0.0,
        name: str | None = None,
    ):
        if (
            not isinstance(axis, str)
            or not axis
            or any(a not in _AXES for a in axis)
            or len(set(axis)) != len(axis)
        ):
            raise InvalidInput("axis", axis, f"one or more of {sorted(_AXES)}, each once")
        self._axis = axis
        self.axes = tuple(_AXES[a] for a in axis)
        self._i = self.axes[0]  # one axis's index (desired_acceleration, each tick)
        self.dim = len(axis)
        self.kp = kp
        self.kd = kd
        self._values = np.zeros(3 * self.dim)
        self._set(1, "position", position)
        self._set(2, "velocity", velocity)
        self._set(0, "acceleration", acceleration)
        self.name = name or f"com_{axis}"

    @property
    def axis(self) -> str:
        """The world axes, as given (read-only: the rows and the engine are built for them)."""
        return self._axis

    def _set(self, block: int, what: str, value) -> None:
        """Check ``value`` (a number, or one per axis) and store it in its block of values."""
        d = self.dim
        if d == 1:  # each tick's path (a push-off's profile): one checked number
            if type(value) is float and value - value == 0.0:  # a finite float, as real's
                self._values[block] = value
            else:
                self._values[block] = real(f"com_{self._axis} reference {what}", value)
            return
        label = f"com_{self._axis} reference {what}"
        if not isinstance(value, int | float | np.floating | np.integer):
            arr = np.asarray(value) if not isinstance(value, np.ndarray) else value
            if arr.shape != (d,) or arr.dtype.kind not in "iuf":
                raise InvalidInput(label, value, f"a number or {d} numbers (one per axis)")
            for k in range(d):
                real(f"{label}[{k}]", arr[k])
            checked = [float(x) for x in arr]
        else:
            checked = [real(label, value)] * d
        self._values[block * d : (block + 1) * d] = checked

    def _get(self, block: int):
        d = self.dim
        if d == 1:
            return self._values.item(block)
        return self._values[block * d : (block + 1) * d].copy()

    def _checked(self, block: int) -> list[float]:
        """One block of the values, as the engine's slow read takes them.

        A bad private array (set past the setters) is a named error here.
        """
        d, values = self.dim, self._values
        if not isinstance(values, np.ndarray) or values.shape != (3 * d,):
            raise InvalidInput(f"task {self.name!r} values", values, f"a float array of {3 * d}")
        return values[block * d : (block + 1) * d].tolist()

    def set_reference(self, acceleration, position=None, velocity=None) -> None:
        """Set the feed-forward acceleration [m/s^2] and, optionally, position and velocity."""
        if position is not None:
            self._set(1, "position", position)
        if velocity is not None:
            self._set(2, "velocity", velocity)
        self._set(0, "acceleration", acceleration)

    # the references and gains are validated where they are set, also as attributes (a bad
    # value never reaches the QP): read-write properties over checked values
    @property
    def acceleration(self):
        """Feed-forward COM acceleration [m/s^2] (an array for several axes)."""
        return self._get(0)

    @acceleration.setter
    def acceleration(self, value) -> None:
        self._set(0, "acceleration", value)

    @property
    def position(self):
        """COM position reference of the feedback [m]."""
        return self._get(1)

    @position.setter
    def position(self, value) -> None:
        self._set(1, "position", value)

    @property
    def velocity(self):
        """COM velocity reference of the feedback [m/s]."""
        return self._get(2)

    @velocity.setter
    def velocity(self, value) -> None:
        self._set(2, "velocity", value)

    # the engine's parameter names (wbc._core.parameter_names), read where its fast read of
    # the fields cannot be used
    @property
    def acceleration_values(self) -> list[float]:
        """The feed-forward accelerations, one per axis."""
        return self._checked(0)

    @property
    def position_values(self) -> list[float]:
        """The position references, one per axis."""
        return self._checked(1)

    @property
    def velocity_values(self) -> list[float]:
        """The velocity references, one per axis."""
        return self._checked(2)

    def desired_acceleration(self, state: RobotState):
        """Return ``c̈_des`` [m/s^2] at the state (feed-forward plus feedback; per axis).

        The closed forms' input (Eq. 11, 17), written here in Python on purpose: the closed
        forms are the paper's own derivation, the engine's independent check. The QPs take
        the same law from the engine's COM rows (:meth:`rows`).
        """
        d, c, vc = self.dim, state.com, state.com_velocity
        if d == 1:  # the closed forms' path, each tick: Python floats (the same doubles)
            i = self._i
            a, p, v = self._values.tolist()
            return a + self._kp * (p - c.item(i)) + self._kd * (v - vc.item(i))
        refs = self._values
        out = [
            refs[k] + self._kp * (refs[d + k] - c[i]) + self._kd * (refs[2 * d + k] - vc[i])
            for k, i in enumerate(self.axes)
        ]
        return np.array(out)

    def rows(self, state: RobotState) -> TaskRows:
        """Return ``(J_c[axes], c̈_des - drift[axes])``.

        Computed by the engine (``wbc._core``'s COM rows, the controllers' own), at the state's
        ``(q, v)``.
        """
        from ..backends.rows import engine_rows

        return engine_rows(self, state)
