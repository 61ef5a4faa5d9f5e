"""``jumper bench``: timings measured side by side in one run (interleaved, repeated, medians).

Five comparisons (see ``docs/performance.md`` for the numbers and the machine):

1. control step on the same seeded push-off states: the closed form (Eq. 17) against the QP
   controller (the same three tasks hard, the Eq. 15 coupling as regularization), each the whole
   tick of :class:`sim.controllers.PushOffController` (Pinocchio terms, task rows, solve, Eq. 18
   torques), with a breakdown of the QP tick;
2. a whole jump (push-off, flight, landing) per solver at dt = 1, 0.5 and 0.25 ms;
3. peers on the same problem (jumper URDF, point contact at the toe, COM task, posture task):
   PlaCo and TSID, each run in its own interpreter (both pin their own Pinocchio);
4. scaling: the same QP (COM task, posture regularization, torques) on example robots;
5. QP backends on the same QPs: ProxSuite dense (warm-started object) against qpsolvers'
   backends that are installed (daqp, quadprog, osqp), answers checked equal.

Every number is a median over repeats of an inner loop over states; the spread is the
interquartile range of the repeats. Comparisons are interleaved: each repeat times every
candidate once, in rotating order, so drift of the machine hits all of them alike.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from importlib import metadata
from pathlib import Path

import numpy as np
import pinocchio as pin

import wbc
from wbc.robots import load_example_robot

from .controllers import PushOffController
from .exceptions import InvalidParameter
from .simulate import JumpParameters, Simulator, initial_crouch

SEED = 20261213
PEERS = ("placo", "tsid")
PEER_HOWTO = {
    "placo": "python3 -m venv /tmp/venv-placo && /tmp/venv-placo/bin/pip install placo "
    "(PlaCo pins pin==3.8.0, so it cannot share jumper's venv), then "
    "jumper bench --peer-python placo=/tmp/venv-placo/bin/python",
    "tsid": "python3 -m venv /tmp/venv-tsid && printf 'pin==4.0.0\\nlibpinocchio==4.0.0\\n' > "
    "/tmp/c.txt && PIP_CONSTRAINT=/tmp/c.txt /tmp/venv-tsid/bin/pip install tsid "
    "(~4 min source build of libtsid; tsid built against pin 4.1 crashes), then "
    "jumper bench --peer-python tsid=/tmp/venv-tsid/bin/python",
}
SCALING_ROBOTS = ("ur5", "solo12", "g1", "talos")


# -- timing ------------------------------------------------------------------------------------
def _stats(samples: list[float]) -> dict:
    a = np.asarray(samples, dtype=float)
    q1, med, q3 = np.percentile(a, [25, 50, 75])
    return {"median": float(med), "iqr": [float(q1), float(q3)], "min": float(a.min()), "n": a.size}


def interleaved(candidates: dict[str, Callable[[], int]], repeats: int) -> dict[str, dict]:
    """Time each candidate ``repeats`` times in rotating order; µs per item (median, IQR).

    A candidate runs its inner loop and returns how many items it processed.
    """
    names = list(candidates)
    samples: dict[str, list[float]] = {n: [] for n in names}
    for r in range(repeats):
        for k in range(len(names)):
            name = names[(r + k) % len(names)]
            start = time.perf_counter()
            count = candidates[name]()
            samples[name].append((time.perf_counter() - start) / count * 1e6)
    return {n: _stats(s) for n, s in samples.items()}


# -- the seeded push-off states ------------------------------------------------------------------
def pushoff_states(models: wbc.JumperModels, n: int, seed: int = SEED):
    """``n`` seeded states around the push-off: (q, v, t) near the crouch, joints moving."""
    p = JumpParameters()
    q0 = initial_crouch(models, p.crouch)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        q = q0 + rng.normal(scale=0.05, size=4)
        v = rng.normal(scale=0.5, size=4)
        out.append((q, v, float(rng.uniform(0.0, p.pushoff_duration))))
    return out


def _pushoff_controllers(models):
    p = JumpParameters()
    data = models.stance.createData()
    q0 = initial_crouch(models, p.crouch)
    profile = p.profile(pin.centerOfMass(models.stance, data, q0)[2])
    out = {
        solver: PushOffController(models, "com-zmp", solver, profile, p.c1, p.c2, p.C1)
        for solver in ("closed-form", "qp")
    }
    # the breakdown times the Python backend's parts (the compiled tick is one C++ call)
    out["qp-python"] = PushOffController(
        models, "com-zmp", "qp", profile, p.c1, p.c2, p.C1, backend="python"
    )
    return out


def control_step(models, states, repeats: int) -> dict:
    """Comparison 1: the whole push-off tick, closed form vs QP, and the QP's breakdown."""
    ctl = _pushoff_controllers(models)
    cf, qp_auto, qp = ctl["closed-form"], ctl["qp"], ctl["qp-python"]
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
            qpc._assemble(s)
        return len(states)

    def solve():
        problem = qpc.problem
        for s, acc in zip(updated, refs, strict=True):
            qp.com_z.set_reference(acc)
            qpc._assemble(s)
            qpc._solve_with(False, problem, False, True)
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
        "qp_backend": qp_auto.qp.backend,
        "qp_python_step_us": timed["qp_python"]["median"],
        "qp_over_closed_form": qp_us / cf_us,
        "closed_form_step": timed["closed_form"],
        "qp_step": timed["qp"],
        "qp_breakdown": breakdown,
        "max_abs_qdd_difference": worst,
        "states": len(states),
    }


