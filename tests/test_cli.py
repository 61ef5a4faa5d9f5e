"""The jumper CLI: files written, help with units, user errors as one line and exit 2."""

import json
import subprocess
import sys

import pytest


def run(*args):
    return subprocess.run(
        [sys.executable, "-m", "sim.cli", *args], capture_output=True, text=True, timeout=300
    )


def test_simulate_writes_files(tmp_path):
    out = tmp_path / "run"
    proc = run("simulate", "--controller", "zmp", "--solver", "closed-form", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    for name in (
        "trajectory.csv",
        "summary.json",
        "com.png",
        "toe_torque.png",
        "joints.png",
        "ground.png",
        "stick.png",
        "animation.html",
    ):
        assert (out / name).is_file(), name
    summary = json.loads((out / "summary.json").read_text())
    assert summary["controller"] == "zmp" and summary["solver"] == "closed-form"
    assert not [p for p in out.iterdir() if p.name.startswith(".")]


def test_help_gives_units_and_defaults():
    proc = run("simulate", "--help")
    assert proc.returncode == 0
    for text in ("[s]", "[m]", "[default:", "Eq. 17", "ProxSuite"):
        assert text in proc.stdout


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--x", "mu"], "--x 'mu': not swept here (swept: dt)"),
        (["--facet", "dt", "--x", "dt"], "on two of the map's axes"),
        (["--color", "status"], "--color 'status': expected a summary column"),
    ],
)
def test_a_bad_map_layout_is_one_line_before_any_case_runs(tmp_path, args, needle):
    out = tmp_path / "sweep"
    proc = run("sweep", "--grid", "dt=1e-3,2e-3", "--out", str(out), *args)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
    assert needle in proc.stderr and not out.exists()


def test_sweep_help_lists_every_parameter_with_its_range():
    """Issue 30: it listed five parameters and "..."."""
    from sim.sweeps.spec import PARAMETERS

    proc = run("sweep", "--help")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.split("parameters (name, default, range):\n", 1)[1].splitlines()
    listed = {line.split()[0]: line for line in lines if line.strip()}
    assert list(listed) == list(PARAMETERS)
    assert "0.001  a step in [1e-5, 1e-2] s" in listed["dt"]
    assert "one of com, zmp, com-zmp" in listed["controller"]
    assert "a factor in [0.1, 10]" in listed["plant_mass_trunk"]


@pytest.mark.parametrize(
    "args, needle",
    [
        (["simulate", "--controller", "foo"], "foo"),
        (["simulate", "--solver", "lu"], "lu"),
        (["simulate", "--contact", "sticky"], "sticky"),
        (["simulate", "--dt", "-1"], "-1"),
        (["simulate", "--jump-height", "5"], "5"),
        (["simulate", "--dt", "abc"], "abc"),
    ],
)
def test_user_errors(args, needle, tmp_path):
    proc = run(*args, "--out", str(tmp_path / "x"))
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], proc.stderr


def test_unwritable_out_fails_before_simulation(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    proc = run("simulate", "--out", str(blocker))
    assert proc.returncode == 2
    assert "not a folder" in proc.stderr


@pytest.mark.parametrize(
    "args, needle",
    [
        (["simulate", "--dt", "-1e-3"], "dt = -0.001: expected a step in [1e-5, 1e-2] s"),
        (["simulate", "--dt", "-inf"], "dt = -inf: expected a step"),
        (["simulate", "--mu", "-2E-1", "--contact", "physical"], "mu = -0.2: expected"),
        (["simulate", "--jump-height", "-.5"], "jump_height = -0.5: expected"),
        (["sweep", "--grid", "mu=0.5", "--seed", "-1e3"], "invalid seed '-1e3'"),
        (["view", "--port", "-1e3"], "invalid port '-1e3'"),
        (["simulate", "--dt"], "argument --dt: expected one argument"),  # no value: as before
    ],
    ids=["dt", "dt-inf", "mu", "height", "seed", "port", "no-value"],
)
def test_a_negative_number_is_a_value_for_the_range_check(args, needle, tmp_path, capsys):
    """``--dt -1e-3`` was answered "expected one argument": argparse took a negative number in
    scientific notation for an option. Now it is the option's value and its check speaks."""
    from sim.cli import main

    out = tmp_path / "never"
    try:
        code = main([*args[:1], "--out", str(out), *args[1:]] if args[0] != "view" else args)
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and needle in err, err
    assert not out.exists()
