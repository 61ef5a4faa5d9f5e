"""The optimal push-off's empirical check, measured in one run: is it the highest?

    python benchmarks/optimality.py [--scales 1.0,0.7] [--random 200] [--generations 40]
                                    [--dt 0.004] [--json PATH]

At each effort scale, in physical contact with the limits on:

- the optimum: ``sim.optimal.optimal_push_off`` (box-FDDP on the OCP, ``--dt`` nodes), its
  ballistic apex, and ABA's replay of it in the simulator (``OptimalPushOff.simulate``);
- the paper's com-zmp push-off at its best: CMA-ES over its profile and coupling
  (``sim.optimal.paper_best``, seed 1);
- ``--random`` seeded random com-zmp push-offs that are feasible (``random_push_offs``, seed 0):
  their highest apex;
- the paper's default push-off (``jumper simulate --limits --effort-scale S``).

The issue's must-show: the optimum higher than each random one and than the paper's best.
"""

import argparse
import json
import time

import sim
from sim.optimal import optimal_push_off
from sim.optimal.paper_best import paper_best, random_push_offs


def one_scale(scale: float, random: int, generations: int, dt: float) -> dict:
    start = time.perf_counter()
    optimum = optimal_push_off(effort_scale=scale, contact="physical", dt=dt)
    solved = time.perf_counter() - start
    best = paper_best(scale, "physical", seed=1, generations=generations)
    samples = random_push_offs(scale, "physical", feasible_count=random, seed=0)
    default = sim.simulate("com-zmp", "qp", "physical", limits=True, effort_scale=scale)
    apexes = samples.apexes()
    return {
        "effort_scale": scale,
        "optimum_apex": optimum.apex,
        "optimum_converged": optimum.converged,
        "optimum_iterations": optimum.iterations,
        "optimum_solve_s": round(solved, 2),
        "paper_best_apex": best.apex,
        "paper_best": best.parameters,
        "paper_best_candidates": len(best.rows),
        "paper_best_s": round(best.wall_time, 1),
        "random_feasible": int(len(apexes)),
        "random_candidates": len(samples.rows),
        "random_max_apex": float(apexes.max()),
        "random_median_apex": float(sorted(apexes)[len(apexes) // 2]),
        "random_s": round(samples.wall_time, 1),
        "paper_default_apex": default.summary["apex_com_z"],
        "optimum_above_all_random": bool(optimum.apex > apexes.max()),
        "optimum_above_paper_best": bool(optimum.apex > best.apex),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scales", default="1.0,0.7")
    parser.add_argument("--random", type=int, default=200)
    parser.add_argument("--generations", type=int, default=40)
    parser.add_argument("--dt", type=float, default=0.004)
    parser.add_argument("--json")
    args = parser.parse_args()
    rows = [
        one_scale(float(s), args.random, args.generations, args.dt) for s in args.scales.split(",")
    ]
    print("| efforts | optimum | paper's best (CMA-ES) | best of random | paper default |")
    print("|---|---|---|---|---|")
    for r in rows:
        print(
            f"| x {r['effort_scale']:g} | {r['optimum_apex']:.3f} m | {r['paper_best_apex']:.3f} m "
            f"({r['paper_best_candidates']} cases) | {r['random_max_apex']:.3f} m "
            f"({r['random_feasible']} of {r['random_candidates']}) | "
            f"{r['paper_default_apex']:.3f} m |"
        )
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(rows, handle, indent=2)


if __name__ == "__main__":
    main()
