"""The whole jump: the paper's three experiments, events, flight physics, CSV contract."""

import csv
import math
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

import wbc
from sim import simulate
from sim.outputs import write_csv, write_summary
from sim.profiles import VerticalProfile

G = 9.81


@pytest.fixture(scope="session")
def runs():
    cache = {}

    def get(controller, contact="ideal", solver="qp"):
        key = (controller, contact, solver)
        if key not in cache:
            cache[key] = simulate(controller, solver, contact)
        return cache[key]

    return get


def pushoff(result, name):
    return result.column(name)[result.phase_mask("push_off")]


def test_com_only(runs):
    ideal = runs("com", "ideal")
    s = ideal.summary
    assert s["pushoff_max_abs_com_x"] <= 1e-3
    assert s["pushoff_max_abs_tau_alpha"] >= 10.0
    phys = runs("com", "physical")
    # the ankle passes its stop before the body falls (issue 27: range_exceeded, which the
    # stance's 0.05 rad margin had let through as "fallen" or "slipped" later)
    assert phys.status in ("fallen", "slipped", "range_exceeded")
    # no vertical jump: it never takes off, or leaves with drift or rotation
    if phys.summary["takeoff_time"] is not None:
        assert abs(phys.summary["takeoff_com_velocity"][0]) > 0.05
    assert max(abs(pushoff(phys, "com_x") - pushoff(phys, "q_xF"))) > 5e-3


def test_zmp_only(runs):
    r = runs("zmp", "ideal")
    assert np.abs(pushoff(r, "tau_alpha")).max() <= 1e-6
    assert r.summary["takeoff_time"] is not None
    offset = abs(r.summary["takeoff_com_velocity"][0])
    flight = r.phase_mask("flight")
    first = np.argmax(flight)
    drift = abs(r.column("com_x")[first] - r.column("q_xF")[first])
    assert drift >= 0.01 or offset >= 0.05


def test_com_and_zmp(runs):
    ideal, phys = runs("com-zmp", "ideal"), runs("com-zmp", "physical")
    for r in (ideal, phys):
        s = r.summary
        assert s["pushoff_max_abs_com_x"] <= 1e-3
        assert np.abs(pushoff(r, "tau_alpha_required")).max() <= 1e-6
        assert abs(s["takeoff_com_velocity"][0]) <= 0.01
        assert 0.25 <= s["jump_height"] <= 0.45
        assert 0.2 <= s["takeoff_time"] <= 0.4
        assert s["status"] == "landed", s["reason"]
        last = r.rows[-1]
        assert last[1] == "rest"
        assert abs(r.column("com_x")[-1] - r.column("q_xF")[-1]) <= 1e-2
        for joint, peak in s["pushoff_peak_joint_torque"].items():
            assert peak <= s["effort_limit"][joint], (joint, peak)
    # ideal and physical give the same jump: the controller needs no toe torque
    a = np.array([row[2:20] for row in ideal.rows])
    b = np.array([row[2:20] for row in phys.rows])
    assert a.shape == b.shape
    assert np.abs(a - b).max() <= 1e-6


@pytest.mark.parametrize("controller", ["com", "zmp", "com-zmp"])
def test_closed_form_and_qp_same_trajectory(runs, controller):
    a = runs(controller, "ideal", "closed-form")
    b = runs(controller, "ideal", "qp")
    A = np.array([row[2:20] for row in a.rows])
    B = np.array([row[2:20] for row in b.rows])
    assert A.shape == B.shape
    assert np.abs(A - B).max() <= 1e-6
    assert a.status == b.status


def test_takeoff_inside_step(runs, models):
    r = runs("com-zmp")
    t_off = r.summary["takeoff_time"]
    dt = r.summary["dt"]
    k = int(np.argmax(r.phase_mask("flight")))
    assert r.rows[k][0] == t_off
    # the take-off state is where the stance dynamics' normal force is zero
    state = wbc.RobotState(models.stance)
    q = np.array(r.rows[k][4:8])
    v = np.array(r.rows[k][10:14])
    state.update(q, v)
    from sim.toe.controllers import PushOffController

    p = r.summary["parameters"]
    prof = VerticalProfile(p["jump_height"], p["pushoff_duration"], p["stroke"])
    ctrl = PushOffController(models, "com-zmp", "qp", prof, p["c1"], p["c2"], p["C1"])
    qdd, tau = ctrl(q, v, t_off)
    grf, _ = wbc.paper.ground_reaction(models.stance, models.stance.createData(), q, v, qdd)
    assert abs(grf[1]) <= 1e-3
    prev = r.rows[k - 1][0]
    assert 0 < t_off - prev <= dt + 1e-12


