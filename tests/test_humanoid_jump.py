"""The humanoid's jump (sim.humanoid.jump): talos crouches, pushes off, flies and lands.

Each physical claim is checked against an identity of the dynamics: flight's momenta (m g and
a constant angular momentum), the impacts' impulse balance and zero closing velocities, the
stance wrenches inside their cones as the simulator's own contact solver computes them, and
the manifold RK4 against its order on a free-spinning body.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from sim.exceptions import InvalidParameter
from sim.humanoid.integrator import LieRK4
from sim.humanoid.jump import SCENARIO, SIDES, simulate_jump
from sim.humanoid.reach import TOLERANCE
from wbc.exceptions import InvalidInput

JUMPS = [  # (robot, the push-off profile's height asked, the least COM rise) [m]
    ("g1", 0.10, 0.05),
    # the rises of issue 26's must-show, near each robot's largest (sim.humanoid.reach): the
    # profile's heights are aim(robot, rise)'s
    ("g1", 0.2960, 0.13 - TOLERANCE),  # g1's largest: about 0.135 (35 N m ankles and waist)
    ("talos", 0.05, 0.025),
    ("talos", 0.3324, 0.095 - TOLERANCE),  # talos's largest: about 0.100 (knees at 7 rad/s)
]


@pytest.fixture(scope="module", params=JUMPS, ids=lambda j: f"{j[0]}-{j[1]}")
def run(request):
    robot, asked, _ = request.param
    return simulate_jump(robot, asked)


def _stance_rows(run, side):
    return np.array([i for i in range(len(run.t)) if run.closed[side][i]], dtype=int)


def test_the_humanoid_lands_through_the_declared_phases(run):
    assert run.status == "landed", run.reason
    seen = list(dict.fromkeys(run.phase))
    assert seen == SCENARIO.phases
    e = run.events
    assert e["crouch_end"] < e["take_off"] < min(e["touchdown_left"], e["touchdown_right"])
    assert max(e["touchdown_left"], e["touchdown_right"]) < e["rest"]
    # a real flight: the COM rose (what the push-off reached, below what it asked: talos's
    # knees' 7 rad/s velocity limit binds before the end of the push-off, and the angular
    # momentum task takes its share of the forces)
    asked = run.jump_height
    (least,) = [least for r, a, least in JUMPS if (r, a) == (run.humanoid.name, asked)]
    assert least < run.achieved_height <= asked + 1e-9
    assert np.all(np.diff(run.t) > 0.0)


def test_every_row_within_efforts_and_ranges(run):
    m = run.humanoid.model
    assert np.all(np.abs(run.tau[:, 6:]) <= m.effortLimit[6:] + 1e-9)
    assert np.all(run.tau[:, :6] == 0.0)
    assert np.all(run.q[:, 7:] >= m.lowerPositionLimit[7:] - 1e-12)
    assert np.all(run.q[:, 7:] <= m.upperPositionLimit[7:] + 1e-12)


def test_active_limits_per_phase_are_the_rows_at_a_bound(run):
    """summary.json's active limits: per phase, the rows whose QP answer had each limit at a
    bound; the torque limit's counts are the rows whose recorded torques reach an effort (a
    second count, from the CSV's own columns)."""
    m = run.humanoid.model
    effort = m.effortLimit[6:] * run.effort_scale
    at_effort = (np.abs(run.tau[:, 6:]) >= effort * (1 - 1e-9)).any(axis=1)
    assert list(run.active_limits) == list(dict.fromkeys(run.phase))
    for phase, counts in run.active_limits.items():
        rows = run.rows(phase)
        assert counts["torque"] == int(at_effort[rows].sum()), phase
        assert all(0 <= n <= len(rows) for n in counts.values())
    assert "wrench_left" in run.active_limits["landing"]


