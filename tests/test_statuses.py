"""How a run ended says what happened (issue 27): one constructed run per status."""

import math

import numpy as np
import pytest

import sim
import wbc
from sim.result import TARGET_TOLERANCE, target_missed
from sim.schema import FAILED, Status


def _nan_controller(models, **_):
    """A push-off controller whose answer is not finite (a broken solver, say)."""

    def control(q, v, t):
        nan = np.full(models.stance.nv, np.nan)
        return nan, nan

    return control


CASES = {
    Status.LANDED: dict(controller="com-zmp"),
    Status.FALLEN: dict(controller="com"),  # Eq. 11 alone: the ZMP runs off, the body topples
    Status.SLIPPED: dict(controller="com-zmp", contact="physical", mu=0.05),
    Status.TIMED_OUT: dict(controller="com-zmp", t_max=0.2),
    # Eq. 11 alone on a passive toe, no limits: the ankle passes its stop in the push-off
    Status.RANGE_EXCEEDED: dict(controller="com", contact="physical"),
    # the limits with 2 % of the efforts cannot hold the crouch against gravity
    Status.LIMITS_INFEASIBLE: dict(controller="com-zmp", limits=True, effort_scale=0.02),
}


@pytest.mark.parametrize("status", list(CASES), ids=str)
def test_each_status_is_reached_by_a_constructed_run(status):
    result = sim.simulate(**CASES[status])
    assert result.status == status, result.summary["reason"]
    summary = result.summary
    assert summary["status"] == status.value
    if status == Status.RANGE_EXCEEDED:
        assert summary["reason"].startswith("ankle at -0.87")
        assert "outside its range [-0.8727, 0.5236]" in summary["reason"]
    if status == Status.LIMITS_INFEASIBLE:
        assert summary["reason"].startswith("the limits cannot be met")
    if status in FAILED:  # the state past the failure is the summary's failing row
        assert summary["failing_row"]["t"] == summary["duration"]


def test_a_non_finite_answer_is_a_solver_failure_not_a_fall(monkeypatch):
    import sim.toe.phases as phases

    original = phases.PushOff.__init__

    def broken(self, context, *args, **kwargs):
        original(self, context, *args, **kwargs)
        self.controller = _nan_controller(context.models)

    monkeypatch.setattr(phases.PushOff, "__init__", broken)
    result = sim.simulate("com-zmp")
    assert result.status == Status.SOLVER_FAILED
    assert result.summary["reason"] == "non-finite acceleration at t = 0.0000 s"


def test_every_status_is_one_of_the_sweeps_and_is_drawn():
    from sim.sweeps.spec import STATUSES
    from sim.viz.sweep_plots import STATUS_STYLE

    assert STATUSES == (*(s.value for s in Status), "error")
    assert set(STATUS_STYLE) == set(STATUSES)
    assert set(CASES) | {Status.SOLVER_FAILED} == set(Status)  # each has its run above


def test_target_missed_is_more_than_five_percent_under_the_request():
    assert TARGET_TOLERANCE == 0.05
    assert target_missed(0.3325 + 1e-9, 0.35) == (False, pytest.approx(0.0175 - 1e-9))
    assert target_missed(0.3325 - 1e-9, 0.35)[0] is True
    assert target_missed(None, 0.35) == (True, 0.35)  # no flight: missed by all of it
    assert target_missed(0.2, None) == (None, None)


def test_a_landed_run_that_rose_short_of_its_request_says_so():
    """com-zmp asked for 0.35 m with the efforts at 70 %: the limits cut the push-off."""
    full = sim.simulate("com-zmp").summary
    assert full["status"] == "landed" and full["target_missed"] is False
    assert math.isclose(full["height_shortfall"], 0.35 - full["measured_jump_height"])
    cut = sim.simulate("com-zmp", "qp", "physical", limits=True, effort_scale=0.6).summary
    assert cut["target_missed"] is True, cut["measured_jump_height"]
    assert cut["height_shortfall"] > TARGET_TOLERANCE * 0.35
    from sim.viz.overlay import overlay_html
    from sim.viz.scene import compute_frames

    result = sim.simulate("com-zmp", "qp", "physical", limits=True, effort_scale=0.6)
    html = overlay_html(result, compute_frames(result, fps=10.0), 10.0)
    assert "target missed: rose" in html


def test_a_failed_solve_names_the_limits_or_the_solver():
    from sim.schema import failed_status

    assert failed_status(wbc.LimitsInfeasible("x", "y")) == Status.LIMITS_INFEASIBLE
    assert failed_status(wbc.QPNotConverged("PROXQP_MAX_ITER_REACHED", {})) == Status.SOLVER_FAILED


def test_the_friction_that_could_not_hold_is_counted_active_before_the_slip():
    """Issue 27's strict physical run at 60 % of the efforts slips at 0.24 s; its summary had
    friction_toe active on no step. The friction row never reaches its bound inside the QP:
    on the tick before the slip the limits cannot hold the toe at all (the ratio the held toe
    needs is 1.44 against mu = 0.8), the stack is solved without the contact's force limits
    (the contact opening), and those the answer leaves are the active ones of that tick."""
    r = sim.simulate(
        "com-zmp", "qp", "physical", limits=True, priorities="strict", effort_scale=0.6
    )
    s = r.summary
    assert s["status"] == "slipped"
    assert s["active_limits"]["push_off"]["friction_toe"] >= 1
    ratio = np.abs(r.column("grf_x")) / r.column("grf_z")
    assert ratio[-1] > 0.8 and ratio[-3] < 0.8  # inside the cone two steps before