# -- whole jump ------------------------------------------------------------------------------------
@contextlib.contextmanager
def _backend(name: str | None):
    """``JUMPER_BACKEND=name`` inside the block (nothing when ``name`` is None)."""
    if name is None:
        yield
        return
    before = os.environ.get("JUMPER_BACKEND")
    os.environ["JUMPER_BACKEND"] = name
    try:
        yield
    finally:
        if before is None:
            del os.environ["JUMPER_BACKEND"]
        else:
            os.environ["JUMPER_BACKEND"] = before


def whole_jump(dts: tuple[float, ...], repeats: int) -> dict:
    """Comparison 2: wall time of one simulated jump per solver and dt (com-zmp, ideal)."""
    models = wbc.load_models()
    runs = {}
    cases = [(solver, dt) for dt in dts for solver in ("closed-form", "qp")]
    # the same QP jump with the pure-Python backend, where the compiled one is the default
    cases.append(("qp-python", dts[0]))
    results: dict[tuple, list[float]] = {c: [] for c in cases}
    simulated: dict[tuple, float] = {}
    status: dict[tuple, str] = {}
    for r in range(repeats):
        for k in range(len(cases)):
            solver, dt = cases[(r + k) % len(cases)]
            params = JumpParameters(dt=dt)
            with _backend("python" if solver == "qp-python" else None):
                start = time.perf_counter()
                result = Simulator(
                    "com-zmp", solver.removesuffix("-python"), "ideal", params, models
                ).run()
                results[(solver, dt)].append(time.perf_counter() - start)
            simulated[(solver, dt)] = float(result.summary["duration"])
            status[(solver, dt)] = result.status
    for solver, dt in cases:
        st = _stats(results[(solver, dt)])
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
    qp1 = runs["qp@1ms"]
    return {"runs": runs, "sim_realtime_factor": qp1["realtime_factor"]}


# -- peers -----------------------------------------------------------------------------------------
def _our_peer_problem(models, backend: str = "auto"):
    """Ours on the peers' problem: COM x, z hard, posture soft (weight 1e-2), torques."""
    p = JumpParameters()
    com_x, com_z = wbc.ComTask("x"), wbc.ComTask("z")
    posture = wbc.PostureTask(dict(zip(wbc.robot.JOINT_NAMES, p.crouch, strict=True)), 16.0, 8.0)
    qp = wbc.QPController(models.stance, [com_x, com_z], [posture], backend=backend)

    def step(q, v, acc):
        com_x.set_reference(acc[0])
        com_z.set_reference(acc[2])
        return qp.solve(q, v)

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


