"""Comparison: MuJoCo stepping the same body (issue 29, item 2), in this interpreter.

The body is ``urdf/jumper.urdf`` read by MuJoCo's own URDF import (``mujoco.MjSpec``), with
what the URDF does not say added the way our flight model has it: a planar base on the foot
(slides along x and z, a hinge about y, ``q_xF, q_zF, q_alpha`` in that order), the toe as a
sphere of 5 mm at the foot's origin (the toe F), a ground plane, and the segments' static
fusion off (MuJoCo would fuse the root into the world). It starts at the paper's crouch at
rest, on its toe, and is stepped at 1 ms with MuJoCo's own integrator (its default, semi-implicit
Euler) and contact, for the simulated time of our paper jump, while a PD (kp 400, kd 40, the
flight's gains) holds the joints at the crouch: from a Python loop (``mj_step`` and the PD each
step, as our simulator's loop is Python) and in MuJoCo's C ``rollout`` (open loop, torques 0).
No controller QP, no event location: what stepping the bare body costs.
"""

from __future__ import annotations

import time

import numpy as np

from sim.simulator import JumpParameters, initial_crouch

from .timing import stats

TOE_RADIUS = 5e-3
"""The toe's contact sphere [m]: the body starts this high, resting on it."""
HOWTO = "pip install -e '.[bench]' (mujoco is in the bench extra)"


def jumper_mjcf(models):
    """The MuJoCo model of the jumper (module docstring) and the qpos of the crouch on its toe."""
    import mujoco

    spec = mujoco.MjSpec.from_file(str(models.urdf_path))
    spec.compiler.fusestatic = False
    spec.option.timestep = 1e-3
    foot = spec.body("foot")
    for name, kind, axis in (
        ("x_F", mujoco.mjtJoint.mjJNT_SLIDE, (1.0, 0.0, 0.0)),
        ("z_F", mujoco.mjtJoint.mjJNT_SLIDE, (0.0, 0.0, 1.0)),
        ("alpha", mujoco.mjtJoint.mjJNT_HINGE, (0.0, 1.0, 0.0)),
    ):
        foot.add_joint(name=name, type=kind, axis=axis)
    foot.add_geom(name="toe", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=(TOE_RADIUS, 0.0, 0.0))
    spec.worldbody.add_geom(
        name="ground", type=mujoco.mjtGeom.mjGEOM_PLANE, size=(5.0, 5.0, 0.1), friction=(0.8, 0, 0)
    )
    model = spec.compile()
    q_stance = initial_crouch(models, JumpParameters().push_off.crouch)  # (alpha, beta, ...)
    qpos = np.r_[models.toe_x, TOE_RADIUS, q_stance]
    return model, qpos


def mujoco_jump(models, simulated_s: float, repeats: int) -> dict:
    """MuJoCo's µs per 1 ms step and real-time factor over ``simulated_s`` seconds."""
    try:
        import mujoco
    except ImportError:
        return {"available": False, "how_to_install": HOWTO}
    model, qpos0 = jumper_mjcf(models)
    data = mujoco.MjData(model)
    steps = int(round(simulated_s / model.opt.timestep))
    hold = qpos0[3:].copy()
    kp, kd = JumpParameters().flight.kp, JumpParameters().flight.kd

    def run() -> tuple[float, float]:
        mujoco.mj_resetData(model, data)
        data.qpos[:] = qpos0
        qpos, qvel, force = data.qpos, data.qvel, data.qfrc_applied
        start = time.perf_counter()
        for _ in range(steps):
            force[3:] = kp * (hold - qpos[3:]) - kd * qvel[3:]
            mujoco.mj_step(model, data)
        return time.perf_counter() - start, float(data.qpos[1])

    def rollout() -> float:
        from mujoco import rollout as mj_rollout

        state = np.zeros(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS))
        mujoco.mj_resetData(model, data)
        data.qpos[:] = qpos0
        mujoco.mj_getState(model, data, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        start = time.perf_counter()
        mj_rollout.rollout(model, data, state[None, :], nstep=steps)
        return time.perf_counter() - start

    run()  # warm up
    loop, heights = [], []
    for _ in range(repeats):
        wall, z = run()
        loop.append(wall)
        heights.append(z)
    rolled = [rollout() for _ in range(repeats)]
    st, sr = stats(loop), stats(rolled)
    return {
        "available": True,
        "version": mujoco.__version__,
        "simulated_s": simulated_s,
        "steps": steps,
        "step_us": st["median"] / steps * 1e6,
        "step_us_iqr": [x / steps * 1e6 for x in st["iqr"]],
        "realtime_factor": simulated_s / st["median"],
        "rollout_step_us": sr["median"] / steps * 1e6,
        "rollout_realtime_factor": simulated_s / sr["median"],
        "final_z_F": heights[-1],
        "nq": int(model.nq),
    }
