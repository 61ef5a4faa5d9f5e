"""Comparison 3: PlaCo and TSID on the jumper's problem, each run in its own interpreter.

The peer scripts are ``benchmarks/peers/peer_<name>.py``: they import only numpy and the peer
(each pins its own Pinocchio), read the states from a JSON file and print their timings as JSON.
Each peer times two problems on the same states: ``push_off`` (toe contact, COM task, posture
task; ``step_us``, against ours) and ``limits`` (the same plus a unilateral toe contact with
friction μ = 0.8 and joint torque bounds, the URDF effort limits times ``effort_scale``;
``limits_step_us``, the peers alone). Ours runs on the engine (``jumper``) and, beside it, on
the Python reference (``jumper-python``: ``tests/reference``, :func:`tests.reference.on_reference`).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from importlib import metadata
from pathlib import Path

import numpy as np

import wbc
from sim.exceptions import InvalidParameter
from sim.simulator import JumpParameters

from .timing import reference, stats

PEERS_DIR = Path(__file__).resolve().parent.parent / "peers"
"""Where the peer scripts are (``benchmarks/peers``)."""

PEERS = ("placo", "tsid")
PROBLEMS = ("push_off", "limits")
"""The problems each peer script times (its input's ``"problems"``)."""
PEER_HOWTO = {
    "placo": "python3 -m venv /tmp/venv-placo && /tmp/venv-placo/bin/pip install placo "
    "(PlaCo pins pin==3.8.0, so it cannot share jumper's venv), then "
    "jumper bench --peer-python placo=/tmp/venv-placo/bin/python",
    "tsid": "python3 -m venv /tmp/venv-tsid && printf 'pin==4.0.0\\nlibpinocchio==4.0.0\\n' > "
    "/tmp/c.txt && PIP_CONSTRAINT=/tmp/c.txt /tmp/venv-tsid/bin/pip install tsid "
    "(~4 min source build of libtsid; tsid built against pin 4.1 crashes), then "
    "jumper bench --peer-python tsid=/tmp/venv-tsid/bin/python",
}


def _our_peer_problem(models, on_reference: bool = False):
    """Ours on the peers' problem: COM x, z hard, posture soft (weight 1e-2), torques; on the
    engine, or on the Python reference where ``on_reference``."""
    crouch = JumpParameters().push_off.crouch
    com_x, com_z = wbc.ComTask("x"), wbc.ComTask("z")
    posture = wbc.PostureTask(dict(zip(wbc.robot.JOINT_NAMES, crouch, strict=True)), 16.0, 8.0)
    qp = wbc.QPController(models.stance, [com_x, com_z], [posture])
    if on_reference:
        reference().on_reference(qp)

    def step(q, v, acc):
        com_x.set_reference(acc[0])
        com_z.set_reference(acc[2])
        return qp.solve(q, v)

    return step


def _our_limits_problem(models, effort_scale: float, on_reference: bool = False):
    """Ours on the peers' ``limits`` problem: the contact QP ``x = (q̈, f)`` on the floating
    model, the toe a point contact with f_z >= 0 and friction μ = 0.8, torques within the
    scaled efforts, COM x, z hard, posture soft (weight 1e-2); on the engine, or on the Python
    reference where ``on_reference``."""
    crouch = JumpParameters().push_off.crouch
    com_x, com_z = wbc.ComTask("x"), wbc.ComTask("z")
    posture = wbc.PostureTask(dict(zip(wbc.robot.JOINT_NAMES, crouch, strict=True)), 16.0, 8.0)
    limits = [
        wbc.TorqueLimit(scale=effort_scale),
        wbc.NormalForceLimit("toe", 0.0),
        wbc.FrictionLimit("toe", 0.8),
    ]
    qp = wbc.ContactQPController(
        models.flight,
        [wbc.PointContact(wbc.robot.TOE_FRAME, "toe")],
        [com_x, com_z],
        [posture],
        limits=limits,
    )
    if on_reference:
        reference().on_reference(qp)
    qf, vf = np.zeros(6), np.zeros(6)
    qf[0] = models.toe_x

    def step(q, v, acc):
        com_x.set_reference(acc[0])
        com_z.set_reference(acc[2])
        qf[2:] = q
        vf[2:] = v
        return qp.solve(qf, vf)

    return step


def peer_python(name: str, explicit: dict[str, str]) -> str | None:
    """The interpreter to run a peer with: --peer-python, JUMPER_<NAME>_PYTHON, or this one."""
    path = explicit.get(name) or os.environ.get(f"JUMPER_{name.upper()}_PYTHON")
    if path:
        return path
    try:
        metadata.distribution(name)
    except metadata.PackageNotFoundError:
        return None
    return sys.executable


def peers(
    models, states, repeats: int, explicit: dict[str, str], effort_scale: float = 1.0
) -> dict:
    """Comparison 3: PlaCo and TSID against ours on the same states and tasks.

    ``effort_scale`` scales the URDF effort limits that bound the torques of the peers'
    ``limits`` problem.
    """
    accs = [(0.0, 0.0, 5.0 * math.sin(7.0 * t)) for _, _, t in states]
    step = _our_peer_problem(models)
    step_python = _our_peer_problem(models, on_reference=True)
    limits_step = _our_limits_problem(models, effort_scale)
    limits_python = _our_limits_problem(models, effort_scale, on_reference=True)
    peer_states = [(q, v, a) for (q, v, _), a in zip(states, accs, strict=True)]
    worst = 0.0
    for s in peer_states:
        step(*s)
        step_python(*s)
        a, b = limits_step(*s), limits_python(*s)
        worst = max(worst, float(np.abs(a.x - b.x).max()))
    spec = {
        "urdf": str(models.urdf_path),
        "toe_x": models.toe_x,
        "crouch": list(JumpParameters().push_off.crouch),
        "states": [(q.tolist(), v.tolist(), list(a)) for q, v, a in peer_states],
        "repeats": repeats,
        "problems": list(PROBLEMS),
        "effort_scale": effort_scale,
    }
    pythons = {name: peer_python(name, explicit) for name in PEERS}
    out: dict[str, dict] = {}
    ours_samples: list[float] = []
    python_samples: list[float] = []
    ours_limits: list[float] = []
    python_limits: list[float] = []
    peer_samples: dict[str, list[float]] = {n: [] for n, py in pythons.items() if py}
    limits_samples: dict[str, list[float]] = {n: [] for n in peer_samples}
    limits_answer: dict[str, dict] = {}  # the last run's answer at the first state
    errors: dict[str, str] = {}
    with tempfile.TemporaryDirectory() as tmp:
        spec_path = Path(tmp) / "states.json"
        spec_path.write_text(json.dumps(spec))
        # interleave: ours, then each peer's process (which repeats its own loop), three rounds
        for _ in range(3):
            ours_samples.append(_per_state_us(step, peer_states, repeats))
            python_samples.append(_per_state_us(step_python, peer_states, repeats))
            ours_limits.append(_per_state_us(limits_step, peer_states, repeats))
            python_limits.append(_per_state_us(limits_python, peer_states, repeats))
            for name in list(peer_samples):
                script = PEERS_DIR / f"peer_{name}.py"
                try:
                    proc = subprocess.run(
                        [pythons[name], str(script), str(spec_path)],
                        capture_output=True,
                        text=True,
                        timeout=300,
                    )
                    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
                    if proc.returncode != 0 or not lines:
                        raise RuntimeError(proc.stderr.strip().splitlines()[-1:] or "no output")
                    answer = json.loads(lines[-1])
                    peer_samples[name] += answer["samples_us"]
                    if "limits_samples_us" in answer:
                        limits_samples[name] += answer["limits_samples_us"]
                        limits_answer[name] = answer
                except Exception as exc:  # a broken peer install must not stop the benchmark
                    errors[name] = f"{type(exc).__name__}: {exc}"
                    del peer_samples[name]
    ours = stats(ours_samples)
    out["jumper"] = {"step_us": ours["median"], "ratio_to_ours": 1.0, "iqr": ours["iqr"]}
    py = stats(python_samples)  # ours on the Python reference (tests/reference)
    out["jumper-python"] = {
        "step_us": py["median"],
        "ratio_to_ours": py["median"] / ours["median"],
        "iqr": py["iqr"],
    }
    for key, samples in (("jumper", ours_limits), ("jumper-python", python_limits)):
        st = stats(samples)
        out[key].update(
            limits_step_us=st["median"], limits_iqr=st["iqr"], limits_effort_scale=effort_scale
        )
    out["jumper"]["limits_max_abs_x_difference_to_reference"] = worst
    out["jumper"].update(_stage_zero_and_binding(models, peer_states, repeats, effort_scale))
    for name in PEERS:
        if name in peer_samples:
            st = stats(peer_samples[name])
            out[name] = {
                "step_us": st["median"],
                "ratio_to_ours": st["median"] / ours["median"],
                "iqr": st["iqr"],
                "python": pythons[name],
            }
            if limits_samples[name]:
                out[name].update(_limits_entry(limits_samples[name], limits_answer[name]))
                out[name]["limits_effort_scale"] = effort_scale
        else:
            entry = {"available": False, "how_to_install": PEER_HOWTO[name]}
            if name in errors:
                entry["error"] = errors[name]
            out[name] = entry
    return out


def _per_state_us(step, states, repeats: int) -> float:
    """µs per call of ``step`` over ``repeats`` passes of the states (one timing sample)."""
    start = time.perf_counter()
    for _ in range(repeats):
        for s in states:
            step(*s)
    return (time.perf_counter() - start) / repeats / len(states) * 1e6


BINDING_EFFORT_SCALE = 0.3
"""Ours on the ``limits`` problem with the efforts scaled so that every state binds them."""


def _stage_zero_and_binding(models, peer_states, repeats: int, effort_scale: float) -> dict:
    """How many states the contact QP's stage 0 answered (no limit active: one KKT solve, no
    ProxSuite), and ours on the same states with efforts x :data:`BINDING_EFFORT_SCALE`
    (every state binds a torque: ProxSuite's stages run; ours only, the peers' scripts take
    one scale)."""

    def answered_by_stage_zero(step) -> int:
        return sum(step(*s).iterations == 0 for s in peer_states)

    binding = _our_limits_problem(models, BINDING_EFFORT_SCALE)
    samples = [_per_state_us(binding, peer_states, repeats) for _ in range(3)]
    return {
        "limits_stage0_states": answered_by_stage_zero(_our_limits_problem(models, effort_scale)),
        "limits_states": len(peer_states),
        "limits_binding_step_us": stats(samples)["median"],
        "limits_binding_effort_scale": BINDING_EFFORT_SCALE,
        "limits_binding_stage0_states": answered_by_stage_zero(binding),
    }


def _limits_entry(samples: list[float], answer: dict) -> dict:
    """The ``limits`` problem's keys of a peer's entry: timing and its answer at state 0."""
    st = stats(samples)
    tau, tau_max = answer["limits_tau0"], answer["limits_tau_max"]
    force = answer["limits_force0"]
    return {
        "limits_step_us": st["median"],
        "limits_iqr": st["iqr"],
        "limits_status": answer["limits_status"],
        "limits_failed": answer["limits_failed"],
        "limits_tau0": tau,
        "limits_tau_max": tau_max,
        "limits_force0": force,
        # sanity at the first state (empty answers when its solve failed)
        "limits_tau0_within_bounds": bool(tau)
        and all(abs(t) <= b * (1 + 1e-9) for t, b in zip(tau, tau_max, strict=True)),
        "limits_normal_force0_nonnegative": bool(force) and force[2] >= -1e-9,
    }


def parse_peer_pythons(items: list[str]) -> dict[str, str]:
    """``NAME=PATH`` pairs of ``--peer-python``; raises :class:`InvalidParameter`."""
    out = {}
    for item in items:
        name, sep, path = item.partition("=")
        if not sep or name not in PEERS or not path:
            raise InvalidParameter("--peer-python", item, f"NAME=PATH with NAME in {PEERS}")
        if shutil.which(path) is None and not Path(path).is_file():
            raise InvalidParameter("--peer-python", item, "a path to an existing interpreter")
        out[name] = path
    return out
