"""Comparisons 1 and 2: the push-off control step (closed form vs QP) and the whole jump.

The QP runs on the engine (``wbc._core``); beside it, the same QP on the Python reference
(``tests/reference``, :func:`tests.reference.on_reference`): ``qp_python_step_us``, the
breakdown of its tick (the engine's tick is one C++ call), and the ``qp-reference`` jump.
"""

from __future__ import annotations

import contextlib
import time

import numpy as np
import pinocchio as pin

import wbc
from sim.simulator import JumpParameters, Simulator, initial_crouch
from sim.toe.controllers import PushOffController

from .timing import SEED, interleaved, on_references, reference, stats


def pushoff_states(models: wbc.jumper.JumperModels, n: int, seed: int = SEED):
    """``n`` seeded states around the push-off: (q, v, t) near the crouch, joints moving."""
    p = JumpParameters().push_off
    q0 = initial_crouch(models, p.crouch)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        q = q0 + rng.normal(scale=0.05, size=4)
        v = rng.normal(scale=0.5, size=4)
        out.append((q, v, float(rng.uniform(0.0, p.duration))))
    return out


def pushoff_controllers(models):
    p = JumpParameters()
    data = models.stance.createData()
    q0 = initial_crouch(models, p.push_off.crouch)
    profile = p.profile(pin.centerOfMass(models.stance, data, q0)[2])

    def make(solver):
        return PushOffController.from_parameters(models, "com-zmp", solver, profile, p)

    # the breakdown times the Python reference's parts (the engine's tick is one C++ call)
    on_ref = make("qp")
    reference().on_reference(on_ref.qp)
    return {"closed-form": make("closed-form"), "qp": make("qp"), "qp-reference": on_ref}


def control_step(models, states, repeats: int) -> dict:
    """Comparison 1: the whole push-off tick, closed form vs QP, and the QP's breakdown."""
    ctl = pushoff_controllers(models)
    cf, qp_auto, qp = ctl["closed-form"], ctl["qp"], ctl["qp-reference"]
    worst = 0.0
    for q, v, t in states:  # warm up, and check all give the same answer
        a, _ = cf(q, v, t)
        b, _ = qp_auto(q, v, t)
        c, _ = qp(q, v, t)
        worst = max(worst, float(np.abs(a - b).max()), float(np.abs(a - c).max()))

    def loop(c):
        def run():
            for q, v, t in states:
                c(q, v, t)
            return len(states)

        return run

    # the parts of one QP tick, each timed over the same states (state updated first)
    state, qpc = qp.state, qp.qp
    ref = qpc._backend  # the Python reference's parts: its assembly and its solver
    profile = qp.profile
    updated = [wbc.RobotState(models.stance).update(q, v) for q, v, _ in states]
    refs = [profile.acceleration(t) for _, _, t in states]

    def pinocchio_terms():
        for q, v, _ in states:
            state.update(q, v)
        return len(states)

    def pinocchio_floor():
        data = state.data
        for q, v, _ in states:
            pin.computeAllTerms(models.stance, data, q, v)
        return len(states)

    def assembly():
        for s, acc in zip(updated, refs, strict=True):
            qp.com_z.set_reference(acc)
            ref.assembly.assemble(s)
        return len(states)

    def solve():
        problem = qpc.problem
        for s, acc in zip(updated, refs, strict=True):
            qp.com_z.set_reference(acc)
            ref.assembly.assemble(s)
            ref.solver.solve(problem, False, True)
        return len(states)

    def torques():
        x = np.zeros(4)
        for s in updated:
            tau = s.mass_matrix @ x
            tau += s.bias
        return len(states)

    timed = interleaved(
        {
            "closed_form": loop(cf),
            "qp": loop(qp_auto),
            "qp_python": loop(qp),
            "pinocchio": pinocchio_terms,
            "pinocchio_floor": pinocchio_floor,
            "assembly": assembly,
            "assembly_and_solve": solve,
            "torques": torques,
        },
        repeats,
    )
    cf_us, qp_us = timed["closed_form"]["median"], timed["qp"]["median"]
    breakdown = {
        "pinocchio_us": timed["pinocchio"]["median"],
        "task_assembly_us": timed["assembly"]["median"],
        "qp_update_solve_us": timed["assembly_and_solve"]["median"] - timed["assembly"]["median"],
        "torques_us": timed["torques"]["median"],
        "computeAllTerms_alone_us": timed["pinocchio_floor"]["median"],
    }
    return {
        "closed_form_step_us": cf_us,
        "qp_step_us": qp_us,
        "qp_python_step_us": timed["qp_python"]["median"],  # the Python reference's
        "qp_over_closed_form": qp_us / cf_us,
        "closed_form_step": timed["closed_form"],
        "qp_step": timed["qp"],
        "qp_breakdown": breakdown,
        "max_abs_qdd_difference": worst,
        "states": len(states),
    }


