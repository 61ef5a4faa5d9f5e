"""The extension point: a user's :class:`wbc.Task` and :class:`wbc.Limit` run inside the engine.

Issue 24, item 2: a Python subclass's ``rows(state)`` is called by the engine (``wbc._core``) at
each tick, inside the same stack as the built-ins: in :class:`wbc.QPController`, in
:class:`wbc.ContactQPController` (at every strict level) and in :func:`sim.simulate`. Each user
class here writes the rows of a built-in in its own Python (from the state's Pinocchio terms),
so the same stack written with the built-ins is a second computation of the same answer: they
agree to 1e-10. A user task with no built-in equivalent lands a jump.
"""

import warnings

import numpy as np
import pytest

import sim
import wbc
from sim.toe.limit_controllers import PushOffLimitsController

from .conftest import random_stance_state

pytestmark = pytest.mark.skipif(
    not wbc.compiled_available(), reason=f"wbc._core not built: {wbc.compiled_import_error()}"
)


class UserCom(wbc.Task):
    """The COM's acceleration along an axis (as :class:`wbc.ComTask`), in the user's Python."""

    def __init__(self, axis: str, acceleration: float, name: str):
        self.i = "xyz".index(axis)
        self.acceleration = acceleration
        self.name, self.dim = name, 1

    def rows(self, state):
        i = self.i
        A = state.com_jacobian[i : i + 1].copy()
        return wbc.TaskRows(A, np.array([self.acceleration - state.com_drift[i]]))


class UserAccelerationBound(wbc.Limit):
    """Bounds on joints' accelerations (as :class:`wbc.JointAccelerationLimit`), declared as
    varying: the engine asks for its rows at every tick."""

    def __init__(self, bounds: dict, name: str = "user_qdd"):
        self.bounds, self.name, self.dim = bounds, name, len(bounds)

    def rows(self, state):
        C = np.zeros((self.dim, state.model.nv))
        for k, joint in enumerate(self.bounds):
            C[k, state.velocity_index(joint)] = 1.0
        lo, up = np.array(list(self.bounds.values()), dtype=float).T
        return wbc.LimitRows(C, lo, up)


class UserTorqueLimit(wbc.Limit):
    """``|τ_j| <= bound`` through the contact QP's torque map, over ``x = (q̈, f)``: the rows
    of :class:`wbc.TorqueLimit` (which the engine computes in C++), written by the user."""

    def __init__(self, bound: np.ndarray, name: str = "user_torque"):
        self.bound, self.name, self.dim = np.asarray(bound, dtype=float), name, len(bound)

    def rows(self, state):
        offset = state.torque_offset
        return wbc.LimitRows(state.torque_map.copy(), -self.bound - offset, self.bound - offset)


def close(a, b, tol=1e-10):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape
    err = float(np.abs(a - b).max(initial=0.0))
    assert err <= tol * max(1.0, float(np.abs(b).max(initial=0.0))), err


def test_qp_controller_user_task_and_limit_equal_the_built_ins(models, rng):
    knee = {"knee": (-3.0, 3.0)}

    def make(user: bool):
        com = UserCom if user else (lambda axis, acc, name: wbc.ComTask(axis, acc, name=name))
        tasks = [com("x", 0.4, "cx"), wbc.TaskEntry(com("z", 25.0, "cz"), hard=False)]
        limit = UserAccelerationBound(knee) if user else wbc.JointAccelerationLimit(knee)
        reg = [wbc.CouplingTask.eq15(-1.2)]
        return wbc.QPController(models.stance, tasks, reg, damping=1e-3, limits=[limit])

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no fallback warning, no other
        user, builtin = make(True), make(False)
    bound_hit = 0
    for _ in range(30):
        q, v = random_stance_state(rng)
        a, b = user.solve(q, v), builtin.solve(q, v)
        close(a.qdd, b.qdd)
        close(a.tau, b.tau)
        assert a.status == b.status and a.residuals["cx"] == pytest.approx(b.residuals["cx"])
        bound_hit += abs(abs(b.qdd[2]) - 3.0) < 1e-9
    assert bound_hit >= 5, bound_hit  # the limit binds: its rows are in the answer
    assert user._backend._stack.on_update is not None


