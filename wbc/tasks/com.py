"""COM tasks (Eq. 4 and 5): a COM coordinate's acceleration, from the COM Jacobian and drift."""

from __future__ import annotations

from ..checks import Gain, real
from ..exceptions import InvalidInput
from ..state import RobotState
from .base import Task, TaskRows

_AXES = {"x": 0, "y": 1, "z": 2}


class ComTask(Task):
    """COM acceleration along one world axis: ``J_c[axis] q̈ = c̈_des - J̇_c q̇``.

    Eq. 4 (axis x) and Eq. 5 (axis z, the paper's vertical y): ``c̈ = k q̈ + d`` with ``k`` the
    row of Pinocchio's COM Jacobian and ``d`` the drift ``J̇ q̇`` (COM acceleration at q̈ = 0).
    The desired acceleration is the feed-forward plus optional PD feedback::

        c̈_des = acceleration + kp (position - c) + kd (velocity - ċ)

    The default ``kp = kd = 0`` is the paper's pure feed-forward.

    Args:
        axis: "x", "y" or "z" (world).
        acceleration: feed-forward COM acceleration [m/s^2].
        position, velocity: references for the feedback [m], [m/s].
        kp [1/s^2], kd [1/s]: feedback gains, >= 0.
    """

    engine_kind = "COM"
    engine_fields = ("_acceleration", "_position", "_velocity", "_kp", "_kd")

    kp = Gain("Position gain [1/s^2], >= 0 (checked where it is set).")
    kd = Gain("Velocity gain [1/s], >= 0.")
    _kp: float  # the gains' values, where Gain stores them
    _kd: float

    def __init__(
        self,
        axis: str,
        acceleration: float = 0.0,
        position: float = 0.0,
        velocity: float = 0.0,
        kp: float = 0.0,
        kd: float = 0.0,
        name: str | None = None,
    ):
        if not isinstance(axis, str) or axis not in _AXES:
            raise InvalidInput("axis", axis, f"one of {sorted(_AXES)}")
        self._axis = axis
        self._i = _AXES[axis]
        self.kp = kp
        self.kd = kd
        self._position = real(f"com_{axis} reference position", position)  # None: no value
        self._velocity = real(f"com_{axis} reference velocity", velocity)
        self.set_reference(acceleration)
        self.name = name or f"com_{axis}"
        self.dim = 1

    @property
    def axis(self) -> str:
        """The world axis (read-only: the rows and the compiled backend are built for it)."""
        return self._axis

    def set_reference(
        self, acceleration: float, position: float | None = None, velocity: float | None = None
    ) -> None:
        """Set the feed-forward acceleration [m/s^2] and, optionally, position and velocity."""
        label = f"com_{self._axis} reference"
        acceleration = real(f"{label} acceleration", acceleration)
        if position is not None:
            self._position = real(f"{label} position", position)
        if velocity is not None:
            self._velocity = real(f"{label} velocity", velocity)
        self._acceleration = acceleration

    # the references and gains are validated where they are set, also as attributes (a bad
    # value never reaches the QP): read-write properties over checked fields
    @property
    def acceleration(self) -> float:
        """Feed-forward COM acceleration [m/s^2]."""
        return self._acceleration

    @acceleration.setter
    def acceleration(self, value: float) -> None:
        self._acceleration = real(f"com_{self._axis} reference acceleration", value)

    @property
    def position(self) -> float:
        """COM position reference of the feedback [m]."""
        return self._position

    @position.setter
    def position(self, value: float) -> None:
        self._position = real(f"com_{self._axis} reference position", value)

    @property
    def velocity(self) -> float:
        """COM velocity reference of the feedback [m/s]."""
        return self._velocity

    @velocity.setter
    def velocity(self, value: float) -> None:
        self._velocity = real(f"com_{self._axis} reference velocity", value)

    def desired_acceleration(self, state: RobotState) -> float:
        """Return ``c̈_des`` [m/s^2] at the state (feed-forward plus feedback).

        The closed forms' input (Eq. 11, 17), written here in Python on purpose: the closed
        forms are the paper's own derivation, the engine's independent check. The QPs take
        the same law from the engine's COM row (:meth:`rows`).
        """
        i = self._i
        return (
            self._acceleration
            + self._kp * (self._position - state.com[i])
            + self._kd * (self._velocity - state.com_velocity[i])
        )

    def rows(self, state: RobotState) -> TaskRows:
        """Return ``(J_c[axis], c̈_des - drift[axis])``.

        Computed by the engine (``wbc._core``'s COM row, the controllers' own), at the state's
        ``(q, v)``.
        """
        from ..backends.rows import engine_rows

        return engine_rows(self, state)
