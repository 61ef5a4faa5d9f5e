"""ContactQPController's engine (wbc._core.ContactStack) against the Python reference
(tests/reference/contact_python.py).

Skipped where the extension is not built, except under CI (``CI`` set), where that fails.
"""

import math
import os
import warnings

import numpy as np
import pytest

import wbc
from wbc import _compiled

from .conftest import random_stance_state
from .reference import as_backend, on_reference
from .test_contact_qp import contact_limits, paper_stack, toe

REASON = f"compiled backend wbc._core not built: {wbc.compiled_import_error()}"
# skipped without the extension locally; under CI they run, and fail, without it
pytestmark = pytest.mark.skipif(
    not wbc.compiled_available() and not os.environ.get("CI"), reason=REASON
)

NAMES = ["com", "zmp", "com-zmp"]
STANCE = np.array([0.3, 0.2, -0.8, 0.5]), np.zeros(4)


def test_contact_stack_runs_in_the_engine(models):
    assert wbc.compiled_available(), REASON + " (CI is set: the engine is required)"
    tasks, reg = paper_stack("com-zmp")
    ctrl = wbc.ContactQPController(models.flight, toe(False), tasks, reg, limits=contact_limits())
    assert isinstance(ctrl._backend._stack, _compiled._core.ContactStack)