def test_stance_wrenches_inside_each_sole_cone(run):
    """On every row with a sole held: the simulator's wrench (pin.constraintDynamics) has
    f_z >= 0, the friction pyramid, the CoP in the sole; and equals the QP's (between the two
    touchdowns, the single-support QP's)."""
    mu = run.mu / math.sqrt(2.0)
    for side, sole in zip(SIDES, run.humanoid.soles, strict=True):
        rows = _stance_rows(run, side)
        assert len(rows) > 1000 or len(rows) > 0.6 * len(run.t)
        f = run.sim_forces[side][rows]
        scale = max(1.0, float(f[:, 2].max()))
        assert f[:, 2].min() >= -1e-9 * scale
        assert np.all(np.abs(f[:, 0]) <= mu * f[:, 2] + 1e-9 * scale)
        assert np.all(np.abs(f[:, 1]) <= mu * f[:, 2] + 1e-9 * scale)
        assert np.all(np.abs(f[:, 4]) <= sole.length / 2 * f[:, 2] + 1e-9 * scale)
        assert np.all(np.abs(f[:, 3]) <= sole.width / 2 * f[:, 2] + 1e-9 * scale)
        np.testing.assert_allclose(
            run.forces[side][rows], run.sim_forces[side][rows], atol=1e-9 * scale, rtol=0
        )


def test_take_off_with_both_forces_zero_and_the_soles_at_rest(run):
    flight = run.rows("flight")
    push = run.rows("push-off")
    k = flight[0]
    assert run.t[k] == run.events["take_off"]
    data = run.humanoid.model.createData()
    m = run.humanoid.model
    for side, sole in zip(SIDES, run.humanoid.soles, strict=True):
        assert not run.closed[side][k]
        assert run.closed[side][push[-1]]
        pin.forwardKinematics(m, data, run.q[k], run.v[k])
        pin.updateFramePlacements(m, data)
        vel = pin.getFrameVelocity(m, data, m.getFrameId(sole.frame), pin.LOCAL).vector
        assert np.abs(vel).max() < 1e-9  # held until the instant it leaves
    # the forces ramped to zero: the last push-off row carries little, none is negative
    last = push[-1]
    assert all(run.forces[s][last, 2] < 0.1 * run.humanoid.weight for s in SIDES)


def test_flight_momenta(run):
    """Airborne, the linear momentum changes by m g dt per step and the angular momentum about
    the COM is constant: Pinocchio's centroidal momentum at each recorded state."""
    m = run.humanoid.model
    mass = sum(i.mass for i in m.inertias)
    rows = [i for i in run.rows("flight") if not any(run.closed[s][i] for s in SIDES)]
    assert len(rows) > 100
    h = run.momentum[rows]
    dt = np.diff(run.t[rows])
    dlin = np.diff(h[:, :3], axis=0)
    expected = mass * m.gravity.linear[None, :] * dt[:, None]
    assert np.abs(dlin - expected).max() < 1e-9
    assert np.abs(h[:, 3:] - h[0, 3:]).max() < 1e-9
    # the COM's height is a parabola of g = 9.81 (a fit over the flight's rows)
    t, z = run.t[rows] - run.t[rows[0]], run.com[rows, 2]
    a2 = np.polyfit(t, z, 2)[0]
    assert abs(-2.0 * a2 - 9.81) < 1e-6


def test_impacts(run):
    """Each touchdown: the closing soles' velocities vanish, the kinetic energy does not grow,
    and the centroidal momentum changes by the sum of the contact impulses."""
    m = run.humanoid.model
    data = m.createData()
    assert {side for imp in run.impacts for side in imp.closing} == set(SIDES)
    for imp in run.impacts:
        ke = []
        for v in (imp.v_minus, imp.v_plus):
            M = pin.crba(m, data, imp.q)
            ke.append(0.5 * v @ M @ v)
        assert ke[1] <= ke[0] + 1e-9
        pin.forwardKinematics(m, data, imp.q, imp.v_plus)
        pin.updateFramePlacements(m, data)
        for side in imp.impulses:
            fid = m.getFrameId(run.humanoid.soles[SIDES.index(side)].frame)
            vel = pin.getFrameVelocity(m, data, fid, pin.LOCAL).vector
            assert np.abs(vel).max() < 1e-9
        h = []
        for v in (imp.v_minus, imp.v_plus):
            pin.computeCentroidalMomentum(m, data, imp.q, v)
            h.append(data.hg.vector.copy())
        com = data.com[0].copy()
        total = np.zeros(6)
        for side, impulse in imp.impulses.items():
            M = data.oMf[m.getFrameId(run.humanoid.soles[SIDES.index(side)].frame)]
            f, tau = M.rotation @ impulse[:3], M.rotation @ impulse[3:]
            total[:3] += f
            total[3:] += tau + np.cross(M.translation - com, f)
        np.testing.assert_allclose(h[1] - h[0], total, atol=1e-9 * max(1.0, np.abs(total).max()))


