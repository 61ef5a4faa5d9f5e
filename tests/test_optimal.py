"""Issue 28, first part: the push-off's optimal-control problem (sim.optimal) on box-FDDP.

Checked against the physics, not the solver: Pinocchio's ABA reproduces every node from the
last with the OCP's integrator, the torques are within the efforts, the joints within their
ranges, and the ground force (from the RNEA's toe hinge, an independent computation) pushes
and stays in the cone; the model's analytical derivatives are its finite differences; the
optimum jumps higher than the paper's push-off; the tracked run takes off where the optimum
does, within the limits.
"""

import json
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest

import sim
import wbc
from sim.optimal import model as ocp_model
from sim.optimal import optimal_push_off

DT = 0.004  # the CLI's default (at 10 ms box-FDDP stops at its iteration limit)


@pytest.fixture(scope="module")
def models():
    return wbc.jumper.load_models()


@pytest.fixture(scope="module")
def optimum(models):
    return optimal_push_off(dt=DT, models=models)


@pytest.fixture(scope="module")
def tracked(optimum):
    return optimum.simulate()


def test_pinocchio_reproduces_every_node_with_the_solvers_integrator(optimum, models):
    model, data = models.stance, models.stance.createData()
    nv, dt = model.nv, optimum.dt

    def f(x, tau):
        return np.concatenate((x[nv:], pin.aba(model, data, x[:nv], x[nv:], tau)))

    worst = 0.0
    for k in range(len(optimum.u)):
        x, tau = optimum.x[k], optimum.tau[k]
        # classical RK4, the torques held over the node (Crocoddyl's RKType.four)
        k1 = f(x, tau)
        k2 = f(x + 0.5 * dt * k1, tau)
        k3 = f(x + 0.5 * dt * k2, tau)
        k4 = f(x + dt * k3, tau)
        x_next = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        worst = max(worst, float(np.abs(x_next - optimum.x[k + 1]).max()))
    assert worst < 1e-8, worst
    assert np.array_equal(optimum.x[0][nv:], np.zeros(nv))  # from rest
    np.testing.assert_allclose(optimum.x[0][:nv], sim.simulate(t_max=0.1).rows[0][4:8])


def test_torques_ranges_ground_force_and_friction_hold_at_every_node(optimum, models):
    model, data = models.stance, models.stance.createData()
    nv = model.nv
    effort = model.effortLimit[1:]
    assert np.all(optimum.tau[:, 0] == 0.0)  # the physical toe gives no moment
    assert np.all(np.abs(optimum.tau[:, 1:]) <= effort + 1e-9)
    # they bind: the knee and the hip at their efforts; the ankle, which also places the COM
    # over the toe at the take-off, near its own
    peak = np.abs(optimum.tau[:, 1:]).max(axis=0) / effort
    assert peak[1:].min() > 0.999 and peak[0] > 0.95, peak
    q, v = optimum.x[:, :nv], optimum.x[:, nv:]
    assert np.all(q[:, 1:] >= model.lowerPositionLimit[1:] - 1e-9)
    assert np.all(q[:, 1:] <= model.upperPositionLimit[1:] + 1e-9)
    assert np.all(np.abs(v[:, 1:]) <= model.velocityLimit[1:] + 1e-9)
    weight = pin.computeTotalMass(model) * 9.81
    for k in range(len(optimum.u)):
        a = pin.aba(model, data, q[k], v[k], optimum.tau[k])
        (fx, fz), toe = wbc.paper.ground_reaction(model, data, q[k], v[k], a)  # the RNEA's hinge
        np.testing.assert_allclose((fx, fz), optimum.grf[k], atol=1e-6 * weight)
        assert abs(toe) < 1e-6
        assert fz >= -1e-9 * weight and abs(fx) <= optimum.mu * fz + 1e-9 * weight, (k, fx, fz)
    # the take-off's condition (the normal force with no torque at most zero): the next test
    assert all(value < 1e-4 for value in optimum.violation.values()), optimum.violation


