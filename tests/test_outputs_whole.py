"""Outputs moved in whole: a rerun never mixes with an earlier run, a user's file is never
overwritten (issue 16, item 4)."""

import json
import os

import pytest

from sim.cli import main
from sim.outputs import MANIFEST

FAST = ["--t-max", "0.3"]


def run(out, *extra):
    return main(["simulate", *FAST, "--out", str(out), *extra])


def listing(out):
    return sorted(p.name for p in out.iterdir())


def test_a_rerun_without_the_animation_leaves_no_old_animation(tmp_path):
    out = tmp_path / "run"
    assert run(out) == 0
    assert "animation.html" in listing(out)
    first = json.loads((out / MANIFEST).read_text())["files"]
    assert sorted(first) == sorted(n for n in listing(out) if not n.startswith("."))
    assert run(out, "--no-animation") == 0
    assert "animation.html" not in listing(out)
    assert sorted(json.loads((out / MANIFEST).read_text())["files"]) == sorted(
        n for n in listing(out) if not n.startswith(".")
    )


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


def test_a_folder_written_before_the_manifest_is_rerun_into(tmp_path):
    """An earlier jumper's folder (no manifest): its files are recognized by their contents and
    replaced; its animation goes with a --no-animation rerun; a user's file beside them stays."""
    out = tmp_path / "run"
    assert run(out) == 0
    os.unlink(out / MANIFEST)
    (out / "notes.txt").write_text("mine")
    assert run(out, "--no-animation") == 0
    names = listing(out)
    assert "animation.html" not in names and "notes.txt" in names
    assert (out / "notes.txt").read_text() == "mine"
