"""Issue 31, items 9 and 10: which URDF is read, and that an edited one is read again."""

import os
import re
import subprocess
import sys

import pytest

import wbc
from wbc.robot import default_urdf_path


@pytest.mark.parametrize("kind", ["missing", "folder"])
def test_a_jumper_urdf_that_names_no_file_is_an_error_not_the_bundled_robot(
    tmp_path, monkeypatch, kind
):
    bad = tmp_path / "nowhere.urdf"
    if kind == "folder":
        bad.mkdir()
    monkeypatch.setenv("JUMPER_URDF", str(bad))
    with pytest.raises(wbc.UrdfError, match="JUMPER_URDF") as info:
        wbc.jumper.load_models()
    assert str(bad) in str(info.value)
    proc = subprocess.run(
        [sys.executable, "-m", "sim.cli", "simulate", "--out", str(tmp_path / "run")],
        capture_output=True,
        text=True,
        env={**os.environ, "JUMPER_URDF": str(bad)},
    )
    assert proc.returncode == 2, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and "JUMPER_URDF" in proc.stderr
    assert not (tmp_path / "run").exists()


def test_a_jumper_urdf_that_names_a_file_is_used(tmp_path, monkeypatch):
    copy = tmp_path / "mine.urdf"
    copy.write_text(default_urdf_path().read_text())
    monkeypatch.setenv("JUMPER_URDF", str(copy))
    assert wbc.jumper.load_models().urdf_path == copy.resolve()


def test_an_edited_urdf_is_read_again(tmp_path):
    urdf = tmp_path / "jumper.urdf"
    text = default_urdf_path().read_text()
    urdf.write_text(text)
    before = wbc.jumper.load_models(urdf).mass
    # the trunk 10 kg heavier, in the file the models were read from
    match = re.search(r'(<link name="trunk">.*?<mass value=")([0-9.eE+-]+)', text, re.S)
    assert match
    heavier = float(match.group(2)) + 10.0
    urdf.write_text(text[: match.start(2)] + repr(heavier) + text[match.end(2) :])
    after = wbc.jumper.load_models(urdf).mass
    assert after == pytest.approx(before + 10.0, abs=1e-9)
    assert wbc.jumper.load_models(urdf).mass == after  # and cached again


def test_the_summary_records_the_urdfs_path_and_sha256(tmp_path, monkeypatch):
    """Issue 31, item 9: summary.json says which URDF was used, by its path and its bytes."""
    import hashlib
    import json

    from sim.cli import main

    urdf = tmp_path / "mine.urdf"
    text = default_urdf_path().read_text()
    urdf.write_text(text + "<!-- my copy -->\n")  # other bytes than the bundled robot's
    digest = hashlib.sha256(urdf.read_bytes()).hexdigest()
    runs = []
    for source, args in (("--urdf", ["--urdf", str(urdf)]), ("JUMPER_URDF", [])):
        if source == "JUMPER_URDF":
            monkeypatch.setenv("JUMPER_URDF", str(urdf))
        out = tmp_path / source
        assert main(["simulate", "--t-max", "0.3", "--no-animation", "--out", str(out), *args]) == 0
        runs.append(json.loads((out / "summary.json").read_text()))
    monkeypatch.delenv("JUMPER_URDF")
    bundled = sim_summary()
    for summary in runs:
        assert summary["urdf"] == str(urdf.resolve())
        assert summary["urdf_sha256"] == digest
    assert bundled["urdf"] == str(default_urdf_path().resolve())
    assert bundled["urdf_sha256"] == hashlib.sha256(default_urdf_path().read_bytes()).hexdigest()
    assert bundled["urdf_sha256"] != digest


def sim_summary():
    import sim

    return sim.simulate(t_max=0.1).summary


RACE = """
import os, threading, time
import pinocchio as pin
import wbc.robot as robot

real = pin.buildModelFromXML


def slow(*args, **kwargs):  # the two loads overlap: the second starts while the first parses
    time.sleep(0.3)
    return real(*args, **kwargs)


pin.buildModelFromXML = slow
loaded = {}
threads = [
    threading.Thread(target=lambda x=x: loaded.update({x: robot.load_models(toe_x=x).toe_x}))
    for x in (0.1, 0.2)
]
threads[0].start()
time.sleep(0.1)
threads[1].start()
for thread in threads:
    thread.join()
os.write(2, b"stderr is still the process's\\n")
print(sorted(loaded.values()))
"""


def test_two_threads_loading_models_keep_the_process_stderr():
    """Issue 31, item 11: the capture of fd 2 while urdfdom parses is one thread's at a time.

    Two overlapping captures each saved the other's temporary file as the stderr to restore:
    after them, what the process wrote to fd 2 went into a deleted file.
    """
    proc = subprocess.run([sys.executable, "-c", RACE], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[0.1, 0.2]"
    assert "stderr is still the process's" in proc.stderr