def test_runs_repeat_byte_for_byte(run):
    again = simulate_jump(run.humanoid.name, run.jump_height)
    assert again.q.tobytes() == run.q.tobytes()
    assert again.tau.tobytes() == run.tau.tobytes()
    assert again.events == run.events


def test_lie_rk4_is_fourth_order_on_a_spinning_body():
    """A free rigid body (one free-flyer) spinning about all three axes: RK4 on SE(3) conserves
    its angular momentum in world axes, and its error falls 16x when the step halves."""
    model = pin.Model()
    inertia = pin.Inertia(2.0, np.zeros(3), np.diag([0.1, 0.2, 0.3]))
    joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "base")
    model.appendBodyToJoint(joint, inertia, pin.SE3.Identity())
    model.gravity = pin.Motion.Zero()
    data = model.createData()
    rk4 = LieRK4(model)
    q0 = pin.neutral(model)
    v0 = np.array([0.1, 0.0, 0.0, 1.0, 2.0, 0.5])

    def accel(q, v, tau):
        return pin.aba(model, data, q, v, tau).copy()

    def run(steps, T=1.0):
        q, v = q0.copy(), v0.copy()
        for _ in range(steps):
            q, v = rk4.step(q, v, np.zeros(6), T / steps, accel)
        return q, v

    def world_momentum(q, v):
        R = pin.Quaternion(q[3:7]).toRotationMatrix()
        return R @ (np.diag([0.1, 0.2, 0.3]) @ v[3:])

    reference = run(4096)
    errors = [np.linalg.norm(pin.difference(model, run(n)[0], reference[0])) for n in (32, 64)]
    assert 12.0 < errors[0] / errors[1] < 20.0
    q, v = run(256)
    np.testing.assert_allclose(world_momentum(q, v), world_momentum(q0, v0), atol=1e-9)


def test_bad_input():
    with pytest.raises(InvalidInput, match="atlas"):
        simulate_jump("atlas", 0.05)
    with pytest.raises(InvalidInput, match="dt"):
        simulate_jump("talos", 0.05, dt=0.0)
    with pytest.raises(InvalidParameter, match="jump_height"):
        simulate_jump("talos", 5.0)


@pytest.fixture(scope="module")
def talos_case(tmp_path_factory):
    """``jumper simulate --robot talos --no-animation``, run once for the tests below (its exit
    code and folder); each test works on its own copy (a run's files are proved by the hashes
    in its summary.json, not by their path)."""
    from sim.cli import main

    out = tmp_path_factory.mktemp("talos_case") / "talos"
    return main(["simulate", "--robot", "talos", "--no-animation", "--out", str(out)]), out


def _copy_of(case, dest):
    import shutil

    code, out = case
    assert code == 0
    return shutil.copytree(out, dest)


def test_cli_writes_the_humanoid_jump(talos_case, tmp_path):
    import csv
    import json

    from sim.cli import main

    out = _copy_of(talos_case, tmp_path / "talos")
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "landed"
    assert summary["robot"] == "talos"
    # --jump-height is the COM rise: the profile is aimed until the flight's rise is it
    assert summary["com_rise_requested"] == 0.05
    assert abs(summary["com_rise"] - 0.05) <= 2e-4
    assert summary["profile_height"] > 0.05  # the limits take their share
    assert summary["peak_torque_over_effort"] <= 1.0 + 1e-12
    with open(out / "trajectory.csv") as f:
        rows = list(csv.reader(f))
    assert "q_leg_left_4_joint" in rows[0] and "fz_left" in rows[0] and "cop_right_x" in rows[0]
    assert len(rows) == summary["rows"] + 1
    assert {r[1] for r in rows[1:]} == {"crouch", "push-off", "flight", "landing"}
    # the active limits per phase, rows of that phase at most
    phase_rows = {p: sum(r[1] == p for r in rows[1:]) for p in summary["active_limits"]}
    assert set(phase_rows) == {"crouch", "push-off", "flight", "landing"}  # keys sorted
    for phase, counts in summary["active_limits"].items():
        assert {"torque", "joint_range"} <= set(counts), phase
        assert max(counts.values()) <= phase_rows[phase]
    figures = {"com.png", "forces.png", "cop.png", "torques.png", "momentum.png"}
    assert figures | {"trajectory.csv", "summary.json"} == {p.name for p in out.iterdir()}
    assert set(summary["files"]) == figures | {"trajectory.csv"}
    # a file jumper did not write, at a name a run writes, stops the next run: nothing touched
    (out / "forces.png").write_bytes(b"mine")
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    code = main(["simulate", "--robot", "talos", "--no-animation", "--out", str(out)])
    assert code == 2
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


