"""Joint task: 1-DoF joints tracking a trajectory (rows in the engine)."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping

import numpy as np

from ..checks import Gain, real
from ..exceptions import InvalidInput
from ..state import RobotState
from .base import Task, TaskRows


class JointTask(Task):
    """``q̈_j = q̈_ref,j + kp (q_ref,j - q_j) + kd (q̇_ref,j - q̇_j)`` for each named joint.

    :class:`PostureTask` holds a posture (its reference velocity and acceleration are 0); a
    joint task tracks a trajectory: a position, velocity and acceleration per joint, set by
    :meth:`set_reference` or taken from a function of time (:meth:`follow`, evaluated by
    :meth:`at_time`). One selection row per joint, in the order given (fixed at construction).

    Args:
        reference: joint name -> position [rad or m] (1-DoF joints of the model: checked when
            the controller is built).
        kp [1/s^2]: stiffness, default 100; kd [1/s]: damping, default ``2 sqrt(kp)``.
        name: a label (default ``joints``).
    """

    engine_kind = "JOINT"
    engine_fields = ("_kp", "_kd")
    engine_array = "_values"

    constant_matrix = True
    kp = Gain("Stiffness [1/s^2], >= 0.")
    kd = Gain("Damping [1/s], >= 0.")

    def __init__(
        self,
        reference: Mapping[str, float],
        kp: float = 100.0,
        kd: float | None = None,
        name: str = "joints",
    ):
        if not isinstance(reference, Mapping) or not reference:
            raise InvalidInput("reference", reference, "a dict joint name -> position")
        self.joints = tuple(reference)
        self.dim = len(self.joints)
        self.kp = kp
        self.kd = 2.0 * math.sqrt(self.kp) if kd is None else kd
        self.name = name
        self._values = np.zeros(3 * self.dim)  # positions, velocities, accelerations
        self._trajectory: Callable | None = None
        self.set_reference(reference)

    @property
    def reference_values(self) -> tuple[float, ...]:
        """The positions, in :attr:`joints` order."""
        return tuple(self._values[: self.dim])

    @property
    def velocity_values(self) -> tuple[float, ...]:
        """The reference velocities."""
        return tuple(self._values[self.dim : 2 * self.dim])

    @property
    def acceleration_values(self) -> tuple[float, ...]:
        """The feed-forward accelerations."""
        return tuple(self._values[2 * self.dim :])

    def set_reference(
        self,
        position: Mapping[str, float],
        velocity: Mapping[str, float] | None = None,
        acceleration: Mapping[str, float] | None = None,
    ) -> None:
        """Set the positions (every joint), and velocities and accelerations (missing: 0)."""
        values = np.zeros(3 * self.dim)
        blocks = ((0, position, ""), (1, velocity, "/s"), (2, acceleration, "/s^2"))
        for block, given, unit in blocks:
            if given is None:
                continue
            if not isinstance(given, Mapping) or (block == 0 and set(given) != set(self.joints)):
                raise InvalidInput(
                    f"task {self.name!r} reference", given, f"a dict over the joints {self.joints}"
                )
            extra = set(given) - set(self.joints)
            if extra:
                raise InvalidInput(f"task {self.name!r} joints", sorted(extra), str(self.joints))
            for k, joint in enumerate(self.joints):
                if joint in given:
                    label = f"task {self.name!r} [{joint!r}]"
                    expected = f"a finite value [rad{unit}]"
                    values[block * self.dim + k] = real(label, given[joint], expected)
        self._values = values

    def follow(self, trajectory: Callable[[float], tuple] | None) -> None:
        """Take the reference from ``trajectory(t) -> (position, velocity, acceleration)``."""
        if trajectory is not None and not callable(trajectory):
            raise InvalidInput(f"task {self.name!r} trajectory", trajectory, "a callable of t")
        self._trajectory = trajectory

    def at_time(self, t: float) -> None:
        """Set the reference to the trajectory's at time ``t`` [s] (nothing without one)."""
        t = real("time t", t, "a finite time [s]")
        if self._trajectory is not None:
            self.set_reference(*self._trajectory(t))

    def bind(self, state: RobotState) -> None:
        """Check each joint is a 1-DoF joint of the model (a controller calls this)."""
        model = state.model
        for joint in self.joints:
            if not model.existJointName(joint) or model.joints[model.getJointId(joint)].nq != 1:
                raise InvalidInput(f"task {self.name!r} joint", joint, "a 1-DoF joint of the model")

    def rows(self, state: RobotState) -> TaskRows:
        """Selection rows and the tracking law's acceleration, computed by the engine."""
        from ..backends.rows import engine_rows

        return engine_rows(self, state)
