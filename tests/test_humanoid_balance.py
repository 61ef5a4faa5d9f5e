"""talos and g1 stand, squat and take a push on Pinocchio's constrained dynamics, within their
soles, cones, efforts and ranges on every tick (sim.humanoid)."""

from __future__ import annotations

import numpy as np
import pytest

import wbc
from sim.humanoid import load_humanoid, simulate_balance

pytestmark = pytest.mark.skipif(
    not wbc.compiled_available(), reason=f"wbc._core not built: {wbc.compiled_import_error()}"
)

PUSH_TIME = 0.3


@pytest.fixture(scope="module", params=["talos", "g1"])
def robot(request):
    return load_humanoid(request.param)


@pytest.fixture(scope="module")
def runs(robot):
    return {
        "stand": simulate_balance(robot, "stand", duration=0.5),
        "squat": simulate_balance(robot, "squat"),
        "push": simulate_balance(robot, "push", push_time=PUSH_TIME, duration=PUSH_TIME + 2.5),
    }


@pytest.mark.parametrize("scenario", ["stand", "squat", "push"])
def test_every_tick_is_solved_inside_the_soles_cones_efforts_and_ranges(runs, scenario):
    run = runs[scenario]
    c = run.checks()
    weight = run.humanoid.weight
    assert c["solved"] == c["steps"]
    for prefix in ("", "sim_"):  # the QP's forces, and the simulation's
        assert c[f"{prefix}cop_margin"] >= -1e-9
        assert c[f"{prefix}cone_margin"] >= -1e-9 * weight
        assert c[f"{prefix}normal_min"] >= 10.0 - 1e-9 * weight  # the limit's least normal force
    assert c["torque_margin"] >= -1e-9 * run.humanoid.model.effortLimit.max()
    assert c["range_margin"] >= -1e-9
    # the simulation applied the forces the QP commanded (the same model: its constrained
    # dynamics with the QP's torques gives the QP's forces)
    for side in ("left", "right"):
        np.testing.assert_allclose(run.sim_forces[side], run.forces[side], atol=1e-6 * weight)
    assert c["sole_drift_max"] < 2e-3  # the rigid contacts' numerical drift (no corrector)


def test_the_squat_goes_down_and_back_up(runs):
    run = runs["squat"]
    z0 = run.com[0, 2]
    assert run.com[:, 2].min() == pytest.approx(z0 - 0.15, abs=5e-3)
    assert abs(run.com[-1, 2] - z0) < 5e-3
    assert np.abs(run.com[:, 2] - run.com_ref[:, 2]).max() < 5e-3


def test_the_push_is_recovered_within_two_seconds(runs):
    run = runs["push"]
    k = run.push_step
    assert np.linalg.norm(run.v[k + 1, :2] - run.v[k - 1, :2]) > 0.1  # the push happened
    dev = np.linalg.norm(run.com[:, :2] - run.com[0, :2], axis=1)
    assert dev[k:].max() > 0.01  # it moved the COM by more than a centimetre
    back = run.t >= PUSH_TIME + 2.0
    assert dev[back].max() < 0.01
