"""The compiled stacks read the tasks' and contacts' parameters in C++ (wbc._core.ParameterReader).

Its values are checked against the Python gather (an independent second computation of the same
list), on the fast path and on every fallback, and its errors against the Python ones. Skipped
where the extension is not built, except under CI (``CI`` set).
"""

import math
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import wbc
from wbc.robot import JOINT_NAMES

from .reference import on_reference
from .test_contact_qp import contact_limits, paper_stack

pytestmark = pytest.mark.skipif(
    not wbc.compiled_available() and not os.environ.get("CI"),
    reason=f"compiled backend wbc._core not built: {wbc.compiled_import_error()}",
)


def contact_controller(models, contact_kp=0.0):
    """A contact QP with every compiled parameter kind: COM, ZMP, posture, a contact."""
    tasks, reg = paper_stack("com-zmp")
    posture = wbc.PostureTask(dict(zip(JOINT_NAMES, (0.2, -0.8, 0.5), strict=True)), 4, 2)
    contacts = [wbc.PointContact(wbc.robot.TOE_FRAME, "toe", kp=contact_kp, kd=contact_kp)]
    qp = wbc.ContactQPController(
        models.flight,
        contacts,
        [*tasks, wbc.TaskEntry(posture, hard=False, weight=1e-2)],
        reg,
        limits=contact_limits(),
    )
    qp.test_regularization = reg
    return qp, posture


def reader_and_python(qp):
    backend = qp._backend
    return backend._reader, backend._params


finite = st.floats(-1e3, 1e3)


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    values=st.lists(finite, min_size=8, max_size=8),
    gains=st.lists(st.floats(0, 1e3), min_size=4, max_size=4),
)
def test_fast_read_equals_the_python_gather(models, values, gains):
    qp, posture = contact_controller(models)
    reader, python = reader_and_python(qp)
    com = [e.task for e in qp.entries if isinstance(e.task, wbc.ComTask)]
    zmp = [e.task for e in qp.entries if isinstance(e.task, wbc.ZmpTask)]
    for task in com:
        task.set_reference(values[0], values[1], values[2])
        task.kp, task.kd = gains[0], gains[1]
    for task in zmp:
        task.point, task.ground_height = values[3], values[4]
    for joint, value in zip(JOINT_NAMES, values[5:], strict=True):
        posture.reference[joint] = value
    posture.kp, posture.kd = gains[2], gains[3]
    qp.contacts[0].set_reference(values[:2])
    before = reader.fallbacks
    assert reader.read() == python()
    assert reader.fallbacks == before  # every value on the fast path


def test_fallbacks_give_the_python_values(models):
    """An int in the posture's dict, a tuple as the contact's reference: the Python gather."""
    qp, posture = contact_controller(models, contact_kp=10.0)
    reader, python = reader_and_python(qp)
    posture.reference["knee"] = -1  # an int: valid, converted by the Python gather
    qp.contacts[0].reference = (0.25, 0.0)  # assigned directly, not through set_reference
    before = reader.fallbacks
    read = reader.read()
    assert read == python() and reader.fallbacks == before + 2
    assert -1.0 in read and 0.25 in read
    state = wbc.jumper.stance_to_flight(models, np.array([0.3, 0.2, -0.8, 0.5]), np.zeros(4))
    expected = on_reference(
        wbc.ContactQPController(
            models.flight,
            [wbc.PointContact(wbc.robot.TOE_FRAME, "toe", kp=10.0, kd=10.0, reference=(0.25, 0.0))],
            qp.entries,
            qp.test_regularization,
            limits=contact_limits(),
        )
    ).solve(*state)
    np.testing.assert_allclose(qp.solve(*state).x, expected.x, atol=1e-8)


def test_pending_reference_taken_where_the_contact_is(models):
    """Gains and no reference: the reader says so, and the reference becomes the contact point."""
    qp, _ = contact_controller(models, contact_kp=5.0)
    reader, _ = reader_and_python(qp)
    qp.contacts[0].reference = None  # (the construction took the neutral point)
    qf, vf = wbc.jumper.stance_to_flight(models, np.array([0.3, 0.2, -0.8, 0.5]), np.zeros(4))
    qf = qf.copy()
    qf[0] += 0.1  # the whole body 10 cm along x: the toe at toe_x + 0.1
    qp.solve(qf, vf)
    np.testing.assert_allclose(qp.contacts[0].reference, (models.toe_x + 0.1, 0.0), atol=1e-12)
    reader.read()
    assert not reader.pending


def test_bad_values_raise_the_python_errors(models):
    """A value past the setters (a NaN in the dict, a missing joint): the project's errors."""
    qp, posture = contact_controller(models)
    state = wbc.jumper.stance_to_flight(models, np.array([0.3, 0.2, -0.8, 0.5]), np.zeros(4))
    posture.reference["knee"] = math.nan
    with pytest.raises(wbc.InvalidInput, match="knee"):
        qp.solve(*state)
    posture.reference["knee"] = -0.8
    del posture.reference["hip"]
    with pytest.raises(wbc.InvalidInput, match="reference"):
        qp.solve(*state)


def test_qp_controller_reads_through_the_reader(models, rng):
    """The q̈-only stack (wbc._core.Stack): the same reader, the same answer as Python's."""
    from .conftest import random_stance_state
    from .test_controllers import stack

    tasks, reg = stack(17, 5.0)
    compiled = wbc.QPController(models.stance, tasks, reg)
    python = on_reference(wbc.QPController(models.stance, tasks, reg))
    for _ in range(5):
        q, v = random_stance_state(rng)
        np.testing.assert_allclose(compiled.solve(q, v).qdd, python.solve(q, v).qdd, atol=1e-9)
    reader = compiled._backend._reader
    assert reader.read() == compiled._backend._params() and reader.fallbacks == 0
