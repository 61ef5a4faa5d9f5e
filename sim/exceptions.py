"""Exceptions of the ``sim`` package, under the project's one root :class:`wbc.JumperError`."""

from __future__ import annotations

from wbc.exceptions import InvalidInput, JumperError


class SimError(JumperError):
    """Root of the errors raised by :mod:`sim` (a :class:`wbc.JumperError`)."""


class InvalidParameter(SimError, InvalidInput):
    """A simulation parameter out of its range (dt, μ, jump height, gains, ...).

    :class:`wbc.InvalidInput` (``field``, ``value``, ``expected``, the same message), raised
    by ``sim``; ``name`` is ``field``.
    """

    @property
    def name(self) -> str:
        """The parameter's name (``field``)."""
        return self.field


class UnknownChoice(SimError, ValueError):
    """An unknown controller, solver or contact mode; the message lists the valid choices."""

    def __init__(self, name: str, value: object, choices):
        self.name = name
        self.value = value
        self.choices = list(choices)
        super().__init__(f"unknown {name} {value!r}; valid choices: {', '.join(self.choices)}")


class OutputError(SimError):
    """The output folder cannot be written."""

    def __init__(self, path: object, problem: str):
        self.path = path
        self.problem = problem
        super().__init__(f"output folder {path}: {problem}")


class UnreachableJump(SimError, ValueError):
    """A jump height the actuators cannot give: the push-off needs a torque above a limit."""

    def __init__(
        self,
        jump_height: float,
        joint: str,
        torque: float,
        limit: float,
        largest_reachable: float | None,
    ):
        self.jump_height = jump_height
        self.joint = joint
        self.torque = torque
        self.limit = limit
        self.largest_reachable = largest_reachable
        reach = (
            f"; the largest reachable with these parameters is {largest_reachable:.3f} m"
            if largest_reachable is not None
            else "; no height is reachable with these parameters"
        )
        super().__init__(
            f"jump_height = {jump_height} m: the push-off needs {torque:.0f} N m at the {joint}, "
            f"above its effort limit of {limit:.0f} N m{reach}"
        )


class SweepError(SimError, ValueError):
    """A sweep that cannot run as asked.

    An unknown parameter, an empty or unparsable grid, no samples, an unreachable scheduler, a
    folder that holds another sweep.
    """


class TrajectoryFileError(SimError):
    """A ``trajectory.csv`` that cannot be read back (missing, wrong columns, bad value)."""

    def __init__(self, path: object, problem: str, line: int | None = None):
        self.path = path
        self.problem = problem
        self.line = line
        where = f"{path}" if line is None else f"{path}, line {line}"
        super().__init__(f"trajectory file {where}: {problem}")


class ViewerError(SimError):
    """The meshcat viewer cannot run (its server did not start, the port is taken, ...)."""