def test_the_take_off_leaves_without_spin_above_the_toe_as_the_push_stops(optimum, models):
    """The take-off's rows, recomputed: the angular momentum about the COM (Pinocchio's
    centroidal momentum), the COM's offset from the toe, and the normal force with no torque
    (the RNEA's toe hinge on ABA's answer) at most zero: the toe leaves as the push stops."""
    model, data = models.stance, models.stance.createData()
    nv = model.nv
    q, v = optimum.x[-1, :nv], optimum.x[-1, nv:]
    pin.computeCentroidalMomentum(model, data, q, v)
    assert abs(data.hg.angular[1]) <= ocp_model.TAKEOFF_MOMENTUM + 1e-4
    assert abs(data.com[0][0] - models.toe_x) <= ocp_model.TAKEOFF_OFFSET + 1e-4
    a = pin.aba(model, data, q, v, np.zeros(nv))
    (_, fz), _ = wbc.paper.ground_reaction(model, data, q, v, a)
    assert fz <= 1e-4, fz


def test_the_apex_is_the_ballistic_height_of_the_take_off_state(optimum, models):
    model, data = models.stance, models.stance.createData()
    nv = model.nv
    pin.centerOfMass(model, data, optimum.x[-1, :nv], optimum.x[-1, nv:])
    vz = data.vcom[0][2]
    assert vz > 0
    assert optimum.apex == pytest.approx(data.com[0][2] + vz**2 / (2 * 9.81), abs=1e-12)
    assert optimum.takeoff_com_velocity[1] == pytest.approx(vz, abs=1e-12)


def test_the_optimum_jumps_higher_than_the_papers_push_off(optimum):
    paper = sim.simulate(contact="physical").summary["apex_com_z"]
    assert optimum.apex > paper + 0.2, (optimum.apex, paper)
    assert optimum.converged


def _fd(f, x, eps=1e-6):
    cols = []
    for i in range(len(x)):
        dx = np.zeros_like(x)
        dx[i] = eps
        cols.append((f(x + dx) - f(x - dx)) / (2 * eps))
    return np.array(cols).T


