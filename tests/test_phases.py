"""The hybrid simulation's seam: phases chained by their events, a recorder, a typed summary."""

import dataclasses

import numpy as np
import pytest

from sim.hybrid import End, Transition
from sim.parameters import JumpParameters
from sim.result import HUMAN_SUMMARY_KEYS, LIMIT_KEYS, JumpSummary
from sim.schema import Phase, Status
from sim.simulator import Simulator
from sim.toe.phases import Flight, Landing, PushOff

SUMMARY_KEYS = {
    "controller", "solver", "contact", "dt", "mu", "parameters", "status", "reason",
    "takeoff_time", "takeoff_com_velocity", "takeoff_com_z", "touchdown_time", "apex_com_z",
    "jump_height", "pushoff_max_abs_com_x", "pushoff_max_abs_tau_alpha",
    "pushoff_max_abs_tau_alpha_required", "pushoff_max_abs_zmp_offset",
    "pushoff_peak_joint_torque", "min_normal_force", "max_friction_ratio", "peak_joint_torque",
    "effort_limit", "duration", "steps", "urdf", "urdf_sha256",
    # issue 30: the heights by the names that say which they are (jump_height stays a release)
    "measured_jump_height", "requested_jump_height",
    # issue 27: whether it rose more than 5 % short of the request, and by how much
    "target_missed", "height_shortfall",
}  # fmt: skip


@pytest.fixture(scope="module")
def simulator(models):
    return Simulator("com-zmp", "qp", "ideal", models=models)


def test_default_jump_is_push_off_flight_landing_rest(simulator):
    context = simulator._context()
    outcome = Transition(PushOff(context), simulator.q0.copy(), np.zeros(4), 0.0)
    phases, starts = [], []
    while isinstance(outcome, Transition):
        phases.append(type(outcome.phase))
        starts.append(outcome.t)
        outcome = outcome.phase.run(outcome.q, outcome.v, outcome.t, 10_000)
    assert phases == [PushOff, Flight, Landing]
    assert outcome == End(Status.LANDED, "came to rest balanced on the toe")
    recorder = context.recorder
    assert starts[1] == recorder.takeoff_time and starts[2] == recorder.touchdown_time
    assert [type(phase) for phase, _ in recorder.phases] == phases
    info = recorder.finish(outcome)
    labels = [row[1] for row in recorder.rows]
    runs = [label for i, label in enumerate(labels) if i == 0 or label != labels[i - 1]]
    assert runs == [Phase.PUSH_OFF, Phase.FLIGHT, Phase.LANDING, Phase.REST]
    assert info.status is Status.LANDED and info.steps == len(recorder.rows)


def test_contact_sets_tell_stance_from_flight():
    assert PushOff.contacts == Landing.contacts == ("toe",)
    assert Flight.contacts == ()
    assert PushOff.pushoff and not Landing.pushoff and not Flight.pushoff
    assert {PushOff.name, Flight.name, Landing.name} == {"push_off", "flight", "landing"}


def test_summary_is_typed_and_the_dict_is_as_before(simulator):
    result = simulator.run()
    assert isinstance(result.info, JumpSummary)
    # failing_row: a run that fell or slipped; the human foot's keys: --foot human
    optional = {*LIMIT_KEYS, "failing_row", *HUMAN_SUMMARY_KEYS}
    assert {f.name for f in dataclasses.fields(JumpSummary)} == SUMMARY_KEYS | optional
    assert set(result.summary) == SUMMARY_KEYS  # the limits' keys only with --limits
    assert result.info.to_dict() == result.summary
    assert type(result.summary["status"]) is str and result.summary["status"] == "landed"
    assert result.status is Status.LANDED
    assert result.info.jump_height == result.summary["jump_height"]
    assert result.info.apex_com_z - result.info.takeoff_com_z == result.info.jump_height
    assert result.info.measured_jump_height == result.info.jump_height
    assert result.info.requested_jump_height == simulator.params.push_off.jump_height


def test_statistics_are_the_rows_reduced(simulator):
    r = simulator.run()
    push, stance = r.phase_mask("push_off"), ~r.phase_mask("flight")
    toe = r.column("q_xF")
    s = r.summary
    assert s["pushoff_max_abs_com_x"] == np.abs(r.column("com_x") - toe)[push].max()
    assert s["pushoff_max_abs_zmp_offset"] == np.abs(r.column("zmp_x") - toe)[push].max()
    assert s["min_normal_force"] == r.column("grf_z")[stance].min()
    assert s["apex_com_z"] == r.column("com_z")[r.phase_mask("flight")].max()
    knee = np.abs(r.column("tau_gamma"))
    assert s["peak_joint_torque"]["knee"] == knee.max()
    assert s["pushoff_peak_joint_torque"]["knee"] == knee[push].max()


def test_a_run_cut_before_take_off(models):
    r = Simulator("com-zmp", "qp", "ideal", JumpParameters(t_max=0.2), models).run()
    # cut, not failed: its own status (issue 15), the last row still the push-off's
    assert r.status == "timed_out" and r.summary["reason"] == "not at rest after t_max = 0.2 s"
    assert r.rows[-1][1] == "push_off" and r.summary["takeoff_time"] is None
    assert r.summary["apex_com_z"] is None and r.summary["jump_height"] is None
    assert r.summary["min_normal_force"] == r.column("grf_z").min()


def test_the_row_of_a_non_finite_acceleration_is_not_in_the_statistics(models, monkeypatch):
    # a flight controller whose answer turns non-finite after a few steps (before issue 27 a
    # flight PD with kd = 1e5 made RK4 diverge; the flight now keeps within the efforts)
    import sim.toe.phases as phases

    original = phases.Flight.evaluate

    def diverging(self, q, v, t):
        controls = original(self, q, v, t)
        if t - self.start > 0.01:
            controls.a[:] = np.nan
        return controls

    monkeypatch.setattr(phases.Flight, "evaluate", diverging)
    r = Simulator("com-zmp", "closed-form", "ideal", JumpParameters(), models).run()
    assert r.summary["reason"].startswith("non-finite acceleration")
    assert not np.isfinite(r.column("a_delta")[-1])
    hip = np.abs(r.column("tau_delta"))
    assert r.summary["peak_joint_torque"]["hip"] == hip[:-1].max()
