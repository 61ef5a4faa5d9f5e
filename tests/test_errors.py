"""Bad input gets a clear error that names the value; failures leave no partial output."""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import sim
import wbc
from sim.outputs import write_case
from sim.simulator import JumpParameters

Q = np.array([0.45, 0.5, -2.0, 1.4])


def _models():
    return wbc.jumper.load_models()


def _bad_urdf(tmp_path, text):
    path = tmp_path / "robot.urdf"
    path.write_text(text)
    return path


# (id, callable raising, expected exception type, text the message must contain)
API_CASES = [
    (
        "urdf-missing",
        lambda tmp: wbc.jumper.load_models(tmp / "none.urdf"),
        wbc.UrdfError,
        "none.urdf",
    ),
    (
        "urdf-malformed",
        lambda tmp: wbc.jumper.load_models(_bad_urdf(tmp, "<robot")),
        wbc.UrdfError,
        "malformed",
    ),
    (
        "urdf-no-knee",
        lambda tmp: wbc.jumper.load_models(
            _bad_urdf(
                tmp,
                (wbc.jumper.default_urdf_path().read_text().replace('name="knee"', 'name="knie"')),
            )
        ),
        wbc.UrdfError,
        "knee",
    ),
    (
        "urdf-axis",
        lambda tmp: wbc.jumper.load_models(
            _bad_urdf(
                tmp,
                wbc.jumper.default_urdf_path()
                .read_text()
                .replace('<axis xyz="0 1 0"/>', '<axis xyz="1 0 0"/>', 1),
            )
        ),
        wbc.UrdfError,
        "1 0 0",
    ),
    (
        "state-shape",
        lambda tmp: wbc.RobotState(_models().stance).update(np.zeros(3), np.zeros(4)),
        wbc.InvalidInput,
        "(3,)",
    ),
    (
        "state-nan",
        lambda tmp: wbc.RobotState(_models().stance).update(
            np.array([0.4, math.nan, -2, 1.4]), np.zeros(4)
        ),
        wbc.InvalidInput,
        "nan",
    ),
    (
        "velocity-inf",
        lambda tmp: wbc.QPController(_models().stance, [wbc.ComTask("z")]).solve(
            Q, np.array([0, math.inf, 0, 0])
        ),
        wbc.InvalidInput,
        "inf",
    ),
    ("com-axis", lambda tmp: wbc.ComTask("w"), wbc.InvalidInput, "'w'"),
    ("com-gain", lambda tmp: wbc.ComTask("x", kp=-3.0), wbc.InvalidInput, "-3.0"),
    (
        "com-reference-nan",
        lambda tmp: wbc.ComTask("z").set_reference(math.nan),
        wbc.InvalidInput,
        "nan",
    ),
    ("zmp-point-inf", lambda tmp: wbc.ZmpTask(point=math.inf), wbc.InvalidInput, "inf"),
    (
        "weight",
        lambda tmp: wbc.TaskEntry(wbc.ComTask("x"), hard=False, weight=0.0),
        wbc.InvalidInput,
        "0.0",
    ),
    (
        "posture-joint",
        lambda tmp: wbc.QPController(_models().stance, [wbc.PostureTask({"elbow": 0.0})]).solve(
            Q, np.zeros(4)
        ),
        wbc.UnknownJoint,
        "elbow",
    ),
    ("coupling-ratio", lambda tmp: wbc.CouplingTask.eq15(math.nan), wbc.InvalidInput, "nan"),
    (
        "closed-form-singular",
        lambda tmp: wbc.paper.com_zmp_control(
            wbc.RobotState(_models().stance).update(
                np.array([1.0645807807438517, -1.0645807807438517, 0.0, 0.0]), np.zeros(4)
            ),
            -1.2,
            0.0,
            5.0,
            0.0,
        ),
        wbc.SingularTaskMatrix,
        "condition number",
    ),
    ("dt", lambda tmp: JumpParameters(dt=-1e-3), sim.InvalidParameter, "-0.001"),
    ("mu", lambda tmp: JumpParameters(mu=0.0), sim.InvalidParameter, "mu = 0.0"),
    ("jump-height", lambda tmp: JumpParameters(jump_height=3.0), sim.InvalidParameter, "3.0"),
    (
        "jump-height-profile",
        lambda tmp: JumpParameters(jump_height=0.9),
        sim.InvalidParameter,
        "at most 0.474 m",  # the limit 0.47497, shown rounded down
    ),
    ("controller", lambda tmp: sim.simulate("balance"), sim.UnknownChoice, "com-zmp"),
    ("solver", lambda tmp: sim.simulate("com", "lu"), sim.UnknownChoice, "closed-form"),
    ("contact", lambda tmp: sim.simulate("com", "qp", "sticky"), sim.UnknownChoice, "physical"),
    (
        "parameter-name",
        lambda tmp: sim.simulate(jump_hieght=0.3),
        sim.InvalidParameter,
        "jump_hieght",
    ),
    ("gain-range", lambda tmp: JumpParameters(flight_kd=math.inf), sim.InvalidParameter, "inf"),
    (
        "out-is-file",
        lambda tmp: sim.outputs.prepare_out_dir(_bad_urdf(tmp, "x")),
        sim.OutputError,
        "not a folder",
    ),
]


