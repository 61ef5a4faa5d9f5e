"""Comparison 6: talos balancing, ours against TSID on the same problem and states.

The problem is :func:`sim.humanoid.balance_controller` on talos (two 6-D soles with their
wrench cones, COM, base orientation, posture, torque bounds; ours also keeps the joint ranges),
TSID's the same in ``benchmarks/peers/peer_tsid_talos.py`` (its ``Contact6d`` soles: four corner
points each). Two sets of states: ``seeded``, the standing posture perturbed (``q = q0 ⊕
0.02 n``, ``v = 0.1 n``, n seeded normal: violent, a sole's CoP or a torque at a bound at
every state), and ``run``, every 25th state of the squat and the push of
:func:`sim.humanoid.simulate_balance` (the states a balance visits: few limits bind). One step
is the whole tick: the robot terms, the rows, the solve, the torques. ``talos_step_us`` is ours
on the seeded states (``talos_run_step_us`` on the run's); ``peers.tsid.talos_step_us`` TSID's
(absent: not installed).
"""

from __future__ import annotations

import json
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

from sim.humanoid import balance_controller, load_humanoid, simulate_balance
from wbc.robots import EXAMPLE_ROBOTS, example_robots_dir

from .peers import PEER_HOWTO, PEERS_DIR, peer_python
from .timing import SEED, stats


def talos_states(h, n: int) -> list:
    """Seeded states around the standing posture."""
    rng = np.random.default_rng(SEED)
    out = []
    for _ in range(n):
        q = pin.integrate(h.model, h.q0, 0.02 * rng.standard_normal(h.model.nv))
        out.append((q, 0.1 * rng.standard_normal(h.model.nv)))
    return out


def run_states(h) -> list:
    """Every 25th state of the squat and of the push."""
    out = []
    for scenario in ("squat", "push"):
        run = simulate_balance(h, scenario)
        out += [(run.q[k], run.v[k]) for k in range(0, len(run.t), 25)]
    return out


def _ours_us(ctrl, states) -> float:
    start = time.perf_counter()
    for q, v in states:
        ctrl.solve(q, v)
    return (time.perf_counter() - start) / len(states) * 1e6


def talos(n_states: int, repeats: int, explicit: dict[str, str]) -> dict:
    """Ours and TSID's µs per balance step on talos, each state set in three interleaved rounds."""
    h = load_humanoid("talos")
    out: dict = {"jumper": {}, "tsid": {}}
    python = peer_python("tsid", explicit)
    for label, states in (("", talos_states(h, n_states)), ("run_", run_states(h))):
        ours, theirs, answer, error = _compare(h, states, repeats, python)
        ctrl, _ = balance_controller(h)
        statuses = [ctrl.solve(q, v) for q, v in states]
        st = stats(ours)
        out["jumper"].update(
            {
                f"talos_{label}step_us": st["median"],
                f"talos_{label}iqr": st["iqr"],
                f"talos_{label}states": len(states),
                f"talos_{label}solved": sum(r.status.name == "SOLVED" for r in statuses),
                f"talos_{label}stage0": sum(r.iterations == 0 for r in statuses),
            }
        )
        if theirs:
            tst = stats(theirs)
            out["tsid"].update(
                {
                    f"talos_{label}step_us": tst["median"],
                    f"talos_{label}iqr": tst["iqr"],
                    f"talos_{label}ratio_to_ours": tst["median"] / st["median"],
                    f"talos_{label}failed": answer["failed"],
                    "variables": answer["n_var"],
                    "equalities": answer["n_eq"],
                    "inequalities": answer["n_in"],
                    "python": python,
                }
            )
        elif "available" not in out["tsid"]:
            out["tsid"] = {"available": False, "how_to_install": PEER_HOWTO["tsid"]}
            if error:
                out["tsid"]["error"] = error
    return out


def _compare(h, states, repeats: int, python: str | None):
    ctrl, _ = balance_controller(h)
    for q, v in states:
        ctrl.solve(q, v)
    relative, _ = EXAMPLE_ROBOTS["talos"]
    spec = {
        "urdf": str(example_robots_dir() / relative),
        "package_dirs": [str(example_robots_dir().parent.parent)],
        "q0": h.q0.tolist(),
        "soles": [(s.frame, s.length, s.width) for s in h.soles],
        "base_frame": h.base_frame,
        "mu": 0.7,
        "min_normal": 10.0,
        "states": [(q.tolist(), v.tolist()) for q, v in states],
        "repeats": repeats,
    }
    ours: list[float] = []
    theirs: list[float] = []
    answer, error = None, None
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "talos.json"
        path.write_text(json.dumps(spec))
        for _ in range(3):
            ours += [_ours_us(ctrl, states) for _ in range(repeats)]
            if python is None or error is not None:
                continue
            proc = subprocess.run(
                [python, str(PEERS_DIR / "peer_tsid_talos.py"), str(path)],
                capture_output=True,
                text=True,
                timeout=600,
            )
            lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
            if proc.returncode != 0 or not lines:
                error = (proc.stderr.strip().splitlines() or ["no output"])[-1]
                continue
            answer = json.loads(lines[-1])
            theirs += answer["samples_us"]
    return ours, theirs, answer, error
