"""Comparisons 4 and 5: the QP tick on growing robots, and QP backends on the same QPs."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

import wbc
from sim.simulator import JumpParameters
from sim.toe.controllers import LandingController
from wbc.robots import load_example_robot

from .control import pushoff_states
from .timing import SEED, interleaved, reference

SCALING_ROBOTS = ("ur5", "solo12", "g1", "talos")


def _scaling_controller(model: pin.Model, on_reference: bool = False):
    names = [model.names[i] for i in range(1, model.njoints) if model.joints[i].nv == 1]
    q_ref = pin.neutral(model)
    ref = {n: float(q_ref[model.joints[model.getJointId(n)].idx_q]) for n in names}
    tasks = [wbc.ComTask(axis, acceleration=0.1) for axis in ("x", "y", "z")]
    posture = wbc.PostureTask(ref, kp=16.0, kd=8.0)
    # the free-flyer's base is in no posture row: a damping keeps the Hessian definite (1e-6
    # is below ProxSuite's dual-infeasibility tolerance and gets the QP declared unbounded)
    qp = wbc.QPController(model, tasks, [posture], damping=1e-3)
    return reference().on_reference(qp) if on_reference else qp


def _random_states(model: pin.Model, n: int, rng) -> list[tuple[np.ndarray, np.ndarray]]:
    lo = model.lowerPositionLimit.clip(-3.0, 3.0)
    hi = model.upperPositionLimit.clip(-3.0, 3.0)
    out = []
    for _ in range(n):
        q = pin.randomConfiguration(model, lo, hi)
        out.append((q, rng.normal(scale=0.3, size=model.nv)))
    return out


def scaling(n_states: int, repeats: int, robots=SCALING_ROBOTS) -> list[dict]:
    """Comparison 4: one QP tick (state, COM + posture QP, torques) on growing robots.

    ``qp_step_us`` is the engine's (``wbc._core``); ``python_step_us`` is the same controller's
    on the Python reference (``tests/reference``, :func:`tests.reference.on_reference`), timed
    in the same interleaved run.
    """
    rng = np.random.default_rng(SEED)
    loops = {}
    sizes = {}
    models = {"jumper": wbc.jumper.load_models().stance}
    for name in robots:
        models[name] = load_example_robot(name)
    for name, model in models.items():
        states = _random_states(model, n_states, rng)
        for key, on_reference in ((name, False), (f"{name}/python", True)):
            qp = _scaling_controller(model, on_reference)
            for q, v in states:
                qp.solve(q, v)

            def run(qp=qp, states=states):
                for q, v in states:
                    qp.solve(q, v)
                return len(states)

            loops[key] = run
        sizes[name] = model.nv
    timed = interleaved(loops, repeats)
    return [
        {
            "robot": n,
            "nv": sizes[n],
            "qp_step_us": timed[n]["median"],
            "iqr": timed[n]["iqr"],
            "python_step_us": timed[f"{n}/python"]["median"],
        }
        for n in sorted(models, key=lambda n: sizes[n])
    ]


# -- QP backends -----------------------------------------------------------------------------------
def _landing_problems(models, n: int):
    """Equality-constrained QPs of the landing controller at seeded states.

    ZMP and COM x hard, COM z and posture soft: H is positive definite, as quadprog needs.
    """
    p = JumpParameters()
    ctl = LandingController.from_parameters(models, "qp", p, 0.8)
    out = []
    for q, v, t in pushoff_states(models, n, SEED + 1):
        qdd, _ = ctl(q, v, t)
        pr = ctl.qp.problem
        out.append((pr.H.copy(), pr.g.copy(), pr.A.copy(), pr.b.copy(), qdd.copy()))
    return out


def backends(models, n: int, repeats: int) -> dict:
    """Comparison 5: ProxSuite dense (warm-started, and a new object per solve) vs qpsolvers."""
    import proxsuite

    proxsuite_qp = reference("solver").proxsuite_qp  # the controller's SolverSettings
    problems = _landing_problems(models, n)
    nv, n_eq = problems[0][0].shape[0], problems[0][2].shape[0]
    qp = proxsuite_qp(nv, n_eq)
    H, g, A, b, _ = problems[0]
    qp.init(H, g, A, b, None, None, None)
    qp.solve()
    qp.settings.initial_guess = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
    answers = {}

    def prox_warm():
        xs = []
        for H, g, A, b, _ in problems:
            qp.update(H, g, A, b, None, None, None)
            qp.solve()
            xs.append(qp.results.x.copy())
        answers["proxsuite_dense_warm"] = xs
        return len(problems)

    def prox_new():
        xs = []
        for H, g, A, b, _ in problems:
            fresh = proxsuite_qp(nv, n_eq)
            fresh.init(H, g, A, b, None, None, None)
            fresh.solve()
            xs.append(fresh.results.x.copy())
        answers["proxsuite_dense_new_object"] = xs
        return len(problems)

    candidates = {"proxsuite_dense_warm": prox_warm, "proxsuite_dense_new_object": prox_new}
    missing = {}
    try:
        import qpsolvers
    except ImportError:
        qpsolvers = None
        missing["qpsolvers"] = "pip install 'jumper[bench]' (qpsolvers, daqp, quadprog, osqp)"
    if qpsolvers is not None:
        for solver in ("daqp", "quadprog", "osqp"):
            if solver not in qpsolvers.available_solvers:
                missing[solver] = f"pip install {solver}"
                continue
            opts = {"eps_abs": 1e-10, "eps_rel": 1e-10, "polish": True} if solver == "osqp" else {}

            def run(solver=solver, opts=opts):
                xs = []
                for H, g, A, b, _ in problems:
                    xs.append(qpsolvers.solve_qp(H, g, A=A, b=b, solver=solver, **opts))
                answers[solver] = xs
                return len(problems)

            candidates[solver] = run
    timed = interleaved(candidates, repeats)
    out = {}
    for name, st in timed.items():
        xs = answers[name]
        err = max(
            (float(np.abs(x - ref).max()) if x is not None else math.inf)
            for x, (*_, ref) in zip(xs, problems, strict=True)
        )
        out[name] = {"solve_us": st["median"], "iqr": st["iqr"], "max_abs_diff_to_proxsuite": err}
        out[name]["same_answer"] = err <= 1e-6
    for name, how in missing.items():
        out[name] = {"available": False, "how_to_install": how}
    return {"problems": len(problems), "nv": nv, "n_eq": n_eq, "solvers": out}
