"""Helpers of the before/after scripts: an older commit exported beside this tree, and built.

``git archive`` exports the commit into a folder (nothing is checked out here); its compiled
backend is then built in place (~1.5 min), as its ``pip install`` would, so that both trees
run on the same backend: without it the old tree would run in pure Python and the new one
compiled, and a comparison would measure the backends, not the change.
"""

import argparse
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
    """Build ``tree``'s ``wbc._core`` in place (needs pybind11 and the headers, as setup.py)."""
    if not (tree / "setup.py").is_file():
        return
    env = dict(os.environ, JUMPER_REQUIRE_EXT="1")
    cmd = [sys.executable, "setup.py", "-q", "build_ext", "--inplace"]
    proc = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"{tree}: building wbc._core failed:\n{proc.stderr[-3000:]}")


def tree_env(tree: Path, backend: str | None = None) -> dict:
    """The environment that runs ``tree``'s packages (``PYTHONPATH``, its URDF, a backend)."""
    env = dict(os.environ, PYTHONPATH=str(tree), JUMPER_URDF=str(tree / "urdf" / "jumper.urdf"))
    if backend:
        env["JUMPER_BACKEND"] = backend
    return env


BACKENDS = ("auto", "python", "compiled")


def add_backend_option(parser: argparse.ArgumentParser) -> None:
    """``--backend``: ``JUMPER_BACKEND`` for both trees (``python`` skips the old build)."""
    parser.add_argument("--backend", choices=BACKENDS, default=None)


def old_tree(commit: str, tmp: Path, backend: str | None) -> Path:
    """``commit`` exported into ``tmp/before`` and, unless ``backend`` is python, built."""
    tree = export_tree(commit, Path(tmp) / "before")
    if backend != "python":
        build_extension(tree)
    return tree