def peers(models, states, repeats: int, explicit: dict[str, str]) -> dict:
    """Comparison 3: PlaCo and TSID against ours on the same states and tasks."""
    accs = [(0.0, 0.0, 5.0 * math.sin(7.0 * t)) for _, _, t in states]
    step = _our_peer_problem(models)
    step_python = _our_peer_problem(models, "python")
    peer_states = [(q, v, a) for (q, v, _), a in zip(states, accs, strict=True)]
    for s in peer_states:
        step(*s)
        step_python(*s)
    spec = {
        "urdf": str(models.urdf_path),
        "toe_x": models.toe_x,
        "crouch": list(JumpParameters().crouch),
        "states": [(q.tolist(), v.tolist(), list(a)) for q, v, a in peer_states],
        "repeats": repeats,
    }
    pythons = {name: peer_python(name, explicit) for name in PEERS}
    out: dict[str, dict] = {}
    ours_samples: list[float] = []
    python_samples: list[float] = []
    peer_samples: dict[str, list[float]] = {n: [] for n, py in pythons.items() if py}
    errors: dict[str, str] = {}
    with tempfile.TemporaryDirectory() as tmp:
        spec_path = Path(tmp) / "states.json"
        spec_path.write_text(json.dumps(spec))
        # interleave: ours, then each peer's process (which repeats its own loop), three rounds
        for _ in range(3):
            start = time.perf_counter()
            for _ in range(repeats):
                for s in peer_states:
                    step(*s)
            ours_samples.append((time.perf_counter() - start) / repeats / len(states) * 1e6)
            start = time.perf_counter()
            for _ in range(repeats):
                for s in peer_states:
                    step_python(*s)
            python_samples.append((time.perf_counter() - start) / repeats / len(states) * 1e6)
            for name in list(peer_samples):
                script = Path(__file__).with_name(f"peer_{name}.py")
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
                    peer_samples[name] += json.loads(lines[-1])["samples_us"]
                except Exception as exc:  # a broken peer install must not stop the benchmark
                    errors[name] = f"{type(exc).__name__}: {exc}"
                    del peer_samples[name]
    ours = _stats(ours_samples)
    out["jumper"] = {"step_us": ours["median"], "ratio_to_ours": 1.0, "iqr": ours["iqr"]}
    py = _stats(python_samples)  # ours on the pure-Python backend, where auto is compiled
    out["jumper-python"] = {
        "step_us": py["median"],
        "ratio_to_ours": py["median"] / ours["median"],
        "iqr": py["iqr"],
    }
    for name in PEERS:
        if name in peer_samples:
            st = _stats(peer_samples[name])
            out[name] = {
                "step_us": st["median"],
                "ratio_to_ours": st["median"] / ours["median"],
                "iqr": st["iqr"],
                "python": pythons[name],
            }
        else:
            entry = {"available": False, "how_to_install": PEER_HOWTO[name]}
            if name in errors:
                entry["error"] = errors[name]
            out[name] = entry
    return out


