"""``jumper sweep``: many jumps over grids or seeded random samples (:mod:`sim.sweeps`)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .common import (
    UsageError,
    folder_name,
    positive_int,
    whole_number,
)


def _parameters_epilog() -> str:
    from ..sweeps.spec import parameter_ranges

    rows = parameter_ranges()
    width = max(len(name) for name, _, _ in rows)
    lines = [
        f"  {name:<{width}}  {default or '-':>7}  {expected}" for name, default, expected in rows
    ]
    return "parameters (name, default, range):\n" + "\n".join(lines)


def add_parser(sub) -> None:
    """The command's options."""
    swp = sub.add_parser(
        "sweep",
        help="many jumps over grids or seeded random samples of any simulate parameter, on "
        "local processes or a Dask cluster",
        description="Simulate every case of the product of the grids (and of the seeded random "
        "samples) and write DIR/sweep.csv (a row per case, written as it finishes), "
        "DIR/sweep.json and the maps DIR/sweep_*.png. Every parameter it sweeps is listed "
        "below, with its default and its range.",
        epilog=_parameters_epilog(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    swp.add_argument(
        "--grid",
        action="append",
        default=[],
        metavar="NAME=V1,V2,...",
        help="a parameter and its values; several grids make their product",
    )
    swp.add_argument(
        "--random",
        action="append",
        default=[],
        metavar="NAME=LO:HI",
        help="a real parameter drawn uniformly in [LO, HI] for each of --samples samples",
    )
    swp.add_argument(
        "--samples", type=positive_int, default=None, metavar="N", help="random samples"
    )
    swp.add_argument(
        "--seed",
        type=whole_number("seed", 0, 2**63 - 1, "an integer >= 0"),
        default=0,
        help="seed of the random samples [default: 0]",
    )
    swp.add_argument(
        "--out", type=folder_name, default=Path("results/sweep"), help="[default: results/sweep]"
    )
    swp.add_argument(
        "--workers",
        type=positive_int,
        default=None,
        metavar="N",
        help="local worker processes [default: every core]",
    )
    swp.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run the cases on this Dask distributed scheduler (tcp://host:8786) instead",
    )
    swp.add_argument(
        "--resume", action="store_true", help="run only the cases not yet in DIR/sweep.csv"
    )
    swp.add_argument(
        "--keep-runs",
        action="store_true",
        help="also write each case's files (CSV, JSON, figures) into DIR/runs/case-NNNNN/",
    )
    swp.add_argument("--quiet", action="store_true", help="no progress bar")
    maps = swp.add_argument_group(
        "maps", "the maps' layout; what is not given: the swept parameters that vary, in order"
    )
    maps.add_argument("--x", metavar="NAME", help="the swept parameter along x")
    maps.add_argument("--y", metavar="NAME", help="the swept parameter along y")
    maps.add_argument(
        "--facet", metavar="NAME", help="a panel per value of this swept parameter (up to 8)"
    )
    maps.add_argument(
        "--color",
        metavar="COLUMN",
        help="the summary column the value map is coloured by [default: measured_jump_height]",
    )


def run(args) -> int:
    """Run the sweep as asked, print its counts and where its files are."""
    from ..sweeps import STATUSES, parse_grid, parse_random, sweep

    if args.samples is not None and not args.random:
        raise UsageError("--samples counts the samples of --random: give --random too")
    if args.random and args.samples is None:
        raise UsageError("--random needs --samples N (how many samples to draw)")
    if args.workers is not None and args.scheduler is not None:
        raise UsageError("--workers are local processes; with --scheduler the cluster's run")
    grids = dict()
    randoms = dict()
    for text in args.grid:
        name, values = parse_grid(text)
        if name in grids:
            raise UsageError(f"--grid {name} is given twice")
        grids[name] = values
    for text in args.random:
        name, lo, hi = parse_random(text)
        if name in randoms or name in grids:
            raise UsageError(f"{name} is swept twice")
        randoms[name] = (lo, hi)
    try:
        frame = sweep(
            grids,
            randoms,
            samples=args.samples or 0,
            seed=args.seed,
            out=args.out,
            workers=args.workers,
            scheduler=args.scheduler,
            resume=args.resume,
            keep_runs=args.keep_runs,
            progress=not args.quiet,
            command=["jumper", *args.argv],
            maps={"x": args.x, "y": args.y, "facet": args.facet, "color": args.color},
        )
    except KeyboardInterrupt:
        done = _rows_in(args.out / "sweep.csv")
        if done is not None:
            sys.stderr.write(
                f"jumper: {done} finished cases are in {args.out / 'sweep.csv'}; "
                "the same command with --resume completes the sweep\n"
            )
        raise
    counts = frame["status"].value_counts()
    told = ", ".join(f"{counts.get(s, 0)} {s}" for s in STATUSES if counts.get(s, 0))
    print(f"{len(frame)} cases: {told}")
    print(f"files in {args.out.resolve()}")
    return 0


def _rows_in(path: Path) -> int | None:
    """The whole rows of a ``sweep.csv`` (None where there is none)."""
    try:
        text = path.read_text()
    except OSError:
        return None
    return max(text.count("\n") - 1, 0)
