"""The paper's three push-offs on a humanoid, and whether its conclusion carries over to feet.

The paper's robot stands on a toe: keeping only the COM above it (Eq. 11) asks the ground for
a torque it cannot give, keeping only the ZMP at it (Eq. 14) lets the COM drift off, and both
(Eq. 17) jump vertically. A humanoid stands on two soles, and its stance QP
(:func:`sim.humanoid.balance_controller`) has the same two conditions as rows:
:data:`sim.humanoid.jump.CONTROLLERS` drops one or the other. :func:`compare_pushoffs` runs
the same push-off with each and measures, up to take-off:

- ``moment_beyond_sole`` [N m]: the largest moment about a sole's edge its wrench asks of the
  ground beyond what the sole can give (``|τ_y| - X f_z``, ``|τ_x| - Y f_z``; 0 when each CoP
  stays inside its sole) — the humanoid's "torque the ground cannot give";
- ``cop_beyond_sole`` [m]: how far a CoP goes past its sole's edge;
- ``com_drift`` [m]: the COM's largest horizontal distance from where it started;
- ``take_off_speed_xy`` [m/s]: the COM's horizontal speed at take-off (a vertical jump: 0);
- ``take_off_spin`` [kg m²/s]: the angular momentum about the COM at take-off;
- ``rise`` [m]: the flight's ballistic COM rise, ż²/2g.

The simulator holds the soles as bilateral contacts, so a push-off that asks for a moment
beyond a sole still runs: the number says how much the real ground would have had to pull.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from wbc.robot import GRAVITY

from .jump import CONTROLLERS, SIDES, simulate_jump


def pushoff_metrics(run) -> dict:
    """The measures above for one push-off run (``simulate_jump(..., until="flight")``)."""
    h = run.humanoid
    moment, beyond = 0.0, 0.0
    for side, sole in zip(SIDES, h.soles, strict=True):
        f = run.sim_forces[side][run.closed[side]]
        fz = np.maximum(f[:, 2], 0.0)
        over_y = np.abs(f[:, 4]) - sole.length / 2 * fz
        over_x = np.abs(f[:, 3]) - sole.width / 2 * fz
        moment = max(moment, float(np.max(over_y, initial=0.0)), float(np.max(over_x, initial=0.0)))
        with np.errstate(divide="ignore", invalid="ignore"):
            cx = np.where(fz > 1.0, np.abs(f[:, 4]) / fz - sole.length / 2, 0.0)
            cy = np.where(fz > 1.0, np.abs(f[:, 3]) / fz - sole.width / 2, 0.0)
        beyond = max(beyond, float(np.max(cx, initial=0.0)), float(np.max(cy, initial=0.0)))
    drift = float(np.max(np.linalg.norm(run.com[:, :2] - run.com[0, :2], axis=1)))
    out = {
        "status": "took off" if run.status == "stopped" else run.status,
        "moment_beyond_sole": moment,
        "cop_beyond_sole": beyond,
        "com_drift": drift,
        "take_off_speed_xy": float("nan"),
        "take_off_spin": float("nan"),
        "rise": 0.0,
    }
    if run.status == "stopped":
        q, v, _ = run.end_state
        model = h.model
        data = model.createData()
        pin.computeCentroidalMomentum(model, data, q, v)
        vcom = data.hg.linear / sum(i.mass for i in model.inertias)
        out["take_off_speed_xy"] = float(np.linalg.norm(vcom[:2]))
        out["take_off_spin"] = float(np.linalg.norm(data.hg.angular))
        out["rise"] = float(max(vcom[2], 0.0) ** 2 / (2.0 * GRAVITY))
        out["com_drift"] = max(drift, float(np.linalg.norm(data.com[0][:2] - run.com[0, :2])))
    return out


def compare_pushoffs(robot: str = "talos", jump_height: float = 0.0584) -> dict:
    """Controller -> :func:`pushoff_metrics` of the push-off asked for ``jump_height`` [m]."""
    return {
        name: pushoff_metrics(simulate_jump(robot, jump_height, until="flight", controller=name))
        for name in CONTROLLERS
    }


def comparison_table(results: dict) -> str:
    """A Markdown table of :func:`compare_pushoffs`'s results."""
    head = (
        "| controller | status | moment beyond a sole [N m] | CoP beyond [m] | COM drift [m] "
        "| take-off speed xy [m/s] | spin [kg m²/s] | rise [m] |"
    )
    rows = [head, "|" + "---|" * 8]
    for name, r in results.items():
        rows.append(
            f"| {name} | {r['status']} | {r['moment_beyond_sole']:.1f} | "
            f"{r['cop_beyond_sole']:.3f} | {r['com_drift']:.3f} | "
            f"{r['take_off_speed_xy']:.3f} | {r['take_off_spin']:.3f} | {r['rise']:.4f} |"
        )
    return "\n".join(rows)
