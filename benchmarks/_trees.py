"""Helpers of the before/after scripts: an older commit exported beside this tree, and built.

``git archive`` exports the commit into a folder (nothing is checked out here); its extension
``wbc._core`` is then always built in place (~1.5 min), as its ``pip install`` would: this tree
has one engine (the compiled one), and an older commit without its extension would fall back to
its pure-Python backend, so that a comparison would measure the backends, not the change.
"""

import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent
"""This tree (the repository's root)."""


def export_tree(commit: str, dest: Path) -> Path:
    """Export ``commit`` of this repository into ``dest`` (created); returns ``dest``."""
    dest.mkdir(parents=True)
    archive = subprocess.run(
        ["git", "-C", str(HERE), "archive", commit], check=True, capture_output=True
    ).stdout
    subprocess.run(["tar", "-x", "-C", str(dest)], input=archive, check=True)
    return dest


def build_extension(tree: Path) -> None:
    """Build ``tree``'s ``wbc._core`` in place (needs pybind11 and the headers, as setup.py).

    A commit without ``setup.py`` predates the extension: nothing to build, it runs in Python.
    """
    if not (tree / "setup.py").is_file():
        return
    env = dict(os.environ, JUMPER_REQUIRE_EXT="1")
    cmd = [sys.executable, "setup.py", "-q", "build_ext", "--inplace"]
    proc = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"{tree}: building wbc._core failed:\n{proc.stderr[-3000:]}")


def tree_env(tree: Path) -> dict:
    """The environment that runs ``tree``'s packages (``PYTHONPATH``, its URDF).

    ``JUMPER_BACKEND`` is dropped from it: this tree ignores it, and an older tree must not
    read it either (both run their compiled engine).
    """
    env = dict(os.environ, PYTHONPATH=str(tree), JUMPER_URDF=str(tree / "urdf" / "jumper.urdf"))
    env.pop("JUMPER_BACKEND", None)
    return env


def old_tree(commit: str, tmp: Path) -> Path:
    """``commit`` exported into ``tmp/before``, its extension built."""
    tree = export_tree(commit, Path(tmp) / "before")
    build_extension(tree)
    return tree
