"""Outputs moved in whole: a rerun never mixes with an earlier run, a user's file is never
overwritten (issue 16, item 4)."""

import pytest

from sim.cli import main

FAST = ["--t-max", "0.3"]


def run(out, *extra):
    return main(["simulate", *FAST, "--out", str(out), *extra])


def listing(out):
    return sorted(p.name for p in out.iterdir())


def test_a_rerun_without_the_animation_leaves_no_old_animation(tmp_path):
    out = tmp_path / "run"
    assert run(out) == 0
    assert "animation.html" in listing(out)
    (out / "notes.txt").write_text("mine")  # the user's own file beside them stays
    assert run(out, "--no-animation") == 0
    assert listing(out) == [
        "com.png",
        "ground.png",
        "joints.png",
        "notes.txt",
        "stick.png",
        "summary.json",
        "toe_torque.png",
        "trajectory.csv",
    ]
    assert (out / "notes.txt").read_text() == "mine"


@pytest.mark.parametrize("kind", ["folder", "users_file"])
def test_something_in_the_way_stops_the_run_and_nothing_is_moved(tmp_path, capsys, kind):
    """A folder named summary.json, or the user's own trajectory.csv: one line, exit 2, the
    folder as it was (no new file, the user's file unchanged)."""
    out = tmp_path / "run"
    out.mkdir()
    if kind == "folder":
        (out / "summary.json").mkdir()
        (out / "summary.json" / "inside").write_text("x")
    else:
        (out / "trajectory.csv").write_text("my,own,data\n1,2,3\n")
    (out / "notes.txt").write_text("mine")
    before = {p.name: (p.is_dir() or p.read_bytes()) for p in out.iterdir()}
    capsys.readouterr()
    assert run(out) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert ("is a folder" if kind == "folder" else "was not written by jumper") in err
    after = {p.name: (p.is_dir() or p.read_bytes()) for p in out.iterdir()}
    assert after == before


def test_a_case_file_that_is_not_jumpers_is_not_taken_for_an_earlier_run(tmp_path, capsys):
    """A jumper summary.json beside the user's own trajectory.csv: the CSV is in the way."""
    out = tmp_path / "run"
    assert run(out, "--no-animation") == 0
    (out / "trajectory.csv").write_text("t,x\n0,1\n")
    capsys.readouterr()
    assert run(out, "--no-animation") == 2
    assert "trajectory.csv: was not written by jumper" in capsys.readouterr().err
    assert (out / "trajectory.csv").read_text() == "t,x\n0,1\n"