def whole_jump(dts: tuple[float, ...], repeats: int) -> dict:
    """Comparison 2: wall time of one simulated jump per solver and dt (com-zmp, ideal)."""
    models = wbc.jumper.load_models()
    runs = {}
    cases = [(solver, dt) for dt in dts for solver in ("closed-form", "qp")]
    # the same QP jump on the Python references (controllers, integrator, flight control)
    cases.append(("qp-reference", dts[0]))
    # and the jump with --limits (the contact QP in push-off and landing)
    cases.append(("qp-limits", dts[0]))
    results: dict[tuple, list[float]] = {c: [] for c in cases}
    simulated: dict[tuple, float] = {}
    status: dict[tuple, str] = {}
    for r in range(repeats):
        for k in range(len(cases)):
            solver, dt = cases[(r + k) % len(cases)]
            params = JumpParameters(dt=dt, limits=solver == "qp-limits")
            references = on_references() if solver == "qp-reference" else contextlib.nullcontext()
            with references:
                start = time.perf_counter()
                kind = solver.removesuffix("-reference").removesuffix("-limits")
                result = Simulator("com-zmp", kind, "ideal", params, models).run()
                results[(solver, dt)].append(time.perf_counter() - start)
            simulated[(solver, dt)] = float(result.summary["duration"])
            status[(solver, dt)] = result.status
    for solver, dt in cases:
        st = stats(results[(solver, dt)])
        runs[f"{solver}@{dt * 1e3:g}ms"] = {
            "solver": solver,
            "dt_ms": dt * 1e3,
            "wall_s": st["median"],
            "wall_s_iqr": st["iqr"],
            "simulated_s": simulated[(solver, dt)],
            "realtime_factor": simulated[(solver, dt)] / st["median"],
            "steps": int(round(simulated[(solver, dt)] / dt)),
            "status": status[(solver, dt)],
        }
    qp1, limits1 = runs["qp@1ms"], runs["qp-limits@1ms"]
    return {
        "runs": runs,
        "sim_realtime_factor": qp1["realtime_factor"],
        "limits_sim_realtime_factor": limits1["realtime_factor"],
    }


def cli_simulate(repeats: int) -> dict:
    """``jumper simulate`` end to end (a new process: imports, the run, figures, animation).

    The default run into a fresh folder each time, then with ``--no-animation`` and with
    ``--no-figures --no-animation``, interleaved; median wall seconds of each.
    """
    import subprocess
    import sys
    import tempfile

    variants = {
        "cli_simulate_s": [],
        "cli_simulate_no_animation_s": ["--no-animation"],
        "cli_simulate_files_only_s": ["--no-animation", "--no-figures"],
    }
    samples: dict[str, list[float]] = {k: [] for k in variants}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(repeats):
            for key, extra in variants.items():
                out = f"{tmp}/{key}-{r}"
                start = time.perf_counter()
                subprocess.run(
                    [sys.executable, "-m", "jumper", "simulate", "--out", out, *extra],
                    check=True,
                    capture_output=True,
                )
                samples[key].append(time.perf_counter() - start)
    return {key: stats(values)["median"] for key, values in samples.items()}
