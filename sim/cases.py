"""One case of a sweep: a whole jump simulated, as its row of ``sweep.csv`` (cells as text).

:func:`run_case` is what an executor (:mod:`sim.executors`) runs, in a local worker process or
on a Dask worker; :data:`SUMMARY_COLUMNS` are the summary's numbers in each row.
"""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np

from wbc.robot import JOINT_NAMES

from .parameters import FLAT

SUMMARY_COLUMNS: tuple[str, ...] = (
    "takeoff_time",
    "takeoff_com_vx",
    "takeoff_com_vz",
    "apex_com_z",
    "measured_jump_height",
    "touchdown_time",
    "pushoff_max_abs_com_x",
    "pushoff_max_abs_tau_alpha",
    "pushoff_max_abs_tau_alpha_required",
    "pushoff_max_abs_zmp_offset",
    "min_normal_force",
    "max_friction_ratio",
    *(f"pushoff_peak_tau_{joint}" for joint in JOINT_NAMES),
    *(f"peak_tau_{joint}" for joint in JOINT_NAMES),
    "within_effort_limits",
    "duration",
    "steps",
)
"""The summary's numbers in each row of ``sweep.csv`` (empty where the run has none: no
take-off, no stance row). ``measured_jump_height`` is the summary's (apex COM minus take-off
COM), apart from the parameter ``jump_height``, the height asked for.
``within_effort_limits``: every push-off peak joint torque within its URDF effort limit
(``true``/``false``)."""


def format_cell(value) -> str:
    """A ``sweep.csv`` cell: floats at full precision (repr), bools true/false, None empty."""
    if value is None:
        return ""
    if isinstance(value, bool | np.bool_):
        return "true" if value else "false"
    if isinstance(value, float | np.floating):
        return repr(float(value))
    return str(value)


_RUN_LOCK = threading.Lock()  # a Dask worker with several threads runs one case at a time


def run_case(index: int, values: dict, names: list[str], keep: str | None = None) -> list[str]:
    """Simulate one case; its ``sweep.csv`` row (cells as text).

    A case that raises (a parameter combination out of range, a singular closed form, any
    exception) is a row with status ``error`` and ``Type: message`` as reason.
    """
    from .simulator import simulate

    choices = {k: v for k, v in values.items() if k in ("controller", "solver", "contact")}
    priorities = values.get("priorities", "hard-soft")
    foot = values.get("foot", "toe")
    overrides = {k: v for k, v in values.items() if k in FLAT}
    cells = [str(index), *(format_cell(values[name]) for name in names)]
    try:
        with _RUN_LOCK:
            result = simulate(**choices, priorities=priorities, foot=foot, **overrides)
            if keep is not None:
                from .outputs import write_case

                write_case(result, Path(keep) / f"case-{index:05d}", animation=False)
    except Exception as exc:  # the case's failure is its row; the sweep goes on
        reason = f"{type(exc).__name__}: {exc}".replace("\n", " ")
        return [*cells, "error", reason, *([""] * len(SUMMARY_COLUMNS))]
    s = result.summary
    return [*cells, s["status"], s["reason"], *(format_cell(v) for v in summary_numbers(s))]


def summary_numbers(s: dict) -> list:
    """The values of :data:`SUMMARY_COLUMNS` from a ``summary.json`` dict."""
    velocity = s["takeoff_com_velocity"] or [None, None]
    pushoff, peak, limit = s["pushoff_peak_joint_torque"], s["peak_joint_torque"], s["effort_limit"]
    return [
        s["takeoff_time"],
        velocity[0],
        velocity[1],
        s["apex_com_z"],
        s["measured_jump_height"],
        s["touchdown_time"],
        s["pushoff_max_abs_com_x"],
        s["pushoff_max_abs_tau_alpha"],
        s["pushoff_max_abs_tau_alpha_required"],
        s["pushoff_max_abs_zmp_offset"],
        s["min_normal_force"],
        s["max_friction_ratio"],
        *(pushoff[j] for j in JOINT_NAMES),
        *(peak[j] for j in JOINT_NAMES),
        all(pushoff[j] <= limit[j] for j in JOINT_NAMES),
        s["duration"],
        s["steps"],
    ]


def backend_in_use() -> str:
    """The engine this process's simulations run on: "compiled" (``wbc._core``), else "none".

    ``sweep.json`` records it (a sweep from before the one engine may say "python": its rows
    are not resumed here). A process without the engine ("none") fails each case with its
    import error.
    """
    import wbc

    return "compiled" if wbc.compiled_available() else "none"