@pytest.mark.parametrize(
    "argv",
    [
        ["--robot", "atlas"],
        ["--robot", "talos", "--foot", "human"],
        ["--robot", "g1", "--jump-height", "3"],
        ["--robot", "talos", "--jump-height", "0.15"],  # above the largest reachable, about 0.100
        ["--robot", "talos", "--mu", "0.5"],
        ["--robot", "talos", "--controller", "com"],
    ],
)
def test_cli_bad_input_one_line_exit_2_nothing_written(tmp_path, capsys, argv):
    from sim.cli import main

    out = tmp_path / "run"
    try:
        code = main(["simulate", *argv, "--out", str(out)])
    except SystemExit as exc:  # argparse's own refusal (an unknown choice)
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "error" in err
    assert not out.exists()


def test_take_off_rise_is_the_ballistic_height_of_the_flight(run):
    """The flight's COM rise (apex minus take-off, from the rows) is ż²/2g at take-off: what
    reach.take_off_rise computes from a push-off alone, for the same height asked."""
    from sim.humanoid.reach import take_off_rise

    rise = take_off_rise(run.humanoid.name, run.jump_height)
    k = run.rows("flight")[0]
    assert rise == pytest.approx(run.vcom[k, 2] ** 2 / (2 * 9.81), abs=1e-12)
    # the apex of the rows lies within a step's motion of the ballistic one
    assert abs(run.achieved_height - rise) < 1e-5


@pytest.mark.parametrize("peak", [0.2, 0.35, 0.45])
def test_the_aims_peak_search_closes_on_a_known_maximum(peak):
    """reach._peak, the aim's search for the largest rise where no height reached the one
    sought: on a parabola with its maximum at ``peak`` (seen as g1's push-off was, at 0.25,
    0.5 and above the profile's bound), its golden section ends within the interval's
    shrinkage, 0.618^3 of the bracket, and returns the best height it evaluated."""
    from sim.humanoid.reach import PEAK_EVALUATIONS, _peak

    calls = []

    def f(x):
        calls.append(x)
        seen[x] = 0.1 - (x - peak) ** 2
        return seen[x]

    seen = {0.25: 0.1 - (0.25 - peak) ** 2, 0.5: 0.1 - (0.5 - peak) ** 2, 1.0: -math.inf}
    value, asked = _peak(f, seen)
    assert len(calls) == PEAK_EVALUATIONS
    a, b = (0.125, 0.5) if peak < 0.375 else (0.25, 1.0)
    assert abs(asked - peak) <= 0.618 ** (PEAK_EVALUATIONS - 1) * (b - a)
    assert value == max(seen.values()) == seen[asked]


def test_a_controller_without_contact_has_the_free_floating_dynamics():
    """The flight's QP (no contact): its q̈ is Pinocchio's ABA under its own torques, the
    base unactuated, at a random state of g1; its joints' targets within their ranges."""
    import wbc
    from sim.humanoid import load_humanoid

    h = load_humanoid("g1")
    m = h.model
    rng = np.random.default_rng(3)
    q = pin.integrate(m, h.q0, 0.05 * rng.standard_normal(m.nv))
    v = 0.3 * rng.standard_normal(m.nv)
    names = h.actuated_joints()
    task = wbc.JointTask({n: 0.0 for n in names}, kp=400.0, kd=40.0)
    ctrl = wbc.ContactQPController(
        m,
        [],
        [wbc.TaskEntry(task, hard=False, weight=1.0)],
        [],
        limits=[wbc.TorqueLimit(), wbc.JointRangeLimit()],
        damping=1e-6,
    )
    result = ctrl.solve(q, v)
    tau = np.array(result.tau)
    assert np.all(tau[:6] == 0.0)
    assert np.all(np.abs(tau[6:]) <= m.effortLimit[6:] + 1e-9)
    a = pin.aba(m, m.createData(), q, v, tau)
    np.testing.assert_allclose(np.array(result.qdd), a, atol=1e-9)


