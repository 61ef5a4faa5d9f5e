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


def test_a_regular_install_from_the_wheel_imports_everything_and_jumps(tmp_path):
    """``pip install`` of the wheel (not editable) into a fresh venv, then a jump from it.

    The fresh venv sees the test venv's dependencies through a path file, but not jumper's
    editable install (a path file's own path files are not read): ``wbc`` and ``sim`` come
    from the wheel, and every package of the source tree is in it.
    """
    wheel_dir = tmp_path / "wheel"
    env = {**os.environ, "JUMPER_BUILD_EXT": "0"}  # the Python files under test, not the build
    env.pop("JUMPER_URDF", None)
    build = [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q"]
    proc = subprocess.run(
        [*build, "-w", str(wheel_dir), str(ROOT)], capture_output=True, text=True, env=env
    )
    assert proc.returncode == 0, proc.stderr
    wheel = next(wheel_dir.glob("jumper-*.whl"))
    shipped = {n.rsplit("/", 1)[0] for n in zipfile.ZipFile(wheel).namelist() if n.endswith(".py")}
    source = {
        str(p.parent.relative_to(ROOT))
        for top in ("wbc", "sim")
        for p in (ROOT / top).rglob("__init__.py")
    }
    assert source <= shipped, sorted(source - shipped)
    venv = tmp_path / "fresh"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, env=env)
    py = venv / "bin" / "python"
    site = subprocess.run(
        [str(py), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    deps = subprocess.run(
        [sys.executable, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    # the dependencies' path files too (cmeel's puts Pinocchio on the path), but the editable
    # install's
    lines = [deps]
    for pth in sorted(Path(deps).glob("*.pth")):
        if not pth.name.startswith("__editable__"):
            lines += [ln for ln in pth.read_text().splitlines() if ln.startswith("import ")]
    Path(site, "test-deps.pth").write_text("\n".join(lines) + "\n")
    install = [str(py), "-m", "pip", "install", "-q", "--no-deps", "--no-index", str(wheel)]
    proc = subprocess.run(install, capture_output=True, text=True, env=env)
    assert proc.returncode == 0, proc.stderr
    work = tmp_path / "elsewhere"
    work.mkdir()
    where = subprocess.run(
        [str(py), "-c", "import sim, sim.human, wbc; print(sim.__file__, wbc.__file__)"],
        capture_output=True,
        text=True,
        cwd=work,
        env=env,
    )
    assert where.returncode == 0, where.stderr
    assert all(str(venv) in f for f in where.stdout.split()), where.stdout
    jump = subprocess.run(
        [str(venv / "bin" / "jumper"), "simulate", "--out", "run", "--no-animation"],
        capture_output=True,
        text=True,
        cwd=work,
        env={**env, "MPLBACKEND": "Agg"},
    )
    assert jump.returncode == 0, jump.stderr
    assert (work / "run" / "trajectory.csv").is_file()
    assert (work / "run" / "summary.json").is_file()
