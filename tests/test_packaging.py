"""The URDF is found from a checkout, an editable install and a regular (wheel) install."""

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import wbc
from wbc import robot

ROOT = Path(__file__).resolve().parent.parent


def test_default_urdf_is_the_repository_file():
    assert wbc.default_urdf_path() == ROOT / "urdf" / "jumper.urdf"


def test_wheel_ships_the_urdf_where_the_loader_looks(tmp_path, monkeypatch):
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "-q",
            "-w",
            str(tmp_path),
            str(ROOT),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        # the wheel's data files are under test, not the optional extension (a ~1.5 min build)
        env={**os.environ, "JUMPER_BUILD_EXT": "0"},
    )
    assert proc.returncode == 0, proc.stderr
    wheel = next(tmp_path.glob("jumper-*.whl"))
    names = zipfile.ZipFile(wheel).namelist()
    data = [n for n in names if n.endswith("share/jumper/urdf/jumper.urdf")]
    assert data, names
    # a regular install puts the data file under <prefix>/share/jumper/urdf: the loader finds it
    prefix = tmp_path / "prefix"
    target = prefix / "share" / "jumper" / "urdf"
    target.mkdir(parents=True)
    with zipfile.ZipFile(wheel) as zf:
        (target / "jumper.urdf").write_bytes(zf.read(data[0]))
    monkeypatch.setattr(robot, "__file__", str(tmp_path / "site-packages" / "wbc" / "robot.py"))
    monkeypatch.setattr(sys, "prefix", str(prefix))
    monkeypatch.delenv("JUMPER_URDF", raising=False)
    assert robot.default_urdf_path() == target / "jumper.urdf"
