"""The optimum as a trajectory in the jump's schema, and ``jumper optimize``'s folder.

:func:`optimum_result` makes the OCP's answer a :class:`~sim.result.JumpResult`: one row per
node (``push_off``: its state, the torques held over it, ABA's accelerations, the COM and the
toe's ground force) and the take-off's row (``flight``: the last node's state, no torque, no
ground force), in :data:`sim.schema.COLUMNS`. Its ``summary.json`` holds what the OCP found
(:func:`optimum_summary`). :func:`write_optimum` writes it as a case (CSV, summary, figures,
animation) and the tracked jump, a case of its own, in ``tracked/`` inside it: ``jumper simulate
--reference DIR/trajectory.csv`` tracks the optimum's rows.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..result import JumpResult
from ..schema import COLUMNS, HUMAN_COLUMNS, Phase

TRACKED = "tracked"
"""The tracked jump's folder inside ``jumper optimize``'s."""

JOINTS = ("ankle", "knee", "hip")


def optimum_summary(optimum) -> dict:
    """The optimum's ``summary.json``: the problem, the take-off, the apex, the solve.

    ``status`` is ``optimal`` (box-FDDP converged, every true bound met) or ``not_converged``:
    an OCP's verdict, not a jump's (the tracked jump's is in ``tracked/summary.json``).
    """
    from .solve import FEASIBLE

    models = optimum.models
    feasible = max(optimum.violation.values()) <= FEASIBLE
    status = "optimal" if optimum.converged and feasible else "not_converged"
    tau = np.abs(optimum.tau[:, 1:])
    effort = optimum.effort_scale * np.asarray(models.stance.effortLimit[1:], dtype=float)
    rise = optimum.apex - optimum.takeoff_com[1]
    return {
        "controller": "optimal",
        "solver": "box-FDDP",
        "contact": optimum.contact,
        "status": status,
        "reason": (
            f"box-FDDP {'converged' if optimum.converged else 'stopped'} after "
            f"{optimum.iterations} iterations; largest violation of a bound "
            f"{max(optimum.violation.values()):.3g}"
        ),
        "mu": optimum.mu,
        "dt": optimum.dt,
        "parameters": {
            "foot": optimum.foot,
            "effort_scale": optimum.effort_scale,
            "contact": optimum.contact,
            "duration": optimum.duration,
            "dt": optimum.dt,
            "mu": optimum.mu,
        },
        "takeoff_time": optimum.duration,
        "takeoff_com_z": optimum.takeoff_com[1],
        "takeoff_com_velocity": list(optimum.takeoff_com_velocity),
        "apex_com_z": optimum.apex,
        "measured_jump_height": rise,
        "pushoff_duration": optimum.duration,
        "pushoff_peak_joint_torque": dict(zip(JOINTS, tau.max(axis=0).tolist(), strict=True)),
        "effort_limit": dict(zip(JOINTS, effort.tolist(), strict=True)),
        "peak_torque_fraction": dict(zip(JOINTS, (tau.max(axis=0) / effort).tolist(), strict=True)),
        "iterations": optimum.iterations,
        "solve_time": optimum.solve_time,
        "converged": optimum.converged,
        "violation": dict(optimum.violation),
        "nodes": len(optimum.u),
        "urdf": str(models.urdf_path),
        "urdf_sha256": models.urdf_sha256,
        **(_human_summary(optimum) if optimum.foot == "human" else {}),
    }


def _human_summary(optimum) -> dict:
    """The human foot's keys: the supports in order and the heel-off (the toe phase's start)."""
    return {
        "foot": "human",
        "support_sequence": ["flat", "toe", "none"],
        "heel_off_time": float(optimum.t[optimum.heel_off]),
    }


def optimum_result(optimum) -> JumpResult:
    """The optimum's nodes as rows of a jump's trajectory (module docstring)."""
    models = optimum.models
    stance, flight = models.stance, models.flight
    sdata, fdata = stance.createData(), flight.createData()
    nv = stance.nv
    rows = []
    for k in range(len(optimum.x)):
        q, v = optimum.x[k, :nv], optimum.x[k, nv:]
        pin.centerOfMass(stance, sdata, q, v)
        com, vcom = sdata.com[0], sdata.vcom[0]
        if k < len(optimum.u):
            tau = optimum.tau[k]
            a = pin.aba(stance, sdata, q, v, tau)
            fx, fz = optimum.grf[k]
            a_flight = np.concatenate(([0.0, 0.0], a))
            # the toe's moment over its normal force moves the ZMP off the toe (ideal contact)
            zmp = models.toe_x - tau[0] / fz if fz > 0.0 else math.nan
            phase, ground = Phase.PUSH_OFF, [zmp, fx, fz, tau[0]]
        else:  # the take-off: the push stops, the body is in the air
            tau = np.zeros(nv)
            qf, vf = np.concatenate(([models.toe_x, 0.0], q)), np.concatenate(([0.0, 0.0], v))
            a_flight = pin.aba(flight, fdata, qf, vf, np.zeros(flight.nv))
            phase, ground = Phase.FLIGHT, [math.nan, 0.0, 0.0, 0.0]
        rows.append(
            [
                float(optimum.t[k]),
                str(phase),
                models.toe_x,
                0.0,
                *q.tolist(),
                0.0,
                0.0,
                *v.tolist(),
                *np.asarray(a_flight).tolist(),
                *tau.tolist(),
                float(com[0]),
                float(com[2]),
                float(vcom[0]),
                float(vcom[2]),
                *map(float, ground),
            ]
        )
    columns = list(COLUMNS)
    if optimum.foot == "human":
        columns += list(HUMAN_COLUMNS)
        for k, row in enumerate(rows):
            row += _human_columns(optimum, k)
    return JumpResult(columns=columns, rows=rows, summary=optimum_summary(optimum))


def _human_columns(optimum, k: int) -> list:
    """A human foot's node's :data:`~sim.schema.HUMAN_COLUMNS`.

    The support, the toe's and the heel's forces, the heel's position.
    """
    from wbc.robot import HEEL_FRAME

    from ..human import heel_distance
    from ..human.foot import split

    models = optimum.models
    stance = models.stance
    data = stance.createData()
    pin.framesForwardKinematics(stance, data, optimum.x[k, : stance.nq])
    heel = data.oMf[stance.getFrameId(HEEL_FRAME)].translation
    if k >= len(optimum.u):
        support, toe, back = "none", (0.0, 0.0), (0.0, 0.0)
    elif k < optimum.heel_off:
        support = "flat"
        toe, back = split(optimum.grf[k], float(optimum.tau[k, 0]), heel_distance(models))
    else:
        support, toe, back = "toe", tuple(optimum.grf[k]), (0.0, 0.0)
    return [support, *map(float, toe), *map(float, back), float(heel[0]), float(heel[2])]


def check_optimize_folder(out) -> None:
    """Refuse, before the solve, a folder (or its ``tracked/``) with files jumper did not write."""
    from ..outputs import check_case_folder

    check_case_folder(out)
    check_case_folder(Path(out) / TRACKED)


def write_optimum(optimum, tracked: JumpResult | None, out, animation: bool = True) -> Path:
    """Write the optimum's case into ``out``, the tracked jump's (if any) into ``out/tracked``."""
    from ..outputs import prepare_out_dir, write_case

    out = prepare_out_dir(out)
    if tracked is not None:
        write_case(tracked, out / TRACKED, animation=animation)
    write_case(optimum_result(optimum), out, animation=animation)
    return out