@pytest.mark.parametrize("level", [1, 2, 3])
def test_contact_controller_user_task_and_limit_at_every_strict_level(models, level):
    """Three strict levels below the hard one; the user's COM task at ``level``, the user's
    torque limit over (q̈, f): the engine's answer is the built-ins' at the shortcut's ticks
    and at the levels' (a binding torque limit)."""
    bound = 0.45 * models.effort_limit  # binding on the push-off's knee and hip

    def make(user: bool):
        com = UserCom if user else (lambda axis, acc, name: wbc.ComTask(axis, acc, name=name))
        tasks = {1: com("x", 0.0, "cx"), 2: com("z", 6.0, "cz"), 3: wbc.ZmpTask(0.0, name="zmp")}
        if level != 1:  # the user's task where asked, the built-in ComTask("x") otherwise
            tasks[1] = wbc.ComTask("x", 0.0, name="cx")
        if level != 2:
            tasks[2] = wbc.ComTask("z", 6.0, name="cz")
        if level == 3:
            tasks[3] = UserCom("z", 6.0, "cz3") if user else wbc.ComTask("z", 6.0, name="cz3")
        entries = [wbc.TaskEntry(t, priority=p) for p, t in tasks.items()]
        limit = UserTorqueLimit(bound) if user else wbc.TorqueLimit(scale=0.45)
        return wbc.ContactQPController(
            models.flight,
            [wbc.PointContact("foot", "toe", moment=True)],
            entries,
            [wbc.CouplingTask.eq15(1.5)],
            limits=[limit],
            damping=1e-6,
        )

    user, builtin = make(True), make(False)
    assert user.strict and user._backend._stack.on_update is not None  # in the engine
    levels_solved = 0
    rng = np.random.default_rng(level)
    for _ in range(12):
        q, v = wbc.jumper.stance_to_flight(models, *random_stance_state(rng))
        a, b = user.solve(q, v), builtin.solve(q, v)
        close(a.x, b.x)
        assert [lv.met for lv in a.levels] == [lv.met for lv in b.levels]
        for la, lb in zip(a.levels, b.levels, strict=True):
            assert la.residual == pytest.approx(lb.residual, abs=1e-9)
        levels_solved += any(not lv.met for lv in b.levels)
    assert levels_solved >= 1  # some ticks took the levels (the limit binds), not the shortcut


def test_simulate_runs_a_user_limit_inside_the_engine(models):
    """A whole push-off under the user's torque limit equals the built-in TorqueLimit's."""
    bound = 0.6 * models.effort_limit

    def factory(limit):
        def make(models, profile, params):
            return PushOffLimitsController(
                models, "com-zmp", profile, params, True, extra_limits=[limit]
            )

        return make

    user = sim.simulate(factory(UserTorqueLimit(bound)), contact="physical")
    builtin = sim.simulate(
        factory(wbc.TorqueLimit(scale=0.6, name="user_torque")), contact="physical"
    )
    assert user.status == builtin.status
    assert len(user.rows) == len(builtin.rows)
    for name in ("q_alpha", "q_beta", "tau_beta", "tau_gamma", "grf_z"):
        close(user.column(name), builtin.column(name), 1e-9)


def test_a_user_task_with_no_built_in_equivalent_lands_a_jump():
    class HipFollowsKnee(wbc.Task):
        """q̈_hip = -0.8 q̈_knee: a coupling no built-in task writes (soft)."""

        name, dim = "hip_follows_knee", 1

        def rows(self, state):
            A = np.zeros((1, state.model.nv))
            A[0, state.velocity_index("hip")] = 1.0
            A[0, state.velocity_index("knee")] = 0.8
            return wbc.TaskRows(A, np.zeros(1))

    stack = sim.TaskStack(
        lambda m: [
            wbc.ComTask("x", 0.0, position=m.toe_x),
            wbc.ComTask("z", 0.0),
            wbc.ZmpTask(point=m.toe_x),
            wbc.TaskEntry(HipFollowsKnee(), hard=False),
        ],
        name="hip-follows-knee",
    )
    result = sim.simulate(stack, contact="ideal")
    assert result.status == "landed", result.summary["reason"]
    assert result.summary["jump_height"] > 0.1
