"""Before/after: the same timings on an older commit and on this tree, interleaved.

    python benchmarks/before_after.py [--before 7342c50] [--rounds 3]

The older commit is exported with ``git archive`` into a temporary folder (nothing is checked
out here) and its extension ``wbc._core`` always built there (``benchmarks/_trees.py``: this
tree has one engine, so both trees run compiled). Both trees are timed by the same
snippet, in alternating subprocesses of this interpreter with ``PYTHONPATH`` pointing at one
tree or the other: the push-off tick of both solvers on the same seeded states,
``RobotState.update`` on them, and one whole jump per solver at dt = 1 ms. Prints medians over
rounds (each round's number is itself a median over repeats).
"""

import argparse
import json
import statistics
import subprocess
import sys
import tempfile

from _trees import HERE, old_tree, tree_env

SNIPPET = r"""
import json, statistics, time
import numpy as np, pinocchio as pin, wbc
from sim.toe.controllers import PushOffController
from sim.simulator import JumpParameters, initial_crouch, simulate
models = wbc.jumper.load_models(); p = JumpParameters()
q0 = initial_crouch(models, p.crouch)
prof = p.profile(pin.centerOfMass(models.stance, models.stance.createData(), q0)[2])
rng = np.random.default_rng(20261213)
states = []
for _ in range(200):
    q = q0 + rng.normal(scale=0.05, size=4); v = rng.normal(scale=0.5, size=4)
    states.append((q, v, float(rng.uniform(0.0, p.pushoff_duration))))
out = {}
ctl = {s: PushOffController(models, "com-zmp", s, prof, p.c1, p.c2, p.C1)
       for s in ("closed-form", "qp")}
for c in ctl.values():
    for s in states: c(*s)
samples = {s: [] for s in ctl}
for r in range(15):
    for s in (list(ctl) if r % 2 else list(ctl)[::-1]):
        t = time.perf_counter()
        for st in states: ctl[s](*st)
        samples[s].append((time.perf_counter() - t) / len(states) * 1e6)
for s, v in samples.items():
    out[f"step_us[{s}]"] = statistics.median(v)
state = wbc.RobotState(models.stance)
upd = []
for _ in range(15):
    t = time.perf_counter()
    for q, v, _t in states:
        state.update(q, v)
    upd.append((time.perf_counter() - t) / len(states) * 1e6)
out["RobotState.update_us"] = statistics.median(upd)
for s in ("closed-form", "qp"):
    walls = []
    for _ in range(3):
        t = time.perf_counter()
        res = simulate("com-zmp", s, "ideal")
        walls.append(time.perf_counter() - t)
    out[f"jump_wall_s[{s}]"] = statistics.median(walls)
    out[f"jump_simulated_s[{s}]"] = res.summary["duration"]
print(json.dumps(out))
"""


CHECK = "\nassert wbc.__file__.startswith(__import__('os').getcwd()), wbc.__file__\n"


def main() -> int:
    """Export the old tree, run both alternately, print a table."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--before", default="7342c50", help="commit to compare against")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        old = old_tree(args.before, tmp)
        trees = {"before": old, "after": HERE}
        results = {name: [] for name in trees}
        for r in range(args.rounds):
            for name in trees if r % 2 == 0 else list(trees)[::-1]:
                env = tree_env(trees[name])
                # cwd: ``python -c`` puts the working folder first on sys.path
                proc = subprocess.run(
                    [sys.executable, "-c", SNIPPET + CHECK],
                    env=env,
                    cwd=trees[name],
                    capture_output=True,
                    text=True,
                )
                if proc.returncode != 0:
                    sys.stderr.write(proc.stderr)
                    return 1
                results[name].append(json.loads(proc.stdout.strip().splitlines()[-1]))
    keys = list(results["before"][0])
    table = {}
    print(f"{'':32s} {'before':>10s} {'after':>10s} {'speed-up':>9s}")
    for key in keys:
        b = statistics.median(x[key] for x in results["before"])
        a = statistics.median(x[key] for x in results["after"])
        table[key] = {"before": b, "after": a}
        speed = f"{b / a:8.2f}x" if "simulated" not in key else ""
        print(f"{key:32s} {b:10.4g} {a:10.4g} {speed:>9s}")
    print(json.dumps({"before_commit": args.before, "rounds": args.rounds, "results": table}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