@pytest.mark.parametrize("case", API_CASES, ids=[c[0] for c in API_CASES])
def test_api_bad_input(case, tmp_path):
    _, call, kind, needle = case
    with pytest.raises(kind) as info:
        call(tmp_path)
    assert needle in str(info.value), str(info.value)
    root = wbc.WbcError if issubclass(kind, wbc.WbcError) else sim.SimError
    assert isinstance(info.value, root)


def test_unreachable_jump_names_the_largest_reachable():
    with pytest.raises(sim.UnreachableJump) as info:
        sim.simulate(jump_height=0.45, pushoff_duration=0.24, enforce_effort_limits=True, t_max=0.4)
    err = info.value
    assert err.joint == "knee" and err.torque > err.limit
    assert err.largest_reachable is not None and 0.3 < err.largest_reachable < 0.45
    assert f"{err.largest_reachable:.3f} m" in str(err)
    # the height it names is reachable within the limits
    ok = sim.simulate(
        jump_height=err.largest_reachable,
        pushoff_duration=0.24,
        enforce_effort_limits=True,
        t_max=0.4,
    )
    assert ok.summary["pushoff_peak_joint_torque"]["knee"] <= err.limit


CLI_CASES = [
    (["simulate", "--controller", "balance"], "balance"),
    (["simulate", "--solver", "lu"], "lu"),
    (["simulate", "--contact", "sticky"], "sticky"),
    (["simulate", "--dt", "0"], "dt = 0.0"),
    (["simulate", "--dt", "fast"], "fast"),
    (["simulate", "--mu", "-1"], "mu = -1.0"),
    (["simulate", "--mu", "0.5"], "--mu is the toe's friction in physical contact"),
    (["simulate", "--jump-height", "0.9"], "0.9"),
    (["simulate", "--pushoff-duration", "9"], "9"),
    (["simulate", "--t-max", "nan"], "nan"),
    (["simulate", "--urdf", "/nonexistent/robot.urdf"], "/nonexistent/robot.urdf"),
    (["frobnicate"], "frobnicate"),
]


@pytest.mark.parametrize("args, needle", CLI_CASES, ids=[" ".join(c[0]) for c in CLI_CASES])
def test_cli_bad_input(args, needle, tmp_path):
    out = tmp_path / "out"
    proc = subprocess.run(
        [sys.executable, "-m", "sim.cli", *args, "--out", str(out)]
        if args[0] == "simulate"
        else [sys.executable, "-m", "sim.cli", *args],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], proc.stderr
    assert not out.exists() or not any(out.iterdir())


