"""Compiled push-off tick/step (jumper_cxx) vs the Python PushOffController, side by side.

Run from the repository root (see README.md for the venv and the build)::

    PYTHONPATH=.:benchmarks:benchmarks/compiled_tick /tmp/venv-cxx/bin/python \
        benchmarks/compiled_tick/bench_cxx.py [REPEATS]

Prints JSON: agreement with Pinocchio's Python bindings and with the Python controller, then
µs per call of each candidate, interleaved (each repeat times every candidate once).
"""

import json
import statistics
import sys
import time

import jumper_cxx
import numpy as np
import pinocchio as pin
from jumper_bench.control import pushoff_controllers, pushoff_states

import wbc
from sim.integrator import RK4
from sim.simulate import JumpParameters, initial_crouch

N_STATES = 200
REPEATS = int(sys.argv[1]) if len(sys.argv) > 1 else 15

models = wbc.load_models()
model = models.stance
ctl_py = pushoff_controllers(models)["qp"]
prof = ctl_py.profile
states = pushoff_states(models, N_STATES)
p = JumpParameters()
dt = p.dt


def make_cxx():
    return jumper_cxx.PushOff(
        str(models.urdf_path), models.toe_x, ctl_py.C1, [*prof._c, prof.duration, prof.end_jerk]
    )


cxx = make_cxx()
out = {"n_states": N_STATES, "repeats": REPEATS}

# ---------------------------------------------------------------- 1. model and dynamics
data = model.createData()
rng = np.random.default_rng(1)
err_M = err_nle = err_aba = 0.0
for _ in range(20):
    q = rng.uniform(-1.5, 1.5, 4)
    v = rng.normal(scale=2.0, size=4)
    tau = rng.normal(scale=100.0, size=4)
    M_py = pin.crba(model, data, q).copy()
    M_py = np.triu(M_py) + np.triu(M_py, 1).T
    err_M = max(err_M, np.abs(cxx.mass_matrix(q) - M_py).max())
    err_nle = max(err_nle, np.abs(cxx.nle(q, v) - pin.nonLinearEffects(model, data, q, v)).max())
    qn, vn = cxx.rk4(q, v, tau, 0.0)  # h = 0: identity; check aba through a real step below
    k = pin.aba(model, data, q, v, tau)
    qn, vn = cxx.rk4(q, v, tau, 1e-3)
    x = RK4(model, 1).rk4(np.concatenate((q, v)), tau, 1e-3)
    err_aba = max(err_aba, np.abs(np.concatenate((qn, vn)) - x).max())
out["max_abs_err_M"] = err_M
out["max_abs_err_nle"] = err_nle
out["max_abs_err_rk4_step"] = err_aba

# rows of the QP vs the Python controller's assembled problem
st = wbc.RobotState(model)
err_rows = 0.0
for q, v, _ in states[:50]:
    Mc, nlec, Ac, bc = cxx.all_terms(q, v)
    st.update(q, v)
    A_py = np.vstack([task.rows(st).A for task in (ctl_py.com_x, ctl_py.com_z, ctl_py.zmp)])
    ctl_py.com_z.set_reference(0.0)
    b_py = np.concatenate([task.rows(st).b for task in (ctl_py.com_x, ctl_py.com_z, ctl_py.zmp)])
    err_rows = max(err_rows, np.abs(Ac - A_py).max(), np.abs(bc - b_py).max())
    err_rows = max(err_rows, np.abs(Mc - st.mass_matrix).max(), np.abs(nlec - st.bias).max())
out["max_abs_err_state_and_rows"] = err_rows

# ---------------------------------------------------------------- 2. qdd, tau agreement
ctl_py = pushoff_controllers(models)["qp"]  # fresh, same warm-start history as cxx
cxx = make_cxx()
dq = dtau = 0.0
n_ls = 0
iters = []
iters_py = []
for q, v, t in states:
    a_py, tau_py = ctl_py(q, v, t)
    a_c, tau_c = cxx.control(q, v, t)
    dq = max(dq, np.abs(a_c - a_py).max())
    dtau = max(dtau, np.abs(tau_c - tau_py).max())
    n_ls += cxx.last_least_squares
    iters.append(cxx.last_iter)
    iters_py.append(ctl_py.qp._qp.results.info.iter)