def test_flight_is_ballistic(runs, models):
    for r in (runs("com-zmp"), runs("zmp")):
        mask = r.phase_mask("flight")
        t = r.column("t")[mask]
        vx = r.column("com_vx")[mask]
        vz = r.column("com_vz")[mask]
        # relative to the COM speed at take-off
        assert np.abs(vx - vx[0]).max() <= 1e-6 * np.hypot(vx[0], vz[0])
        # the integrated COM velocity falls at g (RK4 over held torques: 1e-5 at 1 ms)
        acc = np.diff(vz) / np.diff(t)
        keep = np.diff(t) > 1e-6
        assert np.abs(acc[keep] / -G - 1.0).max() <= 1e-5
        # COM acceleration and angular momentum about the COM, from the CSV's q, v and a
        model = models.flight
        data = model.createData()
        rows = np.flatnonzero(mask)
        L = []
        for k in rows:
            q = np.array(r.rows[k][2:8])
            v = np.array(r.rows[k][8:14])
            a = np.array(r.rows[k][14:20])
            pin.centerOfMass(model, data, q, v, a)
            assert abs(data.acom[0][2] / -G - 1.0) <= 1e-6
            assert abs(data.acom[0][0]) <= 1e-6 * G
            pin.computeCentroidalMomentum(model, data, q, v)
            L.append(data.hg.angular[1])
        L = np.array(L)
        scale = max(np.abs(L).max(), 1e-6 * models.mass)
        assert np.abs(L - L[0]).max() <= 1e-8 * scale + 1e-12


def read_csv(path):
    with open(path, newline="") as handle:
        reader = csv.reader(handle)
        header = next(reader)
        rows = list(reader)
    return header, rows


def test_csv_zmp_and_full_precision(runs, models, tmp_path):
    r = runs("zmp")
    path = write_csv(r, tmp_path / "trajectory.csv")
    header, rows = read_csv(path)
    assert header == r.columns
    col = {name: i for i, name in enumerate(header)}
    data = models.stance.createData()
    checked = 0
    for raw, orig in zip(rows, r.rows, strict=True):
        assert [
            float(x) if x not in ("push_off", "flight", "landing", "rest", "fallen") else x
            for x in raw
        ][0] == orig[0]
        if raw[1] not in ("push_off", "landing"):
            continue
        zmp = float(raw[col["zmp_x"]])
        expected = float(raw[col["q_xF"]]) - float(raw[col["tau_alpha"]]) / float(raw[col["grf_z"]])
        assert zmp == pytest.approx(expected, abs=1e-12)
        q = np.array([float(raw[col[f"q_{c}"]]) for c in ("alpha", "beta", "gamma", "delta")])
        v = np.array([float(raw[col[f"v_{c}"]]) for c in ("alpha", "beta", "gamma", "delta")])
        a = np.array([float(raw[col[f"a_{c}"]]) for c in ("alpha", "beta", "gamma", "delta")])
        m = wbc.jumper.load_models(toe_x=float(raw[col["q_xF"]]))
        assert abs(wbc.paper.zmp_from_segments(m.stance, data, q, v, a) - zmp) <= 1e-9
        checked += 1
    assert checked > 100
    # full precision: the CSV reproduces every float exactly
    for raw, orig in zip(rows[:50], r.rows[:50], strict=True):
        for x, y in zip(raw[2:], orig[2:], strict=True):
            assert float(x) == y or (math.isnan(float(x)) and math.isnan(y))


class PlanarChain:
    """An independent planar Newton-Euler engine, built from the URDF text (not Pinocchio)."""

    def __init__(self, urdf_path):
        root = ET.parse(urdf_path).getroot()
        links = {link.get("name"): link for link in root.findall("link")}
        self.bodies = []
        name = "foot"
        offset = np.zeros(2)  # joint position in the parent's frame (x, z)
        while True:
            link = links[name]
            inertial = link.find("inertial")
            com = [float(x) for x in inertial.find("origin").get("xyz").split()]
            self.bodies.append(
                dict(
                    offset=offset,
                    m=float(inertial.find("mass").get("value")),
                    c=np.array([com[0], com[2]]),
                    I=float(inertial.find("inertia").get("iyy")),
                )
            )
            child = [
                j
                for j in root.findall("joint")
                if j.find("parent").get("link") == name and j.get("type") == "revolute"
            ]
            if not child:
                break
            xyz = [float(x) for x in child[0].find("origin").get("xyz").split()]
            offset = np.array([xyz[0], xyz[2]])
            name = child[0].find("child").get("link")

    @staticmethod
    def rot(theta):
        # rotation about +y acting on (x, z): x' = cos x + sin z, z' = -sin x + cos z
        c, s = math.cos(theta), math.sin(theta)
        return np.array([[c, s], [-s, c]])

    def inverse_dynamics(self, q, v, a, toe_x, g=9.81):
        """Joint torques (about +y) and COM, by kinematics then a backward force sweep."""
        n = len(self.bodies)
        theta = np.cumsum(q)
        omega = np.cumsum(v)
        alpha = np.cumsum(a)
        # joint origins, their accelerations
        p = np.zeros((n, 2))
        pd = np.zeros((n, 2))
        pdd = np.zeros((n, 2))
        p[0] = [toe_x, 0.0]

        def perp(w, r):  # ω × r for ω about +y, r in (x, z): (w r_z, -w r_x)
            return np.array([w * r[1], -w * r[0]])

        for i in range(1, n):
            r = self.rot(theta[i - 1]) @ self.bodies[i]["offset"]
            p[i] = p[i - 1] + r
            pd[i] = pd[i - 1] + perp(omega[i - 1], r)
            pdd[i] = pdd[i - 1] + perp(alpha[i - 1], r) + perp(omega[i - 1], perp(omega[i - 1], r))
        coms, acc = [], []
        for i in range(n):
            r = self.rot(theta[i]) @ self.bodies[i]["c"]
            coms.append(p[i] + r)
            acc.append(pdd[i] + perp(alpha[i], r) + perp(omega[i], perp(omega[i], r)))
        tau = np.zeros(n)
        force = np.zeros(2)
        moment_about = 0.0
        for i in reversed(range(n)):
            b = self.bodies[i]
            f_i = b["m"] * (acc[i] + np.array([0.0, g]))
            force = force + f_i
            # moment about +y of r × f in (x, z): r_z f_x - r_x f_z
            r = coms[i] - p[i]
            moment_about += b["I"] * alpha[i] + (r[1] * f_i[0] - r[0] * f_i[1])
            tau[i] = moment_about
            if i > 0:
                d = p[i] - p[i - 1]
                moment_about += d[1] * force[0] - d[0] * force[1]
        mass = sum(b["m"] for b in self.bodies)
        com = sum(b["m"] * c for b, c in zip(self.bodies, coms, strict=True)) / mass
        return tau, com


