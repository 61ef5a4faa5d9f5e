"""The hybrid simulation's seam: phases chained by their events, a recorder, a typed summary."""

import dataclasses

import numpy as np
import pytest

from sim.hybrid import End
from sim.parameters import JumpParameters
from sim.result import HUMAN_SUMMARY_KEYS, LIMIT_KEYS, JumpSummary
from sim.scenario import Scenario, Transition
from sim.schema import Phase, Status
from sim.simulator import Simulator
from sim.toe.phases import TOE_JUMP, Flight, Landing, PushOff, toe_phases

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
    """The toe scenario's graph (TOE_JUMP) chains the phases: each phase names the event that ended
    it, the graph the phase after, the builders make it from the transition."""
    context = simulator._context()
    build, start = toe_phases(context, simulator.q0)
    phases, into = [], []

    def run(phase, transition):
        phases.append(type(phase))
        into.append(transition)
        return phase.run(transition.q, transition.v, transition.t, 10_000)

    outcome = TOE_JUMP.run(build, start, run)
    assert phases == [PushOff, Flight, Landing]
    assert [t.event for t in into] == ["start", "take-off", "touchdown"]
    assert outcome == End(Status.LANDED, "came to rest balanced on the toe")
    recorder = context.recorder
    assert into[1].t == recorder.takeoff_time and into[2].t == recorder.touchdown_time
    assert [type(phase) for phase, _ in recorder.phases] == phases
    info = recorder.finish(outcome)
    labels = [row[1] for row in recorder.rows]
    runs = [label for i, label in enumerate(labels) if i == 0 or label != labels[i - 1]]
    assert runs == [Phase.PUSH_OFF, Phase.FLIGHT, Phase.LANDING, Phase.REST]
    assert info.status is Status.LANDED and info.steps == len(recorder.rows)


def test_a_scenario_follows_its_declared_edges_and_refuses_others():
    """A graph with a cycle (b -> c -> b) run on phases that are their names: the runner
    follows the edge each event names; a graph with a doubled edge or an edge to a phase with
    none of its own, and an event the graph lacks, are errors naming them."""
    graph = Scenario(
        "test", (("a", "go", "b"), ("b", "on", "c"), ("c", "back", "b"), ("c", "stop", None))
    )
    assert graph.first == "a" and graph.phases == ["a", "b", "c"]
    script = iter(["go", "on", "back", "on", "done"])
    seen = []

    def run(phase, transition):
        seen.append((phase, transition.event))
        event = next(script)
        return "the end" if event == "done" else Transition(event, None, None, 0.0)

    build = {name: (lambda into, name=name: name) for name in graph.phases}
    assert graph.run(build, Transition("start", None, None, 0.0), run) == "the end"
    assert seen == [("a", "start"), ("b", "go"), ("c", "on"), ("b", "back"), ("c", "on")]
    with pytest.raises(ValueError, match="no edge for 'fly' from 'a'"):
        graph.next("a", "fly")
    with pytest.raises(ValueError, match="'a' has two 'go' edges"):
        Scenario("bad", (("a", "go", "b"), ("a", "go", "a"), ("b", "x", None)))
    with pytest.raises(ValueError, match=r"no edges from \['z'\]"):
        Scenario("bad", (("a", "go", "z"),))
    with pytest.raises(ValueError, match="'stop' ends scenario 'test'"):
        script = iter(["go", "on", "stop"])
        graph.run(build, Transition("start", None, None, 0.0), run)


def test_each_foot_is_a_declared_scenario():
    """--foot chooses a graph (no flag inside a phase): the toe's and the human foot's."""
    from sim.human import FOOTS
    from sim.human.scenario import HUMAN_JUMP, SCENARIOS

    assert set(SCENARIOS) == set(FOOTS)
    assert SCENARIOS["toe"][0] is TOE_JUMP and SCENARIOS["human"][0] is HUMAN_JUMP
    phases = ["flat push-off", "push-off", "flight", "toe landing", "flat landing"]
    assert HUMAN_JUMP.phases == phases
    assert HUMAN_JUMP.next("flight", "touchdown") == "toe landing"
    assert TOE_JUMP.next("landing", "take-off") == "flight"  # a bounce flies again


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
