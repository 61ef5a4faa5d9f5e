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
    """``(J_c[axis], c̈_des - drift[axis])``, ``c̈_des = a + kp (p - c) + kd (v - ċ)``."""
    i = "xyz".index(task.axis)
    des = (
        task.acceleration
        + task.kp * (task.position - state.com[i])
        + task.kd * (task.velocity - state.com_velocity[i])
    )
    return TaskRows(state.com_jacobian[i : i + 1, :].copy(), np.array([des - state.com_drift[i]]))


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