@pytest.mark.parametrize(
    "terminal, heel",
    [(False, False), (False, True), (True, False)],
    ids=["node", "heel", "take-off"],
)
def test_the_models_derivatives_are_its_finite_differences(models, terminal, heel):
    model = models.stance
    effort = model.effortLimit.copy()
    effort[0] = 0.0
    node = ocp_model.StancePushOff(
        model, effort, 0.8, terminal=terminal, toe_x=0.1, heel=1e-3 if heel else None
    )
    node.penalty = 10.0
    data = node.createData()
    rng = np.random.default_rng(3)
    x = np.concatenate(([0.45, 0.3, -1.5, 1.0], rng.normal(0.0, 2.0, 4)))
    x[4] = abs(x[4]) + 1.0  # moving up (the apex's max(ż, 0) away from its kink)
    u = rng.uniform(-0.6, 0.6, node.nu)
    if terminal:
        u = None

    def out(x_, u_, what):
        node.calc(data, x_, u_)
        return np.array(getattr(data, what), dtype=float).copy()

    node.calc(data, x, u)
    node.calcDiff(data, x, u)
    if terminal:
        grad = _fd(lambda y: np.array([out(y, None, "cost")]), x)[0]
        np.testing.assert_allclose(data.Lx, grad, rtol=1e-5, atol=1e-6)
        # the take-off's rows: angular momentum, COM offset, the normal force with no torque
        Gx = np.array(data.Gx)
        np.testing.assert_allclose(Gx, _fd(lambda y: out(y, None, "g"), x), rtol=1e-5, atol=1e-6)
        return
    Fx, Fu = np.array(data.Fx), np.array(data.Fu)
    Gx, Gu = np.array(data.Gx), np.array(data.Gu)
    np.testing.assert_allclose(Fx, _fd(lambda y: out(y, u, "xout"), x), rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(Fu, _fd(lambda w: out(x, w, "xout"), u), rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(Gx, _fd(lambda y: out(y, u, "g"), x), rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(Gu, _fd(lambda w: out(x, w, "g"), u), rtol=1e-5, atol=1e-6)
    # the cost's gradient, the penalty's included (a state bound and a force row violated)
    x = x.copy()
    x[1] = 0.6  # the ankle past its range
    if heel:
        x[0] = -1.2  # the heel below the ground
    node.calc(data, x, u)
    node.calcDiff(data, x, u)
    assert np.count_nonzero(data.violation[: 2 * model.nv]) and np.count_nonzero(
        data.violation[2 * model.nv :]
    ), data.violation
    assert not heel or data.violation[0] < 0.0
    Lx, Lu = np.array(data.Lx), np.array(data.Lu)
    grad = _fd(lambda y: np.array([out(y, u, "cost")]), x)[0]
    grad_u = _fd(lambda w: np.array([out(x, w, "cost")]), u)[0]
    # central differences resolve about 1e-9 of the cost's largest slope
    scale = max(np.abs(grad).max(), np.abs(grad_u).max())
    np.testing.assert_allclose(Lx, grad, rtol=1e-5, atol=1e-9 * scale)
    np.testing.assert_allclose(Lu, grad_u, rtol=1e-5, atol=1e-9 * scale)


def test_the_flat_foots_node_its_derivatives_and_its_wrench(models):
    """The human foot's flat node (sim.optimal.flat): its derivatives are its finite
    differences (the dynamics, the rows, the cost with the penalty on), its ground wrench is
    the simulator's flat stance's (``wbc.paper.GroundReaction`` on the stance's RNEA), and its
    joints move as the welded-foot model's ABA says, the toe hinge still."""
    from sim.human import heel_distance
    from sim.optimal.flat import FlatPushOff

    model = models.stance
    length = heel_distance(models)
    node = FlatPushOff(model, model.effortLimit, 0.8, length, last=True)
    node.penalty = 10.0
    data = node.createData()
    rng = np.random.default_rng(2)
    x = np.concatenate(([0.0, 0.3, -1.5, 1.0, 0.0], rng.normal(0.0, 2.0, 3)))
    u = rng.uniform(-0.6, 0.6, node.nu)

    def out(x_, u_, what):
        node.calc(data, x_, u_)
        return np.array(getattr(data, what), dtype=float).copy()

    node.calc(data, x, u)
    node.calcDiff(data, x, u)
    assert np.count_nonzero(data.violation)  # the penalty's terms are in the gradient
    got = {k: np.array(getattr(data, k)) for k in ("Fx", "Fu", "Gx", "Gu", "Lx", "Lu")}
    np.testing.assert_allclose(got["Fx"], _fd(lambda y: out(y, u, "xout"), x), atol=1e-5)
    np.testing.assert_allclose(got["Fu"], _fd(lambda w: out(x, w, "xout"), u), atol=1e-5)
    np.testing.assert_allclose(got["Gx"], _fd(lambda y: out(y, u, "g"), x), atol=1e-6)
    np.testing.assert_allclose(got["Gu"], _fd(lambda w: out(x, w, "g"), u), atol=1e-6)
    cost = _fd(lambda y: np.array([out(y, u, "cost")]), x)[0]
    np.testing.assert_allclose(got["Lx"], cost, rtol=1e-5, atol=1e-6)
    cost_u = _fd(lambda w: np.array([out(x, w, "cost")]), u)[0]
    np.testing.assert_allclose(got["Lu"], cost_u, rtol=1e-5, atol=1e-6)
    q, v, a, (fx, fz, moment) = node.wrench(data, x, u)
    (gx, gz), toe_moment = wbc.paper.GroundReaction(model, model.createData())(q, v, a)
    np.testing.assert_allclose((fx, fz, moment), (gx, gz, toe_moment), rtol=1e-12, atol=1e-9)
    assert a[0] == 0.0
    # the stance's ABA with the ground's moment at the toe: the foot stays flat, the joints
    # accelerate as the node says
    tau = node.B @ u
    tau[0] = moment
    np.testing.assert_allclose(pin.aba(model, model.createData(), q, v, tau), a, atol=1e-8)


@pytest.fixture(scope="module")
def human(models):
    return optimal_push_off(dt=0.01, foot="human", models=models)  # --foot human's defaults


def test_the_human_foots_optimum_keeps_the_foot_flat_then_lifts_the_heel(human, models):
    """``--foot human``: the flat nodes' joints move as the welded-foot model's ABA says (a
    hand-written RK4 of the reduced model) with the foot still, the toe's and the heel's normal
    forces >= 0 from the stance's RNEA, the heel unloaded at the heel-off; then the passive toe
    (the stance's RK4), the heel above the ground; the take-off as the toe's."""
    from sim.human import heel_distance
    from sim.human.foot import split

    model = models.stance
    reduced = pin.buildReducedModel(model, [1], np.zeros(model.nq))
    rdata, data = reduced.createData(), model.createData()
    nv, dt, k_off = model.nv, human.dt, human.heel_off
    assert human.converged and max(human.violation.values()) == 0.0, human.violation
    assert 0 < k_off < len(human.u) and human.foot == "human"

    def flat(y, tau):
        return np.concatenate((y[3:], pin.aba(reduced, rdata, y[:3], y[3:], tau)))

    def toe(y, tau):
        return np.concatenate((y[nv:], pin.aba(model, data, y[:nv], y[nv:], tau)))

    weight = pin.computeTotalMass(model) * 9.81
    length = heel_distance(models)
    for k in range(len(human.u)):
        x, tau = human.x[k], human.tau[k]
        if k < k_off:
            assert x[0] == 0.0 and x[nv] == 0.0 and human.x[k + 1, 0] == 0.0  # the foot flat
            f, y, t = flat, np.r_[x[1:nv], x[nv + 1 :]], tau[1:]
        else:
            f, y, t = toe, x, tau
            assert tau[0] == 0.0 and x[0] >= -1e-9  # the passive toe, the heel above the ground
        k1 = f(y, t)
        k2 = f(y + 0.5 * dt * k1, t)
        k3 = f(y + 0.5 * dt * k2, t)
        k4 = f(y + dt * k3, t)
        y_next = y + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        want = (
            human.x[k + 1] if k >= k_off else np.r_[human.x[k + 1, 1:nv], human.x[k + 1, nv + 1 :]]
        )
        np.testing.assert_allclose(y_next, want, atol=1e-8)
        assert np.all(np.abs(tau[1:]) <= models.effort_limit + 1e-9)
        if k < k_off:  # the ground's wrench from the RNEA, split between toe and heel
            a = np.r_[0.0, pin.aba(reduced, rdata, x[1:nv], x[nv + 1 :], tau[1:])]
            (fx, fz), moment = wbc.paper.GroundReaction(model, data)(x[:nv], x[nv:], a)
            assert moment == pytest.approx(tau[0], abs=1e-6)
            (_, toe_z), (_, heel_z) = split((fx, fz), moment, length)
            assert toe_z >= -1e-9 * weight and heel_z >= -1e-9 * weight, (k, toe_z, heel_z)
            assert abs(fx) <= human.mu * fz + 1e-9 * weight
    (_, _), (_, heel_z) = split(human.grf[k_off - 1], float(human.tau[k_off - 1, 0]), length)
    assert heel_z <= 0.0201 * weight  # the heel-off: unloaded
    q, v = human.x[-1, :nv], human.x[-1, nv:]
    pin.computeCentroidalMomentum(model, data, q, v)
    assert abs(data.hg.angular[1]) <= ocp_model.TAKEOFF_MOMENTUM + 1e-4
    assert abs(data.com[0][0] - models.toe_x) <= ocp_model.TAKEOFF_OFFSET + 1e-4


def test_the_human_foots_optimum_is_a_human_trajectory(human):
    from sim.optimal.output import optimum_result
    from sim.schema import HUMAN_COLUMNS

    run = optimum_result(human)
    assert run.columns[-len(HUMAN_COLUMNS) :] == list(HUMAN_COLUMNS)
    support = list(run.column("support"))
    k = human.heel_off
    assert support == ["flat"] * k + ["toe"] * (len(human.u) - k) + ["none"]
    s = run.summary
    assert s["foot"] == "human" and s["heel_off_time"] == pytest.approx(k * human.dt)
    assert s["status"] == "optimal" and s["apex_com_z"] == human.apex
    # the heel's forces carry the toe's moment; its position on the ground while flat
    flat = np.arange(k)
    np.testing.assert_allclose(run.column("heel_z")[flat], 0.0, atol=1e-12)
    total = run.column("f_toe_z")[flat] + run.column("f_heel_z")[flat]
    np.testing.assert_allclose(total, run.column("grf_z")[flat], rtol=1e-12, atol=1e-9)


def test_the_tracked_push_off_follows_the_optimum_and_lands(optimum, tracked, models):
    """Issue 28's must-show: the tracked run lands, its push-off COM within 1 cm of the
    optimum's (here within 1 mm at every node), its jump within 5 % (here 0.5 %), its torques,
    normal force and friction within their limits."""
    s = tracked.summary
    assert s["controller"] == "optimal" and s["status"] == "landed", s["reason"]
    assert abs(s["takeoff_time"] - optimum.duration) < 0.25 * optimum.dt, s["takeoff_time"]
    t, x, z = _push_off(tracked)
    stance, data = models.stance, models.stance.createData()
    for k in range(len(optimum.u)):
        i = int(np.argmin(np.abs(t - optimum.t[k])))
        assert abs(t[i] - optimum.t[k]) < 1e-9
        com = pin.centerOfMass(stance, data, optimum.x[k, : stance.nv])
        assert np.hypot(x[i] - com[0], z[i] - com[2]) < 1e-3, (k, x[i] - com[0], z[i] - com[2])
    rise = optimum.apex - optimum.takeoff_com[1]
    assert s["measured_jump_height"] == pytest.approx(rise, rel=5e-3)
    # the rise it asked for is the optimum's, and it made it
    assert s["requested_jump_height"] == rise and s["target_missed"] is False
    assert s["apex_com_z"] == pytest.approx(optimum.apex, abs=5e-3)
    effort = models.stance.effortLimit[1:]
    peak = np.array([s["pushoff_peak_joint_torque"][j] for j in ("ankle", "knee", "hip")])
    assert np.all(peak <= effort * (1 + 1e-9)), peak
    assert s["max_friction_ratio"] <= 0.8 and s["min_normal_force"] >= 0.0


def test_every_duration_allowed_has_a_paper_profile_for_the_warm_start():
    from sim.optimal.track import DURATIONS, paper_profile, tracking_params

    for duration in np.linspace(*DURATIONS, 26):
        profile = paper_profile(float(duration), 0.76)
        assert profile.duration == pytest.approx(duration)
        assert tracking_params(float(duration)).push_off.duration == pytest.approx(duration)


def test_bad_input_is_a_named_error():
    for kwargs, name in (
        ({"effort_scale": 0.0}, "effort_scale"),
        ({"duration": 5.0}, "duration"),
        ({"duration": 0.8}, "duration"),  # no paper profile rises throughout in 0.8 s
        ({"contact": "sticky"}, "contact"),
        ({"dt": float("nan")}, "dt"),
        ({"crouch": (0.5, -3.0, 1.4)}, "crouch"),
        ({"heel_off": 0.5}, "heel_off"),  # the toe has no heel: it would be ignored
        ({"foot": "human", "heel_off": 1.0}, "heel_off"),
        ({"foot": "flat"}, "foot"),
    ):
        with pytest.raises(wbc.JumperError, match=name):
            optimal_push_off(**kwargs)


def _cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "jumper", "optimize", *args],
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_cli_writes_the_optimum_and_the_tracked_jump_and_refuses_bad_input(tmp_path):
    out = tmp_path / "opt"
    proc = _cli("--dt", "0.01", "--no-animation", "--out", str(out))  # 10 ms nodes: ~5 s
    assert proc.returncode == 0, proc.stderr
    assert "optimum (physical, efforts x 1): apex" in proc.stdout and not proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["controller"] == "optimal" and summary["solver"] == "box-FDDP"
    assert summary["status"] == "optimal" and summary["contact"] == "physical"
    assert summary["nodes"] == 30 and summary["takeoff_time"] == pytest.approx(0.3)
    assert (out / "joints.png").is_file()
    # the optimum's nodes in the trajectory's schema, read back: the push-off's nodes and the
    # take-off, its COM at the summary's
    run = sim.load_trajectory(out / "trajectory.csv")
    assert list(run.column("phase")) == ["push_off"] * 30 + ["flight"]
    assert np.allclose(run.column("t"), np.arange(31) * 0.01, rtol=0, atol=1e-12)
    assert run.column("com_z")[-1] == summary["takeoff_com_z"]
    tracked = json.loads((out / "tracked" / "summary.json").read_text())
    assert tracked["controller"] == "optimal" and tracked["status"] == "landed"
    assert tracked["apex_com_z"] == pytest.approx(summary["apex_com_z"], abs=0.01)
    for args, text in (
        (["--effort-scale", "0"], "effort_scale = 0.0"),
        (["--duration", "5"], "duration = 5.0"),
        (["--contact", "sticky"], "invalid choice"),
        (["--crouch", "0.5,-3.0,1.4"], "crouch"),  # the knee past its range
        (["--crouch", "0.5,-2.0"], "invalid crouch"),
        (["--foot", "human", "--contact", "ideal"], "'physical' with foot 'human'"),
        (["--foot", "human", "--paper-best"], "'toe' with --paper-best or --random"),
        (["--foot", "human", "--heel-off", "1.5"], "heel_off = 1.5"),
    ):
        bad = tmp_path / "bad"
        proc = _cli(*args, "--out", str(bad))
        assert proc.returncode == 2 and text in proc.stderr, proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr
        assert not bad.exists()


def _push_off(run):
    at = np.asarray(run.column("phase")).astype(str) == "push_off"
    return run.column("t")[at], run.column("com_x")[at], run.column("com_z")[at]


def test_a_reference_trajectory_is_tracked_to_its_own_push_off(tracked, models, tmp_path):
    """Item 2: ``simulate(reference=trajectory.csv)`` replays a push-off read from its file (here
    the tracked optimum's, written and read back): the same COM to 1e-9 m at every step, the
    take-off in the same step, the efforts kept (the QP's hard rows), then its own flight and
    landing."""
    from sim.outputs import write_csv

    csv = write_csv(tracked, tmp_path / "trajectory.csv")
    again = sim.simulate(contact="physical", reference=csv)
    (t0, x0, z0), (t1, x1, z1) = _push_off(tracked), _push_off(again)
    assert len(t1) == len(t0) and np.array_equal(t1, t0)
    assert np.abs(z1 - z0).max() < 1e-9 and np.abs(x1 - x0).max() < 1e-9
    s, r = again.summary, tracked.summary
    # in the same 1 ms step: past the reference's last row its accelerations are held, where
    # the control law went on (0.31004 s against 0.31024 s here)
    assert abs(s["takeoff_time"] - r["takeoff_time"]) < 1e-3
    assert s["controller"] == "reference" and s["apex_com_z"] > 1.8
    peaks = np.array([s["pushoff_peak_joint_torque"][j] for j in ("ankle", "knee", "hip")])
    assert np.all(peaks <= models.effort_limit * (1 + 1e-9)), peaks


def test_the_optimums_own_nodes_as_a_reference_land_within_5_percent_of_it(optimum, models):
    """``jumper simulate --reference DIR/trajectory.csv`` on ``jumper optimize``'s file (the
    optimum's 4 ms nodes, its torques held over each): the generic reference tracker lands,
    its rise within 5 % of the optimum's (measured: 2 % under, its PD clipped at the efforts
    the optimum rides), within the efforts over the whole jump."""
    from sim.optimal.output import optimum_result

    s = sim.simulate(contact="physical", reference=optimum_result(optimum)).summary
    assert s["status"] == "landed", s["reason"]
    rise = optimum.apex - optimum.takeoff_com[1]
    assert s["measured_jump_height"] == pytest.approx(rise, rel=0.05)
    peaks = np.array([s["peak_joint_torque"][j] for j in ("ankle", "knee", "hip")])
    assert np.all(peaks <= models.effort_limit * (1 + 1e-9)), peaks


def test_a_reference_at_half_the_efforts_keeps_them_and_jumps_lower(tracked, models):
    half = sim.simulate(contact="physical", reference=tracked, effort_scale=0.5)
    s = half.summary
    peaks = np.array([s["peak_joint_torque"][j] for j in ("ankle", "knee", "hip")])
    push = np.array([s["pushoff_peak_joint_torque"][j] for j in ("ankle", "knee", "hip")])
    assert np.all(push <= 0.5 * models.effort_limit * (1 + 1e-9)), push
    # and so do the flight and the landing (the limits' controllers after the push-off)
    assert np.all(peaks <= 0.5 * models.effort_limit * (1 + 1e-9)), peaks
    assert push.max() / (0.5 * models.effort_limit[np.argmax(push)]) > 0.99  # it binds
    assert s["parameters"]["effort_scale"] == 0.5 and peaks.max() > 0
    assert (s["apex_com_z"] or 0.0) < tracked.summary["apex_com_z"] - 0.2
    # it asked for the reference's own rise, and missed it
    assert s["requested_jump_height"] == tracked.summary["measured_jump_height"]
    assert s["target_missed"] is True


def test_a_bad_reference_is_a_named_error(tracked, tmp_path):
    from sim.exceptions import InvalidParameter, TrajectoryFileError
    from sim.outputs import write_csv

    rows = write_csv(tracked, tmp_path / "whole.csv").read_text().splitlines()
    flight = tmp_path / "flight.csv"  # a trajectory without its push-off
    flight.write_text("\n".join([rows[0], *(r for r in rows[1:] if ",flight," in r)]) + "\n")
    for kwargs, error, text in (
        ({"reference": flight}, InvalidParameter, "reference = "),
        ({"reference": tmp_path / "none.csv"}, TrajectoryFileError, "none.csv"),
        ({"reference": tracked, "effort_scale": 0.0}, InvalidParameter, "effort_scale = 0.0"),
        ({"reference": tracked, "params": sim.JumpParameters()}, InvalidParameter, "params = "),
        ({"reference": tracked, "contact": "sticky"}, Exception, "sticky"),
    ):
        with pytest.raises(error, match=text):
            sim.simulate(**kwargs)


def test_cli_tracks_a_reference_and_refuses_what_it_cannot_use(tracked, tmp_path):
    from sim.outputs import write_csv

    csv = write_csv(tracked, tmp_path / "trajectory.csv")
    out = tmp_path / "ref"
    cmd = [sys.executable, "-m", "jumper", "simulate", "--reference", str(csv)]
    proc = subprocess.run(
        [*cmd, "--contact", "physical", "--no-animation", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert "tracked (physical)" in proc.stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["controller"] == "reference"
    assert summary["takeoff_time"] == pytest.approx(tracked.summary["takeoff_time"], abs=1e-3)
    for args, text in (
        (["--limits"], "drop --limits"),
        (["--controller", "com"], "drop --controller"),
        (["--robot", "talos"], "--reference"),
    ):
        bad = tmp_path / "bad"
        proc = subprocess.run(
            [*cmd, *args, "--out", str(bad)], capture_output=True, text=True, timeout=300
        )
        assert proc.returncode == 2 and text in proc.stderr, proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1 and not bad.exists()
