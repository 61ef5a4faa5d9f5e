"""Your own push-off controller in the simulator: a factory, a TaskStack, through the CLI too."""

import json
import textwrap

import numpy as np
import pytest

import sim
import wbc
from sim.cli import main

MY_STACK = textwrap.dedent(
    '''
    """A push-off controller of my own: the paper's COM and ZMP tasks, my hip-knee coupling."""

    import numpy as np

    import sim
    import wbc


    class HipKnee(wbc.Task):
        """0.7 γ̈ + δ̈ = 0 (neither Eq. 9 nor Eq. 15): the hip follows the knee."""

        def __init__(self, ratio=0.7):
            self.name, self.dim, self.constant_matrix, self.constant = "hip_knee", 1, True, True
            self.A = np.array([[0.0, 0.0, ratio, 1.0]])

        def rows(self, state):
            return wbc.TaskRows(self.A, np.zeros(1))


    hip_knee = sim.TaskStack(
        lambda m: [
            wbc.ComTask("x", 0.0, position=m.toe_x),
            wbc.ComTask("z", 0.0),
            wbc.ZmpTask(point=m.toe_x),
            wbc.TaskEntry(HipKnee(), hard=False),
        ],
        name="com-zmp-hip-knee",
    )
    '''
)


@pytest.fixture
def my_stack(tmp_path, monkeypatch):
    (tmp_path / "my_stack.py").write_text(MY_STACK)
    monkeypatch.syspath_prepend(str(tmp_path))
    import importlib

    import my_stack

    return importlib.reload(my_stack)


@pytest.mark.parametrize("contact", ["ideal", "physical"])
def test_the_paper_stack_as_a_task_stack_is_the_paper_run(contact):
    """The seam adds nothing: Eq. 17's tasks given as a TaskStack give the built-in run, bit for
    bit."""
    C1 = sim.JumpParameters().C1
    paper = sim.TaskStack(
        lambda m: [
            wbc.ComTask("x", 0.0, position=m.toe_x, velocity=0.0),
            wbc.ComTask("z", 0.0),
            wbc.ZmpTask(point=m.toe_x),
        ],
        [wbc.CouplingTask.eq15(C1)],
        name="mine",
    )
    mine = sim.simulate(paper, contact=contact)
    theirs = sim.simulate("com-zmp", "qp", contact)
    assert mine.rows == theirs.rows
    assert mine.summary["controller"] == "mine" and mine.summary["status"] == "landed"


@pytest.mark.parametrize("contact", ["ideal", "physical"])
def test_a_user_written_stack_lands(my_stack, contact):
    result = sim.simulate(my_stack.hip_knee, contact=contact)
    s = result.summary
    assert s["controller"] == "com-zmp-hip-knee"
    assert s["status"] == "landed", s["reason"]
    push = result.phase_mask("push_off")
    a = {j: result.column(f"a_{j}")[push] for j in ("beta", "gamma", "delta")}
    # its own task is met: one soft row in the one direction the three hard rows leave free
    np.testing.assert_allclose(a["delta"], -0.7 * a["gamma"], rtol=1e-6, atol=1e-6)
    assert not np.allclose(a["gamma"], sim.JumpParameters().C1 * a["beta"])  # not Eq. 15's
    assert s["pushoff_max_abs_com_x"] < 1e-4 and s["pushoff_max_abs_zmp_offset"] < 1e-9


def test_a_user_written_stack_through_the_cli_entry_point(my_stack, tmp_path, capsys):
    out = tmp_path / "run"
    code = main(
        ["simulate", "--controller-from", "my_stack:hip_knee", "--contact", "physical"]
        + ["--out", str(out), "--no-animation"]
    )
    assert code == 0, capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["controller"] == "com-zmp-hip-knee" and summary["status"] == "landed"


