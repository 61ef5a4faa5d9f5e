"""The trajectory's schema, defined once: the columns of ``trajectory.csv``, phases, statuses.

The simulator's recorder makes its rows in :data:`COLUMNS` order, :func:`sim.outputs.write_csv`
writes them, :func:`sim.trajectory.load_trajectory` reads them back and checks them against
this schema, and the viewer (:mod:`sim.viz.viewer`) draws from them. Phase and status names
are :class:`enum.StrEnum` values: each is its own string (``Phase.PUSH_OFF == "push_off"``), so
the CSV and JSON files carry the same plain names.
"""

from __future__ import annotations

import enum
from typing import NamedTuple

from wbc.exceptions import LimitsInfeasible, QPError
from wbc.robot import FLIGHT_COORDINATES


class Phase(enum.StrEnum):
    """The ``phase`` column: what the robot is doing at a row."""

    PUSH_OFF = "push_off"
    FLIGHT = "flight"
    LANDING = "landing"
    REST = "rest"
    """The last row of a jump that came to rest balanced (``Status.LANDED``)."""
    FALLEN = "fallen"
    """The last row of a jump that fell (``Status.FALLEN``)."""


PHASE_NAMES: tuple[str, ...] = tuple(phase.value for phase in Phase)
"""The values of the ``phase`` column."""


class Status(enum.StrEnum):
    """How a jump ended (``summary.json``'s ``status``); ``reason`` says what and when."""

    LANDED = "landed"
    """Came to rest, balanced."""
    FALLEN = "fallen"
    """Toppled or collapsed: the COM left the support, the foot rotated over, no take-off."""
    SLIPPED = "slipped"
    """The ground force left the friction cone."""
    TIMED_OUT = "timed_out"
    """Not at rest by ``t_max`` (and not failed): the run was cut, not failed."""
    RANGE_EXCEEDED = "range_exceeded"
    """A joint left its URDF range (the reason names the joint, its angle and the time)."""
    LIMITS_INFEASIBLE = "limits_infeasible"
    """The controller's limits cannot all be met (:class:`wbc.LimitsInfeasible`)."""
    SOLVER_FAILED = "solver_failed"
    """The controller's QP had no answer while its limits have a point, or a non-finite one."""


FAILED = frozenset(
    {
        Status.FALLEN,
        Status.SLIPPED,
        Status.RANGE_EXCEEDED,
        Status.LIMITS_INFEASIBLE,
        Status.SOLVER_FAILED,
    }
)
"""The statuses of a run that failed: it ended at the state past its failure (the last row)."""


def failed_status(exc: QPError) -> Status:
    """The status of a run whose controller's QP had no answer: the limits', or the solver's."""
    return Status.LIMITS_INFEASIBLE if isinstance(exc, LimitsInfeasible) else Status.SOLVER_FAILED


def failed_solve(exc: QPError, when: str) -> str:
    """The ``reason`` of a run whose controller's QP had no answer ``when`` ("at t = ...").

    Limits that cannot be met (:class:`wbc.LimitsInfeasible`) are said so; any other failure
    (a QP the solver did not converge on while the limits have a point: a task asking for an
    extreme value) is the QP's, not the limits'.
    """
    if isinstance(exc, LimitsInfeasible):
        return f"the limits cannot be met {when} ({exc.what})"
    return f"the controller's QP failed {when} ({exc})"


class Column(NamedTuple):
    """One column of ``trajectory.csv``: its name, its meaning and its unit."""

    name: str
    meaning: str
    unit: str


_COORDINATE = {
    "xF": ("toe x", "m"),
    "zF": ("toe z", "m"),
    "alpha": ("toe hinge α (foot)", "rad"),
    "beta": ("ankle β", "rad"),
    "gamma": ("knee γ", "rad"),
    "delta": ("hip δ", "rad"),
}
_DERIVATIVE = {"q": ("", ""), "v": ("rate of ", "/s"), "a": ("acceleration of ", "/s^2")}


def _state_columns() -> list[Column]:
    return [
        Column(f"{prefix}_{c}", f"{what}{_COORDINATE[c][0]}", _COORDINATE[c][1] + unit)
        for prefix, (what, unit) in _DERIVATIVE.items()
        for c in FLIGHT_COORDINATES
    ]


SCHEMA: tuple[Column, ...] = (
    Column("t", "time", "s"),
    Column("phase", f"phase of the jump ({'|'.join(PHASE_NAMES)})", ""),
    *_state_columns(),
    Column("tau_alpha", "toe hinge torque applied (virtual toe torque; 0 in flight)", "N m"),
    Column("tau_beta", "ankle torque", "N m"),
    Column("tau_gamma", "knee torque", "N m"),
    Column("tau_delta", "hip torque", "N m"),
    Column("com_x", "COM x", "m"),
    Column("com_z", "COM z", "m"),
    Column("com_vx", "COM velocity x", "m/s"),
    Column("com_vz", "COM velocity z", "m/s"),
    Column("zmp_x", "ZMP x, x_F - tau_alpha / grf_z (nan in flight)", "m"),
    Column("grf_x", "ground reaction force x at the toe (0 in flight)", "N"),
    Column("grf_z", "ground reaction force z at the toe (0 in flight)", "N"),
    Column("tau_alpha_required", "toe torque the controller asked for (0 in flight)", "N m"),
)
"""Every column of ``trajectory.csv``, in order (DESIGN.md's contract plus
``tau_alpha_required``). Angles are the URDF's joint coordinates; in stance the toe's
``q_xF``, ``q_zF`` are the contact point and its rates are zero."""

COLUMNS: tuple[str, ...] = tuple(column.name for column in SCHEMA)
"""The column names of :data:`SCHEMA`, in order."""

HUMAN_COLUMNS = ("support", "f_toe_x", "f_toe_z", "f_heel_x", "f_heel_z", "heel_x", "heel_z")
"""The columns a human-foot run adds to ``trajectory.csv`` (after :data:`COLUMNS`)."""

Q_COLUMNS: tuple[str, ...] = tuple(f"q_{c}" for c in FLIGHT_COORDINATES)
"""The configuration columns, ``q_xF ... q_delta``: enough to draw the robot."""

REQUIRED_COLUMNS: tuple[str, ...] = ("t", "phase", *Q_COLUMNS)
"""What a trajectory read back must have (the viewer computes the rest it draws)."""


def format_value(value) -> str:
    """A CSV cell: strings as they are, numbers at full precision (``nan`` for NaN)."""
    if isinstance(value, str):
        return str(value)  # a Phase is written as its plain name
    return repr(float(value))  # shortest repr that round-trips (and "nan", "inf")
