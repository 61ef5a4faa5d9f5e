"""A controller recovers: after a failed solve, the next sane one equals a fresh controller's.

Issue "Hardening", items 1 and 2: a failed solve (an extreme reference, a NaN reaching the QP)
must not leave its answer as the next solve's warm start, on either backend; a posture task on
a joint without one velocity (``universe``) is refused, not read out of bounds.
"""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import wbc

from .reference import as_backend
from .test_controllers import stack

BACKENDS = ["python", "compiled"]  # the reference and the engine
Q = np.array([0.45, 0.5, -2.0, 1.4])
V = np.array([0.3, -0.2, 0.5, 0.1])


def controller(backend):
    zmp = wbc.ZmpTask(0.0)
    com_z = wbc.ComTask("z", 5.0)
    tasks = [wbc.ComTask("x"), com_z, wbc.TaskEntry(zmp, hard=False, weight=1.0)]
    reg = [wbc.CouplingTask.eq15(-1.2)]
    return as_backend(wbc.QPController(models(), tasks, reg), backend), zmp, com_z


_MODELS = []


def models():
    if not _MODELS:
        _MODELS.append(wbc.jumper.load_models().stance)
    return _MODELS[0]


@pytest.mark.parametrize("backend", BACKENDS)
def test_extreme_reference_then_sane_one(backend):
    qp, zmp, _ = controller(backend)
    fresh, _, _ = controller(backend)
    expected = fresh.solve(Q, V).qdd
    qp.solve(Q, V)
    zmp.set_point(1e8)
    with pytest.raises(wbc.QPError):
        qp.solve(Q, V)
    zmp.set_point(0.0)
    np.testing.assert_allclose(qp.solve(Q, V).qdd, expected, atol=1e-9)


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
@pytest.mark.parametrize("backend", BACKENDS)
def test_nan_reaching_the_qp_then_sane_state(backend):
    qp, _, com_z = controller(backend)
    fresh, _, _ = controller(backend)
    expected = fresh.solve(Q, V).qdd
    with pytest.raises(wbc.InvalidInput, match="com_z reference acceleration = nan"):
        com_z.acceleration = math.nan  # the attribute is checked where it is set (issue 16)
    com_z._values[0] = math.nan  # past every check (the private array): the QP sees a NaN
    with pytest.raises(wbc.QPError):
        qp.solve(Q, V)
    com_z.set_reference(5.0)
    np.testing.assert_allclose(qp.solve(Q, V).qdd, expected, atol=1e-9)
    with pytest.raises(wbc.QPError):  # a finite state whose terms overflow
        qp.solve(Q, np.full(4, 1e200))
    np.testing.assert_allclose(qp.solve(Q, V).qdd, expected, atol=1e-9)


references = st.one_of(
    st.floats(-1e3, 1e3),
    st.sampled_from([1e8, -1e12, 1e300]),
    st.sampled_from([math.nan, math.inf, -math.inf]),
)


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
@pytest.mark.parametrize("backend", BACKENDS)
@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(sequence=st.lists(st.tuples(references, references), min_size=1, max_size=6))
def test_any_sequence_then_a_sane_reference_equals_a_fresh_controller(backend, sequence):
    """Random references, non-finite ones refused by the setters: a sane solve after any of
    them equals a fresh controller's answer (<= 1e-9)."""
    qp, zmp, com_z = controller(backend)
    for point, acceleration in sequence:
        try:
            zmp.set_point(point)
            com_z.set_reference(acceleration)
        except wbc.InvalidInput:
            assert not (math.isfinite(point) and math.isfinite(acceleration))
            continue
        try:
            qp.solve(Q, V)
        except wbc.QPError:
            pass
    zmp.set_point(0.0)
    com_z.set_reference(5.0)
    fresh, _, _ = controller(backend)
    np.testing.assert_allclose(qp.solve(Q, V).qdd, fresh.solve(Q, V).qdd, atol=1e-9)


@pytest.mark.parametrize("backend", BACKENDS)
def test_posture_on_universe_is_refused(backend):
    tasks, reg = stack(17, 5.0)
    posture = wbc.PostureTask({"universe": 0.0})
    qp = as_backend(wbc.QPController(models(), tasks, [*reg, posture]), backend)
    with pytest.raises(wbc.UnknownJoint, match="universe") as info:
        qp.solve(Q, V)
    assert "universe" not in info.value.valid_names
    assert info.value.valid_names == ["toe", "ankle", "knee", "hip"]


@pytest.mark.parametrize("backend", BACKENDS)
def test_after_a_least_squares_stretch_the_main_qp_solves_again(backend):
    """Inconsistent hard rows (two COM x references) answer in least squares; once they agree
    again, the controller reports "solved" in a few iterations, as a fresh one does."""

    def make():
        x2 = wbc.ComTask("x", 0.0, name="x2")
        tasks = [wbc.ComTask("x", 0.0), x2, wbc.ComTask("z", 5.0), wbc.ZmpTask(0.0)]
        return (
            as_backend(
                wbc.QPController(models(), tasks, [wbc.CouplingTask.eq15(-1.2)], damping=1e-3),
                backend,
            ),
            x2,
        )

    qp, x2 = make()
    fresh, _ = make()
    expected = fresh.solve(Q, V)
    x2.set_reference(0.5)
    for _ in range(3):
        assert qp.solve(Q, V).status == "least_squares"
    x2.set_reference(0.0)
    for _ in range(3):
        res = qp.solve(Q, V)
        assert res.status == "solved" and res.iterations <= expected.iterations + 2
    np.testing.assert_allclose(res.qdd, expected.qdd, atol=1e-9)


def test_a_subclass_override_sees_every_call():
    calls = []

    class Counting(wbc.QPController):
        def solve_state(self, state):
            calls.append(state)
            return super().solve_state(state)

    qp = Counting(models(), [wbc.ComTask("z")], damping=1e-3)
    qp.solve_state(qp.state.update(Q, V))
    assert len(calls) == 1


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"max_iter": 2.7}, "max_iter"),
        ({"max_iter": None, "eps_abs": "1e-9"}, "eps_abs"),
        ({"max_iter": 2**40}, "max_iter"),
        ({"eps_abs": math.nan}, "eps_abs"),
        ({"max_iter": True}, "max_iter"),
    ],
)
def test_solver_settings_refused_by_name(kwargs, field):
    with pytest.raises(wbc.InvalidInput, match=field):
        wbc.QPController(models(), [wbc.ComTask("z")], **kwargs)


@pytest.mark.skipif(not wbc.compiled_available(), reason="compiled backend not built")
@pytest.mark.parametrize("value", [None, "1.0", np.zeros(2)])
def test_a_task_attribute_past_its_setter_is_named_on_the_compiled_backend(value):
    """The C++ side refuses a parameter that is not a number: the error names the task, not a
    raw TypeError. The attribute itself now refuses it where it is set (issue 16, item 8), so
    only the private field gets it past the checks."""
    task = wbc.ComTask("z", 1.0)
    qp = wbc.QPController(models(), [task], damping=1e-3)
    qp.solve(Q, V)
    with pytest.raises(wbc.InvalidInput, match="com_z"):
        task.acceleration = value
    task._values = value  # the references' private array
    with pytest.raises(wbc.InvalidInput, match="com_z"):
        qp.solve(Q, V)