def test_csv_pushoff_torques_match_independent_engine(runs, models, tmp_path):
    r = runs("com")
    path = write_csv(r, tmp_path / "trajectory.csv")
    header, rows = read_csv(path)
    col = {name: i for i, name in enumerate(header)}
    engine = PlanarChain(models.urdf_path)
    n = 0
    for raw in rows:
        if raw[1] != "push_off":
            continue

        def get(prefix, raw=raw):
            return np.array(
                [float(raw[col[f"{prefix}_{c}"]]) for c in ("alpha", "beta", "gamma", "delta")]
            )

        tau, com = engine.inverse_dynamics(get("q"), get("v"), get("a"), float(raw[col["q_xF"]]))
        tau_csv = get("tau")
        np.testing.assert_allclose(tau, tau_csv, atol=1e-8 * max(1.0, np.abs(tau_csv).max()))
        np.testing.assert_allclose(
            com, [float(raw[col["com_x"]]), float(raw[col["com_z"]])], atol=1e-12
        )
        n += 1
    assert n > 200


def test_jump_height_inverse(models):
    for h in (0.28, 0.42):
        r = simulate("com-zmp", "qp", "ideal", jump_height=h, t_max=1.0)
        assert r.summary["jump_height"] == pytest.approx(h, rel=0.02)


def test_summary_keys(runs, tmp_path):
    import json

    r = runs("com-zmp")
    path = write_summary(r, tmp_path / "summary.json")
    s = json.loads(path.read_text())
    for key in (
        "controller",
        "solver",
        "contact",
        "status",
        "reason",
        "takeoff_time",
        "takeoff_com_velocity",
        "apex_com_z",
        "jump_height",
        "pushoff_max_abs_com_x",
        "pushoff_max_abs_tau_alpha",
        "pushoff_max_abs_zmp_offset",
        "min_normal_force",
        "max_friction_ratio",
        "peak_joint_torque",
    ):
        assert key in s, key
    assert s["jump_height"] == pytest.approx(s["apex_com_z"] - r.summary["takeoff_com_z"])


@pytest.mark.parametrize("joint", [1, 2, 3])
def test_stance_failure_joint_range(models, joint):
    # a joint just past its URDF range ends the stance as range_exceeded (issue 27: it was
    # "fallen", past a margin of 0.05 rad), one just inside does not; the reason names the
    # joint, its angle, the time and its range
    from sim.hybrid import RANGE_TOLERANCE
    from sim.simulator import Simulator
    from sim.toe.phases import PushOff

    simulator = Simulator("com-zmp", "qp", "ideal", models=models)
    phase = PushOff(simulator._context())
    upright = [0.0, 0.0, 0.9]  # COM over the toe (x, y, z), well above the collapse height
    name = wbc.robot.JOINT_NAMES[joint - 1]
    hi = float(models.upper_limit[joint - 1])
    for delta, fails in ((-1e-6, False), (1e-6, True)):
        q = np.zeros(4)
        q[1:] = np.clip(0.0, models.lower_limit, models.upper_limit)
        q[joint] = hi + RANGE_TOLERANCE + delta
        failure = phase.failure(q, upright, np.zeros(2), 0.25)
        if fails:
            assert failure is not None and failure[1].startswith(f"{name} at ")
            assert failure[0] == "range_exceeded"
            assert "at t = 0.2500 s, outside its range" in failure[1]
        elif failure is not None:
            assert "outside its range" not in failure[1]
