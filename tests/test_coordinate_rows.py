"""One coordinate of a floating base as a task row and as a limit row (the human foot's pitch)."""

import math

import numpy as np
import pytest

import wbc


@pytest.fixture(scope="module")
def state():
    models = wbc.jumper.load_models()
    s = wbc.RobotState(models.flight)
    q = np.array([0.1, 0.0, 0.3, 0.2, -0.5, 0.4])
    v = np.array([0.0, 0.0, -1.5, 0.3, 0.1, -0.2])
    return s.update(q, v)


def test_coordinate_task_is_a_selection_row_with_a_pd(state):
    task = wbc.CoordinateTask(2, reference=-0.05, kp=400.0, kd=40.0)
    A, b = task.rows(state)
    np.testing.assert_array_equal(A, np.eye(6)[[2]])
    assert b[0] == pytest.approx(400.0 * (-0.05 - 0.3) - 40.0 * (-1.5), abs=1e-12)
    flat = wbc.CoordinateTask(2)
    assert flat.constant and not task.constant
    np.testing.assert_array_equal(flat.rows(state).b, [0.0])


def test_coordinate_barrier_is_the_range_barrier_of_one_coordinate(state):
    barrier = wbc.CoordinateBarrier(2, lower=0.0, rate=250.0)
    C, lo, up = barrier.rows(state)
    np.testing.assert_array_equal(C, np.eye(6)[[2]])
    assert lo[0] == pytest.approx(-(250.0**2) * 0.3 - 2 * 250.0 * (-1.5), abs=1e-9)
    assert up[0] == math.inf
    # the same bound as JointRangeLimit's for a joint at the same angle and rate (whose range
    # the barrier aims RANGE_INSET inside: given that much wider, its target is the same)
    inset = wbc.limits.dynamics.RANGE_INSET
    joint = wbc.JointRangeLimit(
        {"knee": (-0.5 - 0.3 - inset, 0.0)}, velocity={"knee": math.inf}, rate=250.0
    )
    joint.bind(state)
    Cj, lj, uj = joint.rows(state)
    knee = state.velocity_index("knee")
    assert lj[0] == pytest.approx(-(250.0**2) * 0.3 - 2 * 250.0 * state.v[knee], abs=1e-9)


@pytest.mark.parametrize("bad", [-1, 1.5, True, "2"])
def test_bad_indices_are_named(bad):
    with pytest.raises(wbc.InvalidInput, match="index"):
        wbc.CoordinateTask(bad)
    with pytest.raises(wbc.InvalidInput, match="index"):
        wbc.CoordinateBarrier(bad)


def test_an_index_past_the_model_is_named(state):
    with pytest.raises(wbc.InvalidInput, match="index"):
        wbc.CoordinateTask(6).rows(state)
    with pytest.raises(wbc.InvalidInput, match="lower"):
        wbc.CoordinateBarrier(2, lower=math.nan)
