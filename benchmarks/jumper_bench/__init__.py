"""``jumper bench``: timings measured side by side in one run (interleaved, repeated, medians).

Five comparisons (see ``docs/performance.md`` for the numbers and the machine):

1. control step on the same seeded push-off states: the closed form (Eq. 17) against the QP
   controller (the same three tasks hard, the Eq. 15 coupling as regularization), each the whole
   tick of :class:`sim.toe.controllers.PushOffController` (Pinocchio terms, task rows, solve, Eq. 18
   torques), the QP on the engine (``wbc._core``) and on the Python reference
   (``tests/reference``, the engine's unoptimized second implementation), with a breakdown of
   the reference's tick;
2. a whole jump (push-off, flight, landing) per solver at dt = 1, 0.5 and 0.25 ms, and with
   ``--limits`` at 1 ms (``limits_sim_realtime_factor``), and the QP jump on the Python
   references at 1 ms (``qp-reference``);
3. peers on the same problem (jumper URDF, point contact at the toe, COM task, posture task):
   PlaCo and TSID, each run in its own interpreter (both pin their own Pinocchio); and the
   same with limits (unilateral toe with friction, torque bounds): ours is the contact QP
   :class:`wbc.ContactQPController` (``limits_qp_step_us``); and the strict four-level stance
   stack against the weighted one on the same states (``hqp_step_us``,
   :mod:`~jumper_bench.priorities`); ours each on the engine and on the Python reference;
4. scaling: the same QP (COM task, posture regularization, torques) on example robots, on the
   engine and on the Python reference;
5. QP backends on the same QPs: ProxSuite dense (warm-started object) against qpsolvers'
   backends that are installed (daqp, quadprog, osqp), answers checked equal;
6. talos balancing (:mod:`~jumper_bench.humanoid`): ours against TSID on the same problem and
   states (``talos_step_us``, ``peers.tsid.talos_step_us``).

Every number is a median over repeats of an inner loop over states; the spread is the
interquartile range of the repeats. Comparisons are interleaved: each repeat times every
candidate once, in rotating order, so drift of the machine hits all of them alike.

Lives in the source tree, not in the installed packages: ``jumper bench`` imports it from the
``benchmarks`` folder beside ``sim`` (a checkout or an editable install), and the Python
references from ``tests/reference`` there.
"""

from __future__ import annotations

import wbc

from .control import cli_simulate, control_step, pushoff_states, whole_jump
from .humanoid import talos
from .mujoco_peer import mujoco_jump
from .peers import parse_peer_pythons, peers
from .priorities import hqp
from .qp import backends, scaling
from .report import table
from .timing import SEED, machine

__all__ = ["parse_peer_pythons", "run", "table"]


def run(
    quick: bool = False,
    peer_pythons: dict[str, str] | None = None,
    log=print,
    effort_scale: float = 1.0,
) -> dict:
    """Run every comparison and return the results (the JSON that ``--json`` writes).

    ``effort_scale`` scales the URDF effort limits of the peers' ``limits`` problem.
    """
    models = wbc.jumper.load_models()
    n_states = 40 if quick else 200
    repeats = 7 if quick else 21
    states = pushoff_states(models, n_states)
    out: dict = {"quick": quick, "machine": machine(), "seed": SEED}
    log("control step (push-off, com-zmp) ...")
    out.update(control_step(models, states, repeats))
    log("whole jump ...")
    jump = whole_jump((1e-3,) if quick else (1e-3, 5e-4, 2.5e-4), 3 if quick else 9)
    out["sim"] = jump["runs"]
    out["sim_realtime_factor"] = jump["sim_realtime_factor"]
    out["limits_sim_realtime_factor"] = jump["limits_sim_realtime_factor"]
    log("peers ...")
    out["peers"] = peers(models, states[:40], 5 if quick else 20, peer_pythons or {}, effort_scale)
    log("jumper simulate, end to end ...")
    out.update(cli_simulate(1 if quick else 3))
    log("MuJoCo stepping the same body ...")
    simulated = jump["runs"]["qp@1ms"]["simulated_s"]
    out["peers"]["mujoco"] = mujoco_jump(models, simulated, 3 if quick else 9)
    if out["peers"]["mujoco"]["available"]:
        mujoco_rf = out["peers"]["mujoco"]["realtime_factor"]
        out["sim_realtime_factor_over_mujoco"] = out["sim_realtime_factor"] / mujoco_rf
        out["limits_sim_realtime_factor_over_mujoco"] = (
            out["limits_sim_realtime_factor"] / mujoco_rf
        )
    out["limits_qp_step_us"] = out["peers"]["jumper"]["limits_step_us"]
    log("talos balance, ours and TSID ...")
    out["talos"] = talos(20 if quick else 40, 5 if quick else 15, peer_pythons or {})
    out["talos_step_us"] = out["talos"]["jumper"]["talos_step_us"]
    if "talos_step_us" in out["talos"]["tsid"] and out["peers"]["tsid"].get("available", True):
        out["peers"]["tsid"]["talos_step_us"] = out["talos"]["tsid"]["talos_step_us"]
    log("strict priorities ...")
    out.update(hqp(models, states[: 8 if quick else 40], 1 if quick else 3))
    log("scaling ...")
    out["scaling"] = scaling(10 if quick else 40, 5 if quick else 15)
    log("QP backends ...")
    out["qp_backends"] = backends(models, 20 if quick else 100, 5 if quick else 15)
    return out