def close(a, b, tol):
    """``|a - b|_inf <= tol max(1, |b|_inf)``."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape
    scale = max(1.0, float(np.abs(b).max(initial=0.0)))
    err = float(np.abs(a - b).max(initial=0.0))
    assert err <= tol * scale, (err, scale)


def agree(a, b, tol=1e-9):
    """Two ContactQPResults: the same answer (to ``tol``), status, activity, derived terms."""
    assert b.status == a.status
    close(b.x, a.x, tol)
    close(b.qdd, a.qdd, tol)
    close(b.tau, a.tau, tol)
    assert b.active_limits == a.active_limits
    assert list(b.forces) == list(a.forces)
    for name in a.forces:
        close(b.forces[name], a.forces[name], tol)
    scale = max(1.0, float(np.abs(a.x).max()))
    # the moment is one entry of x: to tol of |x|_inf, as close() compares x (the forces are
    # ~1e3 N there, the moment ~50 N m; ProxSuite's tolerance is on the whole answer)
    assert b.toe_torque == pytest.approx(a.toe_torque, abs=tol * scale)
    assert set(b.residuals) == set(a.residuals)
    for name in a.residuals:
        assert b.residuals[name] == pytest.approx(a.residuals[name], abs=10 * tol * scale)
    assert b.limit_violation == pytest.approx(a.limit_violation, abs=1e-9 * scale)
    assert b.dynamics_residual <= 1e-10 * scale and a.dynamics_residual <= 1e-10 * scale


CERTIFIED_TOL = 1e-8
"""Both backends answered from the same stage: the same answer to this, relative to |x|_inf,
binding limits included. Stage 0 is one KKT solve; a ProxSuite answer is solved again on its
active face and certified (wbc/engine/faces.hpp; tests/reference/certify.py): measured over
the 280 random ticks of these tests, 1e-9 at most. (Before the certificate, answers with a
binding limit were not compared at all, and the stages agreed on 55-60 % of the ticks: see
``mostly_same``.)"""

STAGE2_TOL = 1e-7
"""Where ProxSuite ends a first stage as "primal infeasible" on one backend only (below), both
answers are the second stage's or one is: they agree to the second stage's accuracy (its
``eps_abs`` is 100 times the first's, with ``hard_weight`` 1e4 in its Hessian)."""


def outcome(call, *args):
    """The result of ``call(*args)``, or the QP error it raised: LimitsInfeasible, or
    QPNotConverged where ProxSuite stopped at its iteration limit and the limits have a point
    (those were called LimitsInfeasible, a wrong verdict, until issue 31's minor items)."""
    try:
        return call(*args)
    except wbc.QPError as exc:
        return exc


class Tally:
    """Compare both backends tick by tick and count the ticks whose stages differ.

    The same stage on both -> the same answer to CERTIFIED_TOL (x max(1, |x|_inf)), binding
    limits included. Stages differ (ProxSuite's verdict on a first stage at the edge of
    feasibility, whose builds differ: the wheel's AVX2 one, the extension's generic x86-64 one)
    -> both valid answers, to ``loose`` of each other (None: a binding limit, where the second
    stage's penalty answer is another point). Dependent hard rows (a physical toe's ZMP row at
    F, a multiple of the base's rotation row of the dynamics) no longer reach ProxSuite: both
    backends reduce them first, and with them ProxSuite had ended some feasible first stages as
    ``PROXQP_PRIMAL_INFEASIBLE`` (~1 tick in 4 on the zmp stacks with a physical toe).
    """

    def __init__(self, loose=STAGE2_TOL):
        self.loose = loose
        self.ticks = self.same = self.solved_both = 0
        self.diverged = False  # the warm starts differ from the first tick whose stages differ

    def __call__(self, a, b):
        self.ticks += 1
        if a.status == b.status:
            # both from the same stage: a KKT solve or a certified face optimum (wbc.certify),
            # exact, whatever ProxSuite's point and warm start were
            self.solved_both += a.status == "solved"
            self.same += 1
            agree(a, b, CERTIFIED_TOL)
            return
        self.diverged = True
        for r in (a, b):
            assert r.status in ("solved", "least_squares")
            scale = max(1.0, float(np.abs(r.x).max()))
            assert r.dynamics_residual <= 1e-10 * scale and r.limit_violation <= 1e-6 * scale
        if a.status == b.status:
            self.same += 1
        binding = sum(a.active_limits.values()) + sum(b.active_limits.values())
        if self.loose is not None and not binding:  # the same point, to stage 2's accuracy
            close(b.x, a.x, self.loose)

    def solve(self, py, cc, q, v):
        """Solve on both and compare (:meth:`record`)."""
        return self.record(*(outcome(ctrl.solve, q, v) for ctrl in (py, cc)))

    def record(self, a, b):
        """Compare two outcomes; LimitsInfeasible on both: the same error."""
        if isinstance(a, Exception) and isinstance(b, Exception):
            assert str(b) == str(a) and type(b) is type(a)
            self.ticks += 1
            self.same += 1
        elif isinstance(a, Exception) or isinstance(b, Exception):  # a second stage's verdict
            self.ticks += 1
            self.diverged = True
        else:
            self(a, b)
        return a, b

    def mostly_same(self, fraction=0.95, solved=0.5):
        """At least ``fraction`` of the ticks from the same stage on both backends (all but
        ProxSuite's verdict on a stage 1 at the edge of feasibility: 2 of 280 measured), and
        ``solved`` of them solved on both (the stacks reach the first stage)."""
        assert self.same >= fraction * self.ticks, vars(self)
        assert self.solved_both >= solved * self.ticks, vars(self)


def pair(models, make):
    """The same controller (``make(backend)``) on both backends, nothing shared."""
    return make("python"), make("compiled")


def loose_limits():
    """Every kind of limit, none binding at the random states."""
    wide = {j: (-10.0, 10.0) for j in wbc.robot.JOINT_NAMES}
    return [
        wbc.TorqueLimit(scale=20.0),
        wbc.NormalForceLimit("toe", 0.0),
        wbc.FrictionLimit("toe", 20.0),
        wbc.JointRangeLimit(wide, velocity=dict.fromkeys(wide, 1e3)),
        wbc.JointAccelerationLimit({"knee": (-1e5, 1e5)}),
    ]


def flight_state(models, rng, speed=1.0):
    return wbc.jumper.stance_to_flight(models, *random_stance_state(rng, speed=speed))


@pytest.mark.parametrize("moment", [True, False], ids=["ideal", "physical"])
@pytest.mark.parametrize("name", NAMES)
def test_paper_stacks_agree_with_loose_limits(models, rng, name, moment):
    def make(backend):
        tasks, reg = paper_stack(name)
        limits = loose_limits() + ([wbc.CopLimit("toe", -20.0, 20.0)] if moment else [])
        return as_backend(
            wbc.ContactQPController(models.flight, toe(moment), tasks, reg, limits=limits), backend
        )

    py, cc = pair(models, make)
    deficient = name != "com" and not moment
    tally = Tally()
    for _ in range(40):
        tally.solve(py, cc, *flight_state(models, rng, speed=0.5))
    # without rank-deficient equality rows nearly every tick is answered by the first stage
    tally.mostly_same(0.95, 0.4) if deficient else tally.mostly_same(0.95, 0.9)
    p, c = py.problem, cc.problem
    for f in ("H", "g", "A", "b", "C", "l", "u"):  # the same QP, open sides included
        np.testing.assert_allclose(getattr(c, f), getattr(p, f), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("moment", [True, False], ids=["ideal", "physical"])
@pytest.mark.parametrize("name", NAMES)
def test_paper_stacks_agree_with_the_urdf_limits(models, rng, name, moment):
    """The URDF's efforts, ranges and velocities: some rows active, the same ones on both."""

    def make(backend):
        tasks, reg = paper_stack(name)
        limits = contact_limits() + ([wbc.CopLimit("toe", -0.2, 0.0)] if moment else [])
        return as_backend(
            wbc.ContactQPController(models.flight, toe(moment), tasks, reg, limits=limits), backend
        )

    py, cc = pair(models, make)
    tally = Tally(loose=None)
    for _ in range(40):
        tally.solve(py, cc, *flight_state(models, rng, speed=0.5))
    tally.mostly_same(0.95, 0.3)


@pytest.mark.slow
def test_effort_scale_binding_second_stage(models, rng):
    """COM z at 8 m/s² with 30 % of the efforts: the second stage on both, torques bounded."""

    def make(backend):
        tasks, reg = paper_stack("com-zmp", zdd=8.0)
        limits = contact_limits(0.3)
        return as_backend(
            wbc.ContactQPController(models.flight, toe(False), tasks, reg, limits=limits), backend
        )

    py, cc = pair(models, make)
    qf, vf = wbc.jumper.stance_to_flight(models, *STANCE)
    a, b = py.solve(qf, vf), cc.solve(qf, vf)
    assert a.status == b.status == "least_squares"
    assert b.active_limits["torque"] >= 1
    assert np.all(np.abs(b.tau[3:]) <= 0.3 * models.effort_limit * (1 + 1e-9))
    agree(a, b)
    tally = Tally(loose=None)
    for _ in range(20):  # nearby states, some on each stage
        q, v = STANCE[0] + rng.normal(scale=0.05, size=4), rng.normal(scale=0.2, size=4)
        tally.solve(py, cc, *wbc.jumper.stance_to_flight(models, q, v))
    tally.mostly_same(1.0, 0.0)
    for ctrl in (py, cc):  # the conflict gone: solved exactly again
        ctrl.entries[1].task.set_reference(2.0)
    qf, vf = wbc.jumper.stance_to_flight(models, *STANCE)
    tally.solve(py, cc, qf, vf)
    fresh = make("python"), make("compiled")
    for ctrl in fresh:
        ctrl.entries[1].task.set_reference(2.0)
    a, b = (ctrl.solve(qf, vf) for ctrl in fresh)
    assert a.status == b.status == "solved"
    agree(a, b)


@pytest.mark.slow
def test_limits_that_cannot_be_met_raise_the_same_error(models):
    """Five body weights of normal force with 5 % of the efforts: LimitsInfeasible on both."""
    qf, vf = wbc.jumper.stance_to_flight(models, *STANCE)
    errors = []
    for backend in ("python", "compiled"):
        tasks, reg = paper_stack("com-zmp")
        limits = contact_limits(0.05, minimum=5 * models.mass * 9.81)
        ctrl = as_backend(
            wbc.ContactQPController(models.flight, toe(False), tasks, reg, limits=limits), backend
        )
        with pytest.raises(wbc.LimitsInfeasible, match="cannot all be met") as info:
            ctrl.solve(qf, vf)
        errors.append((type(info.value), str(info.value), info.value.what))
    assert errors[0] == errors[1]


def test_recovery_after_infeasible_equals_a_fresh_controller(models):
    """After LimitsInfeasible the next feasible solve equals a fresh controller's."""

    def make(backend, scale):
        tasks, reg = paper_stack("com-zmp")
        return as_backend(
            wbc.ContactQPController(
                models.flight, toe(False), tasks, reg, limits=contact_limits(scale)
            ),
            backend,
        )

    qf, vf = wbc.jumper.stance_to_flight(models, *STANCE)
    for backend in ("python", "compiled"):
        ctrl = make(backend, 0.05)
        for cz in (40.0, 2.0):  # 40 m/s² cannot be given with 5 % of the efforts...
            ctrl.entries[1].task.set_reference(cz)
            try:
                ctrl.solve(qf, vf)
            except wbc.LimitsInfeasible:
                pass
        fresh = make(backend, 0.05)
        fresh.entries[1].task.set_reference(2.0)
        try:
            expected = fresh.solve(qf, vf).x
        except wbc.LimitsInfeasible:
            continue
        close(ctrl.solve(qf, vf).x, expected, 1e-9)


def test_warm_start_along_a_trajectory(models, rng):
    """300 ticks along a smooth motion, references changing: equal at every tick."""

    def make(backend):
        cx = wbc.ComTask("x", 0.0, position=0.0, kp=20.0, kd=5.0)
        cz = wbc.ComTask("z", 3.0)
        zmp = wbc.ZmpTask(0.0)
        posture = wbc.PostureTask({"ankle": 0.2, "knee": -1.0, "hip": 0.7}, 16.0, 8.0)
        tasks = [cx, wbc.TaskEntry(cz, False, 1.0), wbc.TaskEntry(zmp, False, 10.0)]
        return as_backend(
            wbc.ContactQPController(
                models.flight,
                toe(True),
                tasks,
                [posture],
                limits=contact_limits(0.8) + [wbc.CopLimit("toe", -0.2, 0.0)],
                damping=1e-6,
            ),
            backend,
        )

    py, cc = pair(models, make)
    q, v = np.array([0.4, 0.3, -1.2, 0.8]), np.zeros(4)
    tally = Tally(loose=None)
    for k in range(300):
        t = 1e-3 * k
        v = 0.5 * np.array([np.sin(3 * t), np.cos(5 * t), -np.sin(2 * t), np.cos(t)])
        q = q + 1e-3 * v
        for ctrl in (py, cc):
            ctrl.entries[1].task.set_reference(3.0 + 2.0 * np.sin(7 * t))
            ctrl.entries[2].task.set_point(0.02 * np.sin(4 * t))
        qf, vf = wbc.jumper.stance_to_flight(models, q, v)
        tally(py.solve(qf, vf), cc.solve(qf, vf))
    tally.mostly_same(0.95, 0.9)


def test_two_contacts_soft_tasks_and_force_regularization(models, rng):
    """Toe and heel (five force variables), soft tasks only, JointAccelerationLimit (width nv)."""

    def make(backend):
        contacts = [
            wbc.PointContact("foot", "toe", moment=True),
            wbc.PointContact("heel", kp=100.0, kd=20.0),
        ]
        tasks = [
            wbc.TaskEntry(wbc.ComTask("x", 0.2, kp=10.0), False, 5.0),
            wbc.TaskEntry(wbc.ComTask("z", 1.0), False, 5.0),
        ]
        posture = wbc.PostureTask({"ankle": 0.0, "knee": -0.5, "hip": 0.3}, 9.0, 6.0)
        limits = [
            wbc.NormalForceLimit("toe"),
            wbc.NormalForceLimit("heel"),
            wbc.FrictionLimit("heel", 0.8),
            wbc.JointAccelerationLimit({"knee": (-50.0, 50.0), "hip": (-np.inf, 30.0)}),
        ]
        return as_backend(
            wbc.ContactQPController(
                models.flight,
                contacts,
                tasks,
                [posture],
                limits=limits,
                damping=1e-6,
                force_regularization=1e-6,
            ),
            backend,
        )

    py, cc = pair(models, make)
    assert cc.n_x == 6 + 5
    for _ in range(30):
        q, v = random_stance_state(rng, speed=0.3)
        q[0], v[0] = 0.0, 0.0  # foot flat, at rest: toe and heel on the ground
        qf, vf = wbc.jumper.stance_to_flight(models, q, v)
        agree(py.solve(qf, vf), cc.solve(qf, vf))


def test_contact_gains_and_reference_set_at_the_first_solve(models, rng):
    """A contact given gains after construction takes its reference where it is, on both."""

    def make(backend):
        tasks, reg = paper_stack("com-zmp")
        return as_backend(wbc.ContactQPController(models.flight, toe(True), tasks, reg), backend)

    py, cc = pair(models, make)
    for ctrl in (py, cc):
        contact = ctrl.contacts[0]
        assert contact.reference is None  # no gains at construction: none taken
        contact.kp, contact.kd = 400.0, 40.0
    qf, vf = flight_state(models, rng)
    agree(py.solve(qf, vf), cc.solve(qf, vf))
    close(cc.contacts[0].reference, py.contacts[0].reference, 1e-12)
    close(cc.contacts[0].reference, (qf[0], qf[1]), 1e-12)  # the toe is the base's origin
    for _ in range(10):  # away from it: the stabilization acts, the same on both
        qf, vf = flight_state(models, rng)
        qf[:2] += rng.normal(scale=1e-3, size=2)
        vf[:2] = rng.normal(scale=1e-2, size=2)
        agree(py.solve(qf, vf), cc.solve(qf, vf))
    for ctrl in (py, cc):
        ctrl.contacts[0].set_reference((0.01, -0.002))
    agree(py.solve(qf, vf), cc.solve(qf, vf))


def test_prepare_then_solve_prepared(models, rng):
    """The landing controller's tick: COM x reference from the C++ COM and momentum."""

    def make(backend):
        com_x = wbc.ComTask("x", 0.0)
        tasks = [
            wbc.ZmpTask(0.0),
            com_x,
            wbc.TaskEntry(wbc.ComTask("z", 0.0, 0.9, 0.0, 50, 14), False),
            wbc.TaskEntry(
                wbc.PostureTask({"ankle": 0.3, "knee": -1.0, "hip": 0.8}, 9, 6), False, 0.1
            ),
        ]
        return as_backend(
            wbc.ContactQPController(models.flight, toe(True), tasks, limits=loose_limits()), backend
        )

    py, cc = pair(models, make)
    # before any prepare: the construction's state, the neutral one (the leg straight, a
    # singular stack: each backend gives an answer, not necessarily the same one)
    for res in (ctrl.solve_prepared() for ctrl in (py, cc)):
        assert np.all(np.isfinite(res.x)) and res.dynamics_residual < 1e-8
    # soft tasks beside the hard ones: where one backend answers from the second stage (the
    # hard tasks weighted) and the other from the first, the two are different points (the
    # soft tasks trade against the weighted hard ones), both valid: closeness only per stage
    tally = Tally(loose=None)
    for _ in range(30):
        qf, vf = flight_state(models, rng, speed=0.5)
        feedback = []
        for ctrl in (py, cc):
            com, vcom, h = (np.array(x, dtype=float) for x in ctrl.prepare(qf, vf))
            feedback.append((com, vcom, h))
            xdd = -20.0 * (com[0] - qf[0]) - 8.0 * vcom[0] - 0.5 * h[4] / (models.mass * com[2])
            ctrl.entries[1].task.set_reference(xdd)
        for x, y in zip(*feedback, strict=True):
            close(y, x, 1e-12)
        tally.record(outcome(py.solve_prepared), outcome(cc.solve_prepared))
    tally.mostly_same(0.95, 0.3)
    state = cc.state
    with pytest.raises(wbc.InvalidInput, match="own state"):
        cc.solve_state(wbc.ContactState(models.flight, toe(False)))
    state.update(qf, vf)  # the compiled backend solves at the state's own (q, v)
    agree(py.solve_state(py.state.update(qf, vf)), cc.solve_state(state))


def test_problem_is_a_copy_and_none_before_the_first_solve(models, rng):
    tasks, reg = paper_stack("com-zmp")
    cc = wbc.ContactQPController(models.flight, toe(False), tasks, reg, limits=contact_limits())
    assert cc.problem is None
    cc.solve(*flight_state(models, rng))
    p = cc.problem
    assert p.A.shape == (cc.n_eq, cc.n_x) and p.C.shape == (cc.n_in, cc.n_x)
    p.H[:] = 0.0
    assert np.abs(cc.problem.H).max() > 0.0


@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")  # inf * 0
def test_bad_state_is_invalid_input_on_both(models, rng):
    qf, vf = wbc.jumper.stance_to_flight(models, *STANCE)
    bad_inputs = (
        (np.array([np.nan, 0, 0.3, 0.2, -0.8, 0.5]), vf),
        (qf, np.array([0, 0, 0, np.inf, 0, 0])),
        (qf[:4], vf),
        (qf, vf[:, None]),
        (qf[:, None], vf),
    )
    ctrls = {}
    for backend in ("python", "compiled"):
        tasks, reg = paper_stack("com-zmp")
        ctrls[backend] = as_backend(
            wbc.ContactQPController(models.flight, toe(False), tasks, reg, limits=contact_limits()),
            backend,
        )
    for q, v in bad_inputs:
        messages = []
        for ctrl in ctrls.values():
            for call in (ctrl.solve, ctrl.prepare):
                with pytest.raises(wbc.InvalidInput) as info:
                    call(q, v)
                messages.append(str(info.value))
        assert len(set(messages)) == 1, messages
    agree(*(ctrl.solve(qf, vf) for ctrl in ctrls.values()))  # and on with a good state
    cc = ctrls["compiled"]
    # the attributes refuse a bad value where it is set; past the checks (the private fields)
    # the C++ side names it too
    with pytest.raises(wbc.InvalidInput, match="contact 'foot' kp"):
        cc.contacts[0].kp = "stiff"
    cc.contacts[0]._kp = "stiff"
    with pytest.raises(wbc.InvalidInput, match="contact 'toe' kp"):
        cc.solve(qf, vf)
    cc.contacts[0].kp = 0.0
    with pytest.raises(wbc.InvalidInput, match="kp"):
        cc.entries[0].task.kp = None
    cc.entries[0].task._kp = None
    with pytest.raises(wbc.InvalidInput, match="task 'com_x'"):
        cc.solve(qf, vf)


def test_user_limits_and_tasks_run_in_the_engine(models, rng):
    """A subclass of a built-in limit, a limit whose rows vary and a user's task: inside the
    engine's stack (no fallback, no warning), the reference's answers."""

    class Tighter(wbc.TorqueLimit):
        pass

    class Varying(wbc.NormalForceLimit):
        constant = False  # e.g. a minimum that depends on the state

    class Custom(wbc.ComTask):
        pass

    tasks, reg = paper_stack("com-zmp")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for extra in ([Tighter(name="tighter", scale=0.8)], [Varying("toe")]):
            limits = contact_limits() + extra

            def make(backend, limits=limits):
                ctrl = wbc.ContactQPController(models.flight, toe(False), tasks, reg, limits=limits)
                return as_backend(ctrl, backend)

            py, cc = pair(models, make)
            assert cc._backend._stack.on_update is not None  # the Python state, for their rows
            for _ in range(20):
                q, v = flight_state(models, rng)
                agree(py.solve(q, v), cc.solve(q, v), 1e-8)
        custom = [wbc.ComTask("x", 0.3), Custom("z", 2.0, name="custom_z"), wbc.ZmpTask(0.0)]
        cc = wbc.ContactQPController(models.flight, toe(False), custom, reg)
        py = on_reference(wbc.ContactQPController(models.flight, toe(False), custom, reg))
        for _ in range(10):
            q, v = flight_state(models, rng)
            agree(py.solve(q, v), cc.solve(q, v), 1e-9)


def test_contact_solution_is_typed_and_frames_exported(models, rng):
    tasks, reg = paper_stack("com-zmp")
    cc = wbc.ContactQPController(models.flight, toe(True), tasks, reg, limits=contact_limits())
    stack = cc._backend._stack
    sol = stack.solve(*flight_state(models, rng), cc._backend._params())
    assert isinstance(sol, _compiled._core.ContactSolution)
    # no limit active at this state: stage 0's KKT solve answers (ProxSuite not run)
    assert sol.status is wbc.SolveStatus.SOLVED and sol.solver_status == "KKT"
    assert sol.iterations == 0 and sum(sol.active) == 0
    assert len(sol.active) == len(cc.limits) and all(isinstance(k, int) for k in sol.active)
    spec = _compiled.export_contact(models.flight, cc.contacts[0])
    frame = models.flight.frames[models.toe_frame_flight]
    assert spec.joint == frame.parentJoint  # the moment contact: force (x, z, m_y), held (x, z)
    assert spec.force_rows == [0, 2, 4] and spec.motion_rows == [0, 2] and not spec.local
    np.testing.assert_array_equal(spec.placement, frame.placement.homogeneous)
    names = tuple(_compiled._core.contact_parameter_names())
    assert names[:2] == ("kp", "kd") and all(hasattr(cc.contacts[0], n) for n in names[:2])


def test_heel_frame_placement_is_the_pinocchio_frame(models, rng):
    """A frame away from its joint (the heel): the C++ point equals Pinocchio's frame."""
    import pinocchio as pin

    tasks, reg = paper_stack("com-zmp")
    cc = wbc.ContactQPController(models.flight, [wbc.PointContact("heel")], tasks, reg)
    data = models.flight.createData()
    for _ in range(5):
        qf, vf = flight_state(models, rng)
        cc.prepare(qf, vf)
        pin.framesForwardKinematics(models.flight, data, qf)
        p = data.oMf[models.flight.getFrameId("heel")].translation
        close(cc._backend._stack.contact_position(0), (p[0], p[2]), 1e-12)
    assert math.isfinite(cc.solve(qf, vf).dynamics_residual)