out["max_abs_qdd_diff"] = dq
out["max_abs_tau_diff"] = dtau
out["qdd_scale"] = float(max(np.abs(ctl_py(q, v, t)[0]).max() for q, v, t in states[:20]))
out["cxx_least_squares_ticks"] = int(n_ls)
out["qp_iterations_median_cxx_py"] = [statistics.median(iters), statistics.median(iters_py)]
out["qp_iterations_sum_cxx_py"] = [sum(iters), sum(iters_py)]

# closed loop: 250 steps of push-off (it lasts 0.28 s) from the crouch,
# Python (controller + RK4.step) vs C++
ctl_py = pushoff_controllers(models)["qp"]
cxx = make_cxx()
ph = RK4(model, p.integration.stance_substeps)
q0 = initial_crouch(models, p.crouch)
qa, va = q0.copy(), np.zeros(4)
qb, vb = q0.copy(), np.zeros(4)
traj = 0.0
for k in range(250):
    t = k * dt
    a, tau = ctl_py(qa, va, t)
    qa, va = ph.step(qa, va, tau, dt)
    qb, vb, _, _ = cxx.step(qb, vb, t, dt)
    traj = max(traj, np.abs(qa - qb).max(), np.abs(va - vb).max())
out["closed_loop_250_steps_max_state_diff"] = traj

# ---------------------------------------------------------------- 3. timing, side by side
ctl_py = pushoff_controllers(models)["qp"]
cxx = make_cxx()
ph = RK4(model, p.integration.stance_substeps)
zdd = [prof.acceleration(t) for _, _, t in states]
qs = [q for q, _, _ in states]
vs = [v for _, v, _ in states]
ts = [t for _, _, t in states]


def t_py_call():
    for q, v, t in states:
        ctl_py(q, v, t)


def t_py_step():
    for q, v, t in states:
        a, tau = ctl_py(q, v, t)
        ph.step(q, v, tau, dt, a)  # as the simulator: the first RK4 stage reuses q̈


def t_cxx_tick():
    tick = cxx.tick
    for (q, v, _), z in zip(states, zdd, strict=True):
        tick(q, v, z)


def t_cxx_control():
    c = cxx.control
    for q, v, t in states:
        c(q, v, t)


def t_cxx_step():
    s = cxx.step
    for q, v, t in states:
        s(q, v, t, dt)


def t_cxx_run():  # the 200 steps inside C++ (one Python call), from the crouch
    _, _, el = cxx.run(q0, np.zeros(4), 0.0, N_STATES, dt)
    return el


cases = {
    "python PushOffController.__call__": t_py_call,
    "cxx tick(q, v, zdd_ref) from Python": t_cxx_tick,
    "cxx control(q, v, t) from Python": t_cxx_control,
    "python step (controller + RK4.step)": t_py_step,
    "cxx step(q, v, t) from Python": t_cxx_step,
    "cxx run: 200 steps in one C++ call": t_cxx_run,
}
samples = {k: [] for k in cases}
samples["cxx tick timed inside C++"] = []
for f in cases.values():  # warm up
    f()
for _ in range(REPEATS):
    for name, f in cases.items():
        start = time.perf_counter()
        r = f()
        el = time.perf_counter() - start
        samples[name].append(1e6 * el / N_STATES)
    samples["cxx tick timed inside C++"].append(
        1e6 * statistics.median(cxx.time_ticks(qs, vs, ts, 1))
    )
timing = {
    k: {"median_us": statistics.median(v), "min_us": min(v), "max_us": max(v)}
    for k, v in samples.items()
}
out["timing_us_per_call"] = timing
step_us = timing["cxx step(q, v, t) from Python"]["median_us"]
run_us = timing["cxx run: 200 steps in one C++ call"]["median_us"]
py_step_us = timing["python step (controller + RK4.step)"]["median_us"]
n_jump, t_sim = 2465, 2.463
out["whole_jump_estimate"] = {
    "steps": n_jump,
    "simulated_s": t_sim,
    "cxx_step_from_python_s": n_jump * step_us * 1e-6,
    "cxx_step_from_python_x_realtime": t_sim / (n_jump * step_us * 1e-6),
    "cxx_loop_in_cpp_s": n_jump * run_us * 1e-6,
    "cxx_loop_in_cpp_x_realtime": t_sim / (n_jump * run_us * 1e-6),
    "python_stance_step_rate_s": n_jump * py_step_us * 1e-6,
    "python_stance_step_rate_x_realtime": t_sim / (n_jump * py_step_us * 1e-6),
}
print(json.dumps(out, indent=2))
