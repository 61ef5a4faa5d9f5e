"""The URDF is found from a checkout, an editable install and a regular (wheel) install."""

import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import wbc
from wbc import robot

ROOT = Path(__file__).resolve().parent.parent


def test_default_urdf_is_the_repository_file():
    assert wbc.jumper.default_urdf_path() == ROOT / "urdf" / "jumper.urdf"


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
    assert {"wbc/py.typed", "sim/py.typed"} <= set(names), names  # PEP 561
    assert "sim/viz/overlay.html" in names, names  # the page's legend and clock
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


def _source_copy(dest: Path) -> Path:
    """The checkout's tracked files (and this change's) copied to ``dest``: a clean tree."""
    files = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        cwd=ROOT,
        capture_output=True,
        check=True,
    ).stdout.split(b"\0")
    for name in filter(None, files):
        src = ROOT / name.decode()
        if src.is_file():
            target = dest / name.decode()
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, target)
    return dest


def _engine_build(tree: Path) -> None:
    """The checkout's built engine placed where setuptools' build looks for it in ``tree``.

    The engine is compiled from these very sources by the checkout's install (~4.5 min);
    setuptools' ``build_ext`` then finds its output up to date (newer than every source and
    header) and skips the compile, as it does in a checkout built twice. Everything else of
    the wheel is built here.
    """
    built = Path(wbc._compiled._core.__file__)
    lib = tree / "build" / f"lib.{sysconfig.get_platform()}-{sys.implementation.cache_tag}"
    (lib / "wbc").mkdir(parents=True)
    shutil.copy(built, lib / "wbc" / built.name)  # copy: a fresh mtime, newer than the sources


def test_a_regular_install_from_the_wheel_imports_everything_and_jumps(tmp_path):
    """``pip install`` of the wheel (not editable) into a fresh venv, then a jump from it.

    The wheel holds the engine (``wbc._core``). The fresh venv sees the test venv's
    dependencies through a path file, but not jumper's editable install (a path file's own
    path files are not read): ``wbc`` and ``sim`` come from the wheel, and every package of the
    source tree is in it.
    """
    tree = _source_copy(tmp_path / "src")
    _engine_build(tree)
    wheel_dir = tmp_path / "wheel"
    env = dict(os.environ)
    env.pop("JUMPER_URDF", None)
    build = [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q"]
    proc = subprocess.run(
        [*build, "-w", str(wheel_dir), str(tree)], capture_output=True, text=True, env=env
    )
    assert proc.returncode == 0, proc.stderr
    wheel = next(wheel_dir.glob("jumper-*.whl"))
    names = zipfile.ZipFile(wheel).namelist()
    assert any(n.startswith("wbc/_core.") and n.endswith(".so") for n in names), names
    shipped = {n.rsplit("/", 1)[0] for n in names if n.endswith(".py")}
    source = {
        str(p.parent.relative_to(ROOT))
        for top in ("wbc", "sim")
        for p in (ROOT / top).rglob("__init__.py")
    }
    assert source <= shipped, sorted(source - shipped)
    assert not any(n.startswith("tests/") for n in names), "the references are not shipped"
    assert not any(n.startswith("wbc/engine/") for n in names), "C++ sources: sdist only"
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
        [
            str(py),
            "-c",
            "import sim, sim.human, wbc; assert wbc.compiled_available(); "
            "print(sim.__file__, wbc.__file__, wbc._compiled._core.__file__)",
        ],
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


def test_no_compiler_is_one_clear_install_error(tmp_path):
    """Without a C++ compiler the build stops with an error that names what to install."""
    tree = _source_copy(tmp_path / "src")
    env = {**os.environ, "CXX": str(tmp_path / "no-such-compiler" / "g++")}
    env.pop("JUMPER_BUILD_EXT", None)
    build = [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q"]
    proc = subprocess.run(
        [*build, "-w", str(tmp_path / "wheel"), str(tree)], capture_output=True, text=True, env=env
    )
    assert proc.returncode != 0
    out = proc.stdout + proc.stderr
    assert "needs a C++17 compiler" in out, out
    assert "apt-get install g++" in out, out
    assert not list(tmp_path.glob("wheel/*.whl"))
