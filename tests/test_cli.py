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