def test_cli_lists_valid_choices():
    proc = subprocess.run(
        [sys.executable, "-m", "sim.cli", "simulate", "--controller", "x"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    for choice in ("com", "zmp", "com-zmp"):
        assert choice in proc.stderr


def test_failing_write_leaves_no_files(tmp_path, monkeypatch):
    result = sim.simulate("zmp", "qp", "physical")  # a short run (it slips)
    from sim.viz import plots

    def broken(_):
        raise RuntimeError("disk full")

    monkeypatch.setattr(plots, "stick_figure", broken)
    out = tmp_path / "case"
    with pytest.raises(RuntimeError):
        write_case(result, out, animation=False)
    assert list(out.iterdir()) == []
    monkeypatch.undo()
    write_case(result, out, animation=False)  # and a healthy run writes every file
    assert sorted(p.name for p in out.iterdir()) == [
        "com.png",
        "ground.png",
        "joints.png",
        "stick.png",
        "summary.json",
        "toe_torque.png",
        "trajectory.csv",
    ]


def test_interrupted_compare_leaves_only_whole_files(tmp_path):
    out = tmp_path / "results"
    proc = subprocess.Popen(
        [sys.executable, "-m", "sim.cli", "compare", "--out", str(out), "--no-animation"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    # interrupt once the first case is written, while later ones run or are being written
    deadline = time.time() + 60
    while time.time() < deadline and not (out / "com-ideal" / "summary.json").exists():
        time.sleep(0.05)
    time.sleep(0.3)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    for root, dirs, files in os.walk(out):
        assert not [d for d in dirs if d.startswith(".")], dirs
        for name in files:
            assert not name.startswith("."), name
            path = os.path.join(root, name)
            if name == "summary.json":
                json.loads(open(path).read())
            if name == "trajectory.csv":
                lines = open(path).read().splitlines()
                assert lines[0].startswith("t,phase") and len(lines) > 10
                assert len(lines[-1].split(",")) == len(lines[0].split(","))
    case_dirs = [d for d in out.iterdir() if d.is_dir()]
    for d in case_dirs:
        names = {p.name for p in d.iterdir()}
        assert names in (
            set(),
            {"trajectory.csv", "summary.json", "com.png", "toe_torque.png", "stick.png"}
            | {"joints.png", "ground.png"},
        ), names


MODELS = wbc.jumper.load_models()
ANGLES = st.tuples(
    st.floats(-0.5, 1.6), st.floats(-1.2, 0.8), st.floats(-2.6, 0.3), st.floats(-0.8, 2.3)
)
SPEEDS = st.tuples(*[st.floats(-20, 20)] * 4)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(q=ANGLES, v=SPEEDS, zdd=st.floats(-30, 30), C1=st.floats(-5, 5))
def test_property_qp_never_nan(q, v, zdd, C1):
    q, v = np.array(q), np.array(v)
    qp = wbc.QPController(
        MODELS.stance,
        [wbc.ComTask("x"), wbc.ComTask("z", zdd), wbc.ZmpTask(0.0)],
        [wbc.CouplingTask.eq15(C1)],
    )
    try:
        res = qp.solve(q, v)
    except wbc.QPError as exc:  # reported clearly, with residuals, never a silent NaN
        assert all(math.isfinite(r) or math.isnan(r) for r in exc.residuals.values())
        return
    assert np.all(np.isfinite(res.qdd)) and np.all(np.isfinite(res.tau))
    assert res.status in ("solved", "least_squares")


@settings(max_examples=200, deadline=None)
@given(
    q=ANGLES, v=SPEEDS, zdd=st.floats(-30, 30), c=st.floats(-5, 5), eq=st.sampled_from([11, 14, 17])
)
def test_property_closed_form_raises_or_satisfies(q, v, zdd, c, eq):
    state = wbc.RobotState(MODELS.stance).update(np.array(q), np.array(v))
    try:
        if eq == 11:
            res = wbc.paper.com_control(state, c, 0.7, 0.0, zdd)
        elif eq == 14:
            res = wbc.paper.zmp_control(state, c, 0.7, zdd, 0.0)
        else:
            res = wbc.paper.com_zmp_control(state, c, 0.0, zdd, 0.0)
    except wbc.SingularTaskMatrix as exc:
        assert exc.condition_number > wbc.paper.CONDITION_THRESHOLD or not math.isfinite(
            exc.condition_number
        )
        return
    a = res.qdd
    assert np.all(np.isfinite(a))
    scale = max(1.0, np.abs(a).max()) * res.condition_number
    z = state.com_jacobian[2] @ a + state.com_drift[2]
    assert abs(z - zdd) <= 1e-12 * scale * max(1.0, abs(zdd)) + 1e-9 * scale
    if eq in (11, 17):
        assert abs(state.com_jacobian[0] @ a + state.com_drift[0]) <= 1e-9 * scale
    if eq in (14, 17):
        assert abs(wbc.ZmpTask(0.0).residual(state, a)[0]) <= 1e-9 * scale


def test_output_files_get_the_usual_mode(tmp_path):
    from sim.outputs import write_text

    path = write_text("x", tmp_path / "a.txt")
    mask = os.umask(0)
    os.umask(mask)
    assert (path.stat().st_mode & 0o777) == (0o666 & ~mask)


def _one_error_line(proc) -> str:
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    return lines[0]


@pytest.mark.parametrize("command", ["simulate", "compare"])
def test_cli_empty_out_is_refused(command, tmp_path):
    """``--out ''`` is not the current folder: one line, nothing written there."""
    proc = subprocess.run(
        [sys.executable, "-m", "sim.cli", command, "--out", ""],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
    )
    assert "empty" in _one_error_line(proc)
    assert not any(tmp_path.iterdir())


def test_bench_json_where_no_file_can_be_made_fails_before_the_run():
    """``bench --json /proc/x.json``: refused before the benchmark runs, not after."""
    proc = subprocess.run(
        [sys.executable, "-m", "sim.cli", "bench", "--quick", "--json", "/proc/x.json"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert "/proc" in _one_error_line(proc)
    assert "control step" not in proc.stdout  # the benchmark's first line: it never started


def test_unreachable_height_message_never_contradicts_itself():
    """The largest height is shown rounded down: "h: expected at most b" always has h > b."""
    import re

    from sim.profiles import max_jump_height

    limit = max_jump_height(0.28, 0.38)
    asked = math.ceil(limit * 1e3) / 1e3  # just above the limit at 3 decimals
    assert asked > limit
    with pytest.raises(wbc.InvalidInput) as err:
        sim.JumpParameters(jump_height=asked, pushoff_duration=0.28)
    bound = float(re.search(r"at most ([0-9.]+) m", str(err.value)).group(1))
    assert bound <= limit < asked and bound < asked


def test_a_valid_urdf_loads_under_the_c_locale(tmp_path):
    """``LC_ALL=C`` (ASCII as the preferred encoding) and a URDF with non-ASCII text: it runs."""
    source = (Path(__file__).resolve().parents[1] / "urdf" / "jumper.urdf").read_text("utf-8")
    urdf = tmp_path / "jümper.urdf"
    urdf.write_text(source.replace("<robot ", "<!-- Müller, Dempster -->\n<robot ", 1), "utf-8")
    proc = subprocess.run(
        [sys.executable, "-m", "sim.cli", "simulate", "--urdf", str(urdf)]
        + ["--out", str(tmp_path / "out"), "--no-animation"],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "LC_ALL": "C", "LANG": "C"},
    )
    assert proc.returncode == 0, proc.stderr


def _view_csv(path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "sim.cli", "view", "--csv", str(path)],
        capture_output=True,
        text=True,
        timeout=120,  # a FIFO without a writer used to block here forever
    )


def test_view_csv_refuses_devices_fifos_and_huge_spans(tmp_path):
    """``view --csv``: /dev/zero and a FIFO refused before they are read, a 1e9 s span before the
    frames are allocated; each one line, exit 2 (issue 16, items 6 and 7)."""
    fifo = tmp_path / "fifo.csv"
    os.mkfifo(fifo)
    assert "not a regular file" in _one_error_line(_view_csv("/dev/zero"))
    assert "not a regular file" in _one_error_line(_view_csv(fifo))
    result = sim.simulate("com-zmp", "closed-form", "ideal")
    good = tmp_path / "run" / "trajectory.csv"
    good.parent.mkdir()
    from sim.outputs import write_csv

    write_csv(result, good)
    lines = good.read_text().splitlines()
    last = lines[-1].split(",")
    last[0] = "1e9"
    (tmp_path / "far.csv").write_text("\n".join([*lines[:-1], ",".join(last)]) + "\n")
    assert "spans 1e+09 s" in _one_error_line(_view_csv(tmp_path / "far.csv"))
    assert len(sim.load_trajectory(good).rows) == len(result.rows)  # a real one still loads


def test_trajectory_size_bound(tmp_path, monkeypatch):
    """A file above the size bound is refused with its size, before it is parsed."""
    from sim import trajectory
    from sim.exceptions import TrajectoryFileError

    path = tmp_path / "big.csv"
    path.write_text("t,phase\n" + "0.0,push_off\n" * 1000)
    monkeypatch.setattr(trajectory, "MAX_TRAJECTORY_BYTES", 1000)
    with pytest.raises(TrajectoryFileError, match="at most"):
        trajectory.load_trajectory(path)
