"""The reference rows of the built-in tasks, in numpy (the engine's are ``TaskBlock`` in C++).

The shipped :class:`wbc.ComTask`, :class:`wbc.ZmpTask` and :class:`wbc.PostureTask` take their
rows from the engine (their one formula); these are the same equations written again in Python
from the state's Pinocchio terms, for the reference backends and the tests.
"""

from __future__ import annotations

import numpy as np

import wbc
from wbc.tasks.base import TaskRows


def com_rows(task: wbc.ComTask, state) -> TaskRows:
    """``(J_c[axes], c̈_des - drift[axes])``, ``c̈_des = a + kp (p - c) + kd (v - ċ)`` per axis."""
    axes = ["xyz".index(a) for a in task.axis]
    c, vc, drift, kp, kd = state.com, state.com_velocity, state.com_drift, task.kp, task.kd
    refs = zip(
        axes, task.acceleration_values, task.position_values, task.velocity_values, strict=True
    )
    b = [a + kp * (p - c[i]) + kd * (v - vc[i]) - drift[i] for i, a, p, v in refs]
    return TaskRows(state.com_jacobian[axes, :].copy(), np.array(b))


def zmp_rows(task: wbc.ZmpTask, state) -> TaskRows:
    """The ZMP row ``(N - p D) / (m g) = 0``: one weighted sum of the rows of ``A_G``."""
    s = 1.0 / (state.mass * state.gravity)
    cx, cy, cz = state.com.tolist()
    zc = cz - task.ground_height
    if task.axis == "x":
        off = cx - task.point
        w = np.array((-zc * s, 0.0, off * s, 0.0, -s, 0.0))
    else:
        off = cy - task.point
        w = np.array((0.0, -zc * s, off * s, s, 0.0, 0.0))
    b = -off - float(w @ state.centroidal_drift)
    return TaskRows((w @ state.centroidal_map)[None, :], np.array([b]))


def posture_rows(task: wbc.PostureTask, state) -> TaskRows:
    """Selection rows and ``kp (q_ref - q) - kd q̇`` per joint."""
    model = state.model
    A = np.zeros((task.dim, model.nv))
    b = np.zeros(task.dim)
    for k, (joint, ref) in enumerate(zip(task.joints, task.reference_values, strict=True)):
        iv = state.velocity_index(joint)
        iq = model.joints[model.getJointId(joint)].idx_q
        A[k, iv] = 1.0
        b[k] = task.kp * (ref - state.q[iq]) - task.kd * state.v[iv]
    return TaskRows(A, b)


ROWS = {wbc.ComTask: com_rows, wbc.ZmpTask: zmp_rows, wbc.PostureTask: posture_rows}


def reference_rows(task, state) -> TaskRows:
    """A task's rows: the reference formula for a built-in (exactly its class), else its own."""
    rows = ROWS.get(type(task))
    return rows(task, state) if rows is not None else task.rows(state)


def joint_range_rows(limit: wbc.JointRangeLimit, state):
    """The tighter of the position and velocity barriers, per joint (numpy)."""
    iq, iv, lo_q, hi_q, vmax = limit.barrier_terms(state)
    k, q, v = limit.rate, state.q[iq], state.v[iv]
    up = np.minimum(k * k * (hi_q - q) - 2.0 * k * v, k * (vmax - v))
    lo = np.maximum(-k * k * (q - lo_q) - 2.0 * k * v, -k * (vmax + v))
    C = np.zeros((limit.dim, state.model.nv))
    C[np.arange(limit.dim), iv] = 1.0
    return wbc.LimitRows(C, lo, up)


def coordinate_barrier_rows(limit: wbc.CoordinateBarrier, state):
    """``q̈_i >= -rate² (q_i - lower) - 2 rate q̇_i`` (numpy)."""
    C = np.zeros((1, state.model.nv))
    C[0, limit.index] = 1.0
    i, r = limit.index, limit.rate
    low = -r * r * (state.q[i] - limit.lower) - 2.0 * r * state.v[i]
    return wbc.LimitRows(C, np.array([low]), np.array([np.inf]))


LIMIT_ROWS = {wbc.JointRangeLimit: joint_range_rows, wbc.CoordinateBarrier: coordinate_barrier_rows}


def reference_limit_rows(limit, state):
    """A limit's rows: the reference formula where the engine has the class's, else its own."""
    rows = LIMIT_ROWS.get(type(limit))
    return rows(limit, state) if rows is not None else limit.rows(state)
