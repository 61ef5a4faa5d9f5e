"""How a sweep's wall time grows with its cases and workers, measured in one run.

    python benchmarks/sweep_scaling.py [--cases 40] [--repeats 3] [--no-dask] [--json PATH]

The sweep is ``jumper sweep``'s (``sim.sweep``, nothing written): the paper's com-zmp jump in
both contact modes over jump heights and COM-x gains, ``cases`` cases. Each configuration runs
``repeats`` times, interleaved (1 worker, 2 workers, Dask, then again), and the median wall
time is reported, with the ratio 1 worker / N workers from the same run. The Dask line is a
``distributed.LocalCluster`` of single-threaded worker processes started here (its start-up is
not timed; the client's connection and the cases are). Issue 14's target: 2 workers >= 1.7x
faster than 1 on a 2-core machine, for 40 cases.
"""

import argparse
import json
import os
import statistics
import time

import numpy as np

import sim


def grid(cases: int) -> dict:
    """``cases`` cases (a multiple of 2): both contacts x heights x COM-x gains."""
    per_contact = cases // 2
    heights = 4 if per_contact % 4 == 0 else 1
    gains = per_contact // heights
    return {
        "controller": ["com-zmp"],
        "contact": ["ideal", "physical"],
        "jump_height": np.round(np.linspace(0.25, 0.4, heights), 4).tolist(),
        "kp_x": np.round(np.linspace(0.0, 50.0, gains), 4).tolist(),
    }


def timed(**kwargs) -> tuple[float, object]:
    start = time.perf_counter()
    frame = sim.sweep(**kwargs)
    return time.perf_counter() - start, frame


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=40)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--no-dask", action="store_true")
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    cores = os.cpu_count()
    configs = {"1 worker": dict(workers=1), f"{cores} workers": dict(workers=cores)}
    cluster = None
    if not args.no_dask:
        from distributed import LocalCluster

        cluster = LocalCluster(
            n_workers=cores, threads_per_worker=1, processes=True, dashboard_address=":0"
        )
        configs[f"dask, {cores} workers"] = dict(scheduler=cluster.scheduler_address)
    results = {name: [] for name in configs}
    reference = None
    try:
        for cases in sorted({max(2, args.cases // 4), args.cases}):
            spec = grid(cases)
            for _ in range(args.repeats):
                for name, how in configs.items():
                    seconds, frame = timed(grid=spec, **how)
                    results[name].append((cases, seconds))
                    rows = frame.to_csv(index=False)
                    if cases == args.cases:
                        assert reference in (None, rows), "the executors' rows differ"
                        reference = rows
    finally:
        if cluster is not None:
            cluster.close()
    report = {"cores": cores, "cases": args.cases, "repeats": args.repeats, "seconds": {}}
    base = None
    print(f"sweep of com-zmp jumps, median of {args.repeats} interleaved runs, {cores} cores")
    for name, runs in results.items():
        for cases in sorted({c for c, _ in runs}):
            median = statistics.median(s for c, s in runs if c == cases)
            report["seconds"][f"{name}, {cases} cases"] = median
            per_case = 1e3 * median / cases
            line = f"  {name:18s} {cases:4d} cases  {median:7.2f} s  {per_case:6.1f} ms/case"
            if name == "1 worker":
                base = median if cases == args.cases else base
            elif cases == args.cases and base:
                line += f"  speed-up {base / median:.2f}x"
                report[f"speedup {name}"] = base / median
            print(line)
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(report, handle, indent=2)


if __name__ == "__main__":
    main()