def test_the_zmp_held_ahead_of_the_toe():
    """A ZMP target 2 cm ahead of the toe (ideal contact: the ground gives the toe moment)."""
    p = sim.JumpParameters()
    ahead = sim.TaskStack(
        lambda m: [wbc.ComTask("z", 0.0), wbc.ZmpTask(point=m.toe_x + 0.02)],
        [wbc.CouplingTask.eq9(p.c1, p.c2)],
        name="zmp-ahead",
    )
    result = sim.simulate(ahead, contact="ideal", t_max=0.3)
    push = result.phase_mask("push_off")
    zmp = result.column("zmp_x")[push] - result.column("q_xF")[push]
    np.testing.assert_allclose(zmp, 0.02, atol=1e-9)
    # the toe torque the ground gives is the normal force times that arm: τ_α = -0.02 f_z
    fz, tau = result.column("grf_z")[push], result.column("tau_alpha")[push]
    np.testing.assert_allclose(tau, -0.02 * fz, rtol=1e-7, atol=1e-6)


def test_bad_controllers_are_named():
    def wrong_shape(models, profile, params):
        return lambda q, v, t: (np.zeros(3), np.zeros(4))

    def not_finite(models, profile, params):
        return lambda q, v, t: (np.zeros(4), np.full(4, np.nan))

    def no_control(models, profile, params):
        return 42

    with pytest.raises(sim.InvalidParameter, match="controller wrong_shape"):
        sim.simulate(wrong_shape)
    with pytest.raises(sim.InvalidParameter, match="finite accelerations and torques"):
        sim.simulate(not_finite)
    with pytest.raises(sim.InvalidParameter, match="a factory returning a callable"):
        sim.simulate(no_control)
    with pytest.raises(sim.InvalidParameter, match="finite accelerations and torques"):
        sim.simulate(not_finite, limits=True)  # its push-off, the limits' flight and landing

    def raises(models, profile, params):
        def control(q, v, t):
            if t > 0.01:
                raise RuntimeError("boom")
            return np.zeros(4), np.zeros(4)

        return control

    def factory_raises(models, profile, params):
        raise KeyError("gains")

    at_t = r"controller raises at t = 0\.01\d\d s = .RuntimeError: boom"
    with pytest.raises(sim.InvalidParameter, match=at_t):
        sim.simulate(raises)
    with pytest.raises(sim.InvalidParameter, match="controller factory_raises.*KeyError"):
        sim.simulate(factory_raises)


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--controller-from", "no_such_module:f"], "No module named 'no_such_module'"),
        (["--controller-from", "json"], "MODULE:FACTORY"),
        (["--controller-from", "json:nothing"], "no callable 'nothing'"),
        (["--controller-from", "math:sqrt"], "TypeError"),  # not a factory: it raises
        (["--controller-from", "json:loads", "--controller", "com"], "replaces --controller"),
        (["--crouch", "1,2"], "three angles"),
        (["--crouch", "0.5,-2.0,9"], "joint ranges"),
    ],
)
def test_cli_controller_errors(args, needle, tmp_path, capsys):
    out = tmp_path / "x"
    try:
        code = main(["simulate", *args, "--out", str(out), "--no-animation"])
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2 and needle in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists()


def test_cli_crouch_and_couplings_reach_the_run(tmp_path):
    out = tmp_path / "run"
    code = main(
        ["simulate", "--controller", "com", "--crouch", "0.45,-1.9,1.3", "--c1", "-1.0"]
        + ["--c2", "0.8", "--C1", "-1.1", "--out", str(out), "--no-animation", "--t-max", "0.2"]
    )
    assert code == 0
    p = json.loads((out / "summary.json").read_text())["parameters"]
    assert p["crouch"] == [0.45, -1.9, 1.3] and (p["c1"], p["c2"], p["C1"]) == (-1.0, 0.8, -1.1)
    alone = sim.simulate("com", crouch=(0.45, -1.9, 1.3), c1=-1.0, c2=0.8, C1=-1.1, t_max=0.2)
    assert json.loads((out / "summary.json").read_text())["steps"] == alone.summary["steps"]
