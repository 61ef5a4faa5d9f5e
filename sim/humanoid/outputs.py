"""A humanoid jump's files: ``trajectory.csv``, ``summary.json``, figures, ``animation.html``.

The CSV's columns are made from the model's joint names. The files are written whole or not at
all: a staging folder moved in, as :func:`sim.outputs.write_case` does for the jumper.
"""

from __future__ import annotations

import csv
import io
import json
import math
import shutil
import tempfile
from pathlib import Path

import numpy as np

from sim.outputs.case import HUMANOID_FILES, check_case_folder, owned_case_files
from sim.outputs.files import (
    check_owned,
    move_in,
    prepare_out_dir,
    sha256_of,
    tag,
    write_figure,
    write_text,
)

from ..result import target_missed
from .jump import SIDES, JumpRun

WRENCH = ("fx", "fy", "fz", "tx", "ty", "tz")


def columns(run: JumpRun) -> list[str]:
    """The CSV's header: time, phase, then q, v, tau by joint name, wrenches, COM, CoPs."""
    m = run.humanoid.model
    joints = [m.names[j] for j in range(2, m.njoints)]
    base_q = ["base_x", "base_y", "base_z", "base_qx", "base_qy", "base_qz", "base_qw"]
    base_v = ["base_vx", "base_vy", "base_vz", "base_wx", "base_wy", "base_wz"]
    head = ["t", "phase"]
    head += [f"q_{n}" for n in base_q] + [f"q_{n}" for n in joints]
    head += [f"v_{n}" for n in base_v] + [f"v_{n}" for n in joints]
    head += [f"tau_{n}" for n in joints]
    head += [f"{w}_{s}" for s in SIDES for w in WRENCH]
    head += ["com_x", "com_y", "com_z", "vcom_x", "vcom_y", "vcom_z"]
    head += [f"cop_{s}_{a}" for s in SIDES for a in "xy"]
    return head


def trajectory_csv(run: JumpRun) -> str:
    """Every row of the run: the simulator's wrench per sole (0 when open), CoP NaN then."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns(run))
    cop = run.cop
    for k in range(len(run.t)):
        row = [repr(float(run.t[k])), run.phase[k]]
        values = np.concatenate(
            [
                run.q[k],
                run.v[k],
                run.tau[k, 6:],
                *(run.sim_forces[s][k] for s in SIDES),
                run.com[k],
                run.vcom[k],
                *(cop[s][k] for s in SIDES),
            ]
        )
        row += [repr(float(x)) for x in values]
        writer.writerow(row)
    return buf.getvalue()


def summary(run: JumpRun, files: dict | None = None, requested: float | None = None) -> dict:
    """The run's summary: status, heights, events, peaks in N and body weights, checks.

    Heights [m]: ``profile_height`` the push-off profile's (its ballistic height),
    ``com_rise`` the flight's (apex minus the take-off's COM), ``com_rise_requested`` the
    rise the profile was aimed at (:func:`sim.humanoid.reach.aim`; None: not aimed),
    ``apex_over_standing`` the apex above the standing COM; ``measured_jump_height`` and
    ``requested_jump_height`` are ``com_rise`` and ``com_rise_requested`` under the names
    every run's summary uses. ``active_limits``: per phase, the rows whose QP answer had each
    limit at a bound (:attr:`JumpRun.active_limits`).
    """
    m, w = run.humanoid.model, run.humanoid.weight
    effort = m.effortLimit[6:]
    peaks = {s: float(np.max(run.sim_forces[s][:, 2], initial=0.0)) for s in SIDES}
    ratio = np.abs(run.tau[:, 6:]).max(axis=0) / effort
    worst = int(np.argmax(ratio))
    checks = {k: (v if math.isfinite(v) else None) for k, v in run.checks().items()}
    missed, shortfall = target_missed(run.achieved_height, requested)
    return {
        "controller": "humanoid-jump",
        "robot": run.humanoid.name,
        "status": run.status,
        "reason": run.reason,
        "parameters": {
            "jump_height": run.jump_height,
            "depth": run.depth,
            "dt": run.dt,
            "mu": run.mu,
            "effort_scale": run.effort_scale,
        },
        "profile_height": run.jump_height,
        "com_rise_requested": requested,
        "com_rise": run.achieved_height,
        "requested_jump_height": requested,
        "measured_jump_height": run.achieved_height,
        "target_missed": missed,
        "height_shortfall": shortfall,
        "apex_over_standing": float(run.apex - run.com[0, 2]) if math.isfinite(run.apex) else None,
        "apex_com_z": run.apex if math.isfinite(run.apex) else None,
        "take_off_time": run.events.get("take_off"),
        "events": run.events,
        "peak_normal_force_N": peaks,
        "peak_normal_force_body_weights": {s: f / w for s, f in peaks.items()},
        "peak_torque_over_effort": float(ratio[worst]),
        "peak_torque_joint": m.names[worst + 2],
        "checks": checks,
        "active_limits": run.active_limits,
        "rows": len(run.t),
        "files": files or {},
    }


def write_jump(
    run: JumpRun, out: Path, animation: bool = True, requested: float | None = None
) -> list[Path]:
    """Write the run's files into ``out`` (staged, then moved in together).

    Raises:
        OutputError: a file in the way that jumper did not write (nothing is written).
    """
    from sim.viz.plots import close

    from .jump_plots import jump_figures

    check_case_folder(out, HUMANOID_FILES)
    out = prepare_out_dir(out)
    staging = Path(tempfile.mkdtemp(prefix=f".staging-{tag()}", dir=out))
    try:
        staged = [write_text(trajectory_csv(run), staging / "trajectory.csv")]
        for name, fig in jump_figures(run).items():
            try:
                staged.append(write_figure(fig, staging / name))
            finally:
                close(fig)
        if animation:
            from .view import balance_html

            staged.append(write_text(balance_html(run), staging / "animation.html"))
        files = {path.name: sha256_of(path) for path in staged}
        text = json.dumps(summary(run, files, requested), indent=2, sort_keys=True) + "\n"
        staged.append(write_text(text, staging / "summary.json"))
        owned = owned_case_files(out)
        check_owned(out, HUMANOID_FILES, owned)  # again: the folder may have changed meanwhile
        names = {path.name for path in staged}
        move_in(out, staged, owned - names)  # an earlier run's other files go
        return [out / name for name in sorted(names)]
    finally:
        shutil.rmtree(staging, ignore_errors=True)