@pytest.mark.browser
def test_jumper_view_plays_the_jump_live_with_the_meshes_in_chromium():
    """``jumper view --robot talos``: a live meshcat page on 127.0.0.1 with every visual mesh
    of talos loaded and the COM mark moving; Ctrl-C stops it and its server."""

    from sim.humanoid import load_humanoid
    from sim.humanoid.view import visual_model

    from .test_humanoid_balance import moves, wait_for_meshes
    from .test_viewer import chromium, js_errors, start_view, stop

    proc, url = start_view("--robot", "talos", "--port", "0")
    try:
        with chromium(page_load_timeout=120) as driver:
            driver.get(url)

            class Talos:  # visual_model reads the run's robot only
                humanoid = load_humanoid("talos")

            scene = wait_for_meshes(driver, "talos", len(visual_model(Talos()).geometryObjects))
            assert moves(driver, "talos", scene), "the animation does not advance"
            assert not js_errors(driver, ("/favicon.ico",)), js_errors(driver, ("/favicon.ico",))
        assert proc.poll() is None  # still serving
    finally:
        stop(proc)
    assert proc.returncode is not None


def test_the_papers_conclusion_on_a_humanoid():
    """The paper's three push-offs on talos (sim.humanoid.compare): dropping the CoP rows
    (com) asks the ground for a moment beyond a sole; dropping the COM's horizontal tasks
    (zmp) keeps every CoP inside but lets the COM drift; both (com-zmp) do neither."""
    from sim.humanoid.compare import compare_pushoffs

    r = compare_pushoffs("talos", 0.0584)
    assert all(v["status"] == "took off" for v in r.values())
    assert r["com-zmp"]["moment_beyond_sole"] <= 1e-9
    assert r["zmp"]["moment_beyond_sole"] <= 1e-9
    assert r["com"]["moment_beyond_sole"] > 1.0  # N m the ground cannot give
    assert r["zmp"]["com_drift"] > 2.0 * r["com-zmp"]["com_drift"]


def test_sim_simulate_runs_the_humanoids_jump_as_the_cli_does(talos_case):
    """sim.simulate(robot=...) is the CLI's humanoid jump (one function, humanoid_jump): the
    same rise, rows and profile as `jumper simulate --robot talos --jump-height 0.05` wrote."""
    import json

    import sim

    run = sim.simulate(robot="talos", jump_height=0.05)
    code, out = talos_case
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert run.status == summary["status"] == "landed"
    assert run.requested_rise == summary["com_rise_requested"] == 0.05
    assert run.jump_height == summary["profile_height"]
    assert run.achieved_height == summary["com_rise"] and len(run.t) == summary["rows"]


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"robot": "atlas"}, "robot"),
        ({"robot": "talos", "contact": "physical"}, "contact"),
        ({"robot": "g1", "foot": "human"}, "foot"),
        ({"robot": "g1", "mu": 0.5}, "mu"),
        ({"robot": "talos", "jump_height": 0.5}, "jump_height"),
    ],
)
def test_sim_simulate_with_a_robot_refuses_what_its_jump_does_not_take(kwargs, name):
    import sim

    with pytest.raises(InvalidInput, match=name):
        sim.simulate(**kwargs)


def test_a_jumper_case_after_a_humanoid_one_in_the_same_folder(talos_case, tmp_path):
    """A rerun of the other kind proves the earlier run's files from its summary.json and
    removes them: the folder holds one run's files, never a mix."""
    from sim import outputs
    from sim.cli import main

    out = _copy_of(talos_case, tmp_path / "case")  # the humanoid's run, in this folder
    assert main(["simulate", "--no-animation", "--out", str(out)]) == 0
    assert {p.name for p in out.iterdir()} == set(outputs.CASE_FILES) - {"animation.html"}