# -- scaling ---------------------------------------------------------------------------------------
def _scaling_controller(model: pin.Model, backend: str = "auto"):
    names = [model.names[i] for i in range(1, model.njoints) if model.joints[i].nv == 1]
    q_ref = pin.neutral(model)
    ref = {n: float(q_ref[model.joints[model.getJointId(n)].idx_q]) for n in names}
    tasks = [wbc.ComTask(axis, acceleration=0.1) for axis in ("x", "y", "z")]
    posture = wbc.PostureTask(ref, kp=16.0, kd=8.0)
    # the free-flyer's base is in no posture row: a damping keeps the Hessian definite (1e-6
    # is below ProxSuite's dual-infeasibility tolerance and gets the QP declared unbounded)
    return wbc.QPController(model, tasks, [posture], damping=1e-3, backend=backend)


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

    ``qp_step_us`` is the default ("auto") backend's, named in ``backend`` (the compiled one
    needs 1-DoF or planar joints: the free flyers run in Python); ``python_step_us`` is the
    pure-Python backend's, timed in the same interleaved run.
    """
    rng = np.random.default_rng(SEED)
    loops = {}
    sizes = {}
    backend = {}
    models = {"jumper": wbc.load_models().stance}
    for name in robots:
        models[name] = load_example_robot(name)
    for name, model in models.items():
        states = _random_states(model, n_states, rng)
        for key, which in ((name, "auto"), (f"{name}/python", "python")):
            qp = _scaling_controller(model, which)
            for q, v in states:
                qp.solve(q, v)

            def run(qp=qp, states=states):
                for q, v in states:
                    qp.solve(q, v)
                return len(states)

            loops[key] = run
            if which == "auto":
                backend[name] = qp.backend
        sizes[name] = model.nv
    timed = interleaved(loops, repeats)
    return [
        {
            "robot": n,
            "nv": sizes[n],
            "backend": backend[n],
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
    from .controllers import LandingController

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

    problems = _landing_problems(models, n)
    nv, n_eq = problems[0][0].shape[0], problems[0][2].shape[0]
    qp = wbc.qp.proxsuite_qp(nv, n_eq)  # the controller's settings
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
            fresh = wbc.qp.proxsuite_qp(nv, n_eq)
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


# -- machine -----------------------------------------------------------------------------------
def machine() -> dict:
    """nproc, CPU model, Python and the versions of the packages that are timed."""
    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    versions = {}
    for dist in ("pin", "proxsuite", "numpy", "example-robot-data", "qpsolvers", "daqp"):
        try:
            versions[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            versions[dist] = None
    versions["quadprog"] = _version("quadprog")
    versions["osqp"] = _version("osqp")
    return {
        "nproc": os.cpu_count(),
        "cpu": cpu,
        "python": platform.python_version(),
        "platform": platform.platform(),
        "packages": versions,
    }


def _version(dist: str) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


# -- the whole benchmark -------------------------------------------------------------------------
def run(quick: bool = False, peer_pythons: dict[str, str] | None = None, log=print) -> dict:
    """Run every comparison and return the results (the JSON that ``--json`` writes)."""
    models = wbc.load_models()
    n_states = 40 if quick else 200
    repeats = 7 if quick else 21
    states = pushoff_states(models, n_states)
    out: dict = {"quick": quick, "machine": machine(), "seed": SEED}
    log("control step (push-off, com-zmp) ...")
    out.update(control_step(models, states, repeats))
    log("whole jump ...")
    jump = whole_jump((1e-3,) if quick else (1e-3, 5e-4, 2.5e-4), 3 if quick else 5)
    out["sim"] = jump["runs"]
    out["sim_realtime_factor"] = jump["sim_realtime_factor"]
    log("peers ...")
    out["peers"] = peers(models, states[:40], 5 if quick else 20, peer_pythons or {})
    log("scaling ...")
    out["scaling"] = scaling(10 if quick else 40, 5 if quick else 15)
    log("QP backends ...")
    out["qp_backends"] = backends(models, 20 if quick else 100, 5 if quick else 15)
    return out


def table(r: dict) -> str:
    """A plain-text table of the results."""
    lines = []
    m = r["machine"]
    lines.append(f"machine: {m['cpu']}, {m['nproc']} cores, Python {m['python']}")
    lines.append("")
    lines.append("1. control step, push-off com-zmp (median µs per tick, same states)")
    for key, label in (("closed_form_step", "closed form Eq. 17"), ("qp_step", "QP (ProxSuite)")):
        st = r[key]
        lines.append(
            f"   {label:28s} {st['median']:8.1f}   IQR {st['iqr'][0]:.1f}-{st['iqr'][1]:.1f}"
        )
    lines.append(f"   {'QP / closed form':28s} {r['qp_over_closed_form']:8.2f}")
    lines.append(f"   QP backend: {r['qp_backend']}")
    lines.append(f"   {'QP, Python backend':28s} {r['qp_python_step_us']:8.1f}")
    lines.append("   breakdown of the Python backend's tick:")
    for k, v in r["qp_breakdown"].items():
        lines.append(f"     {k:26s} {v:8.1f}")
    lines.append(f"   max |qdd_QP - qdd_closed_form| = {r['max_abs_qdd_difference']:.1e} rad/s^2")
    lines.append("")
    lines.append("2. whole jump, com-zmp ideal (median wall time)")
    for name, run_ in r["sim"].items():
        lines.append(
            f"   {name:18s} wall {run_['wall_s']:7.3f} s  simulated {run_['simulated_s']:.3f} s  "
            f"x{run_['realtime_factor']:5.1f} real time  ({run_['status']})"
        )
    lines.append(f"   sim_realtime_factor (qp, 1 ms) = {r['sim_realtime_factor']:.1f}")
    lines.append("")
    lines.append("3. peers: jumper URDF, toe contact, COM task, posture task (µs per step)")
    for name, p in r["peers"].items():
        if p.get("available", True):
            lines.append(f"   {name:14s} {p['step_us']:8.1f}   x{p['ratio_to_ours']:.2f} ours")
        else:
            lines.append(f"   {name:14s} not available: {p['how_to_install']}")
    lines.append("")
    lines.append("4. scaling: COM + posture QP tick (median µs; default backend, then Python)")
    for s in r["scaling"]:
        lines.append(
            f"   {s['robot']:8s} nv {s['nv']:3d}   {s['qp_step_us']:8.1f} ({s['backend']})"
            f"   python {s['python_step_us']:8.1f}"
        )
    lines.append("")
    b = r["qp_backends"]
    lines.append(
        f"5. QP backends: {b['problems']} landing QPs, nv {b['nv']}, {b['n_eq']} equalities"
    )
    for name, s in b["solvers"].items():
        if s.get("available", True):
            lines.append(
                f"   {name:28s} {s['solve_us']:8.1f} µs   same answer: {s['same_answer']} "
                f"(max diff {s['max_abs_diff_to_proxsuite']:.1e})"
            )
        else:
            lines.append(f"   {name:28s} not available: {s['how_to_install']}")
    return "\n".join(lines)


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
