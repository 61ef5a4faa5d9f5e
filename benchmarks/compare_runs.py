"""Behaviour check: every default jump of this tree against an older commit's, column by column.

    python benchmarks/compare_runs.py [--against 7342c50] [--tol 1e-9]

The older commit is exported with ``git archive`` into a temporary folder (nothing is checked
out here) and its extension ``wbc._core`` always built there in place
(``benchmarks/_trees.py``: this tree has one engine, so both trees run compiled). Each tree
runs ``jumper simulate`` (as ``python -m sim.cli``, with ``PYTHONPATH`` at that tree) for
every controller x solver x contact, ``--no-animation``, into its own folder.
Then, per case: the same CSV columns, the same number of rows, the same ``phase`` strings,
every numeric column equal within ``tol`` (absolute, or relative to the value where it is
larger than 1; NaN equals NaN), and every ``summary.json`` value likewise (nested dicts and
lists compared element by element, strings and None exactly). Prints one line per case and
exits 1 on the first difference it reports.
"""

import argparse
import csv
import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path

from _trees import HERE, old_tree, tree_env

CONTROLLERS = ("com", "zmp", "com-zmp")
SOLVERS = ("closed-form", "qp")
CONTACTS = ("ideal", "physical")


def run_tree(tree: Path, out: Path) -> None:
    """All twelve cases of one tree, each in a subprocess of this interpreter."""
    env = tree_env(tree)
    for controller in CONTROLLERS:
        for solver in SOLVERS:
            for contact in CONTACTS:
                case = out / f"{controller}-{solver}-{contact}"
                cmd = [sys.executable, "-m", "sim.cli", "simulate", "--controller", controller]
                cmd += ["--solver", solver, "--contact", contact, "--out", str(case)]
                cmd += ["--no-animation"]
                proc = subprocess.run(cmd, env=env, cwd=tree, capture_output=True, text=True)
                if proc.returncode != 0:
                    raise SystemExit(f"{tree}: {' '.join(cmd[3:])} failed:\n{proc.stderr}")


def close(a: float, b: float, tol: float) -> bool:
    """Equal within tol (absolute, or relative above 1); NaN equals NaN."""
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= tol * max(1.0, abs(a), abs(b))


def compare_values(path: str, a, b, tol: float, worst: dict) -> str | None:
    """The first difference between two JSON values (None when equal within tol)."""
    if isinstance(a, dict) and isinstance(b, dict):
        if set(a) != set(b):
            return f"{path}: keys differ: {sorted(set(a) ^ set(b))}"
        for key in a:
            found = compare_values(f"{path}.{key}", a[key], b[key], tol, worst)
            if found:
                return found
        return None
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return f"{path}: lengths {len(a)} != {len(b)}"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            found = compare_values(f"{path}[{i}]", x, y, tol, worst)
            if found:
                return found
        return None
    numbers = (int, float)
    if isinstance(a, numbers) and isinstance(b, numbers) and not isinstance(a, bool):
        worst["summary"] = max(worst["summary"], abs(float(a) - float(b)))
        return None if close(float(a), float(b), tol) else f"{path}: {a!r} != {b!r}"
    return None if a == b else f"{path}: {a!r} != {b!r}"


def compare_case(old: Path, new: Path, tol: float, worst: dict) -> str | None:
    """The first difference between two cases' outputs (None when equal within tol)."""
    with open(old / "trajectory.csv", newline="") as f:
        a = list(csv.reader(f))
    with open(new / "trajectory.csv", newline="") as f:
        b = list(csv.reader(f))
    if a[0] != b[0]:
        return f"columns differ: {a[0]} != {b[0]}"
    if len(a) != len(b):
        return f"{len(a) - 1} rows != {len(b) - 1} rows"
    columns = a[0]
    for line, (ra, rb) in enumerate(zip(a[1:], b[1:], strict=True), start=2):
        for name, x, y in zip(columns, ra, rb, strict=True):
            if name == "phase":
                if x != y:
                    return f"line {line}: phase {x!r} != {y!r}"
                continue
            fx, fy = float(x), float(y)
            if not (math.isnan(fx) or math.isnan(fy)):
                worst["csv"] = max(worst["csv"], abs(fx - fy))
            if not close(fx, fy, tol):
                return f"line {line}: {name} {x} != {y}"
    sa = json.loads((old / "summary.json").read_text())
    sb = json.loads((new / "summary.json").read_text())
    for where in (sa, sb):  # the URDF's path is each tree's own (its urdf_sha256 is compared)
        where.pop("urdf", None)
    return compare_values("summary", sa, sb, tol, worst)


def main() -> int:
    """Export the old tree, run both, compare case by case."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--against", default="7342c50", help="commit to compare against")
    parser.add_argument("--tol", type=float, default=1e-9)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        before = old_tree(args.against, tmp)
        runs = {"before": Path(tmp) / "runs-before", "after": Path(tmp) / "runs-after"}
        run_tree(before, runs["before"])
        run_tree(HERE, runs["after"])
        failed = 0
        for case in sorted(p.name for p in runs["before"].iterdir()):
            worst = {"csv": 0.0, "summary": 0.0}
            diff = compare_case(runs["before"] / case, runs["after"] / case, args.tol, worst)
            verdict = "same" if diff is None else f"DIFFERENT: {diff}"
            print(
                f"{case:28s} max |diff| csv {worst['csv']:.1e} "
                f"summary {worst['summary']:.1e}  {verdict}"
            )
            failed += diff is not None
    print(f"{12 - failed} of 12 cases equal to {args.against} within {args.tol:g}")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
