"""``jumper optimize``: the highest squat jump within the limits, tracked in the simulator."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..cli.common import angles_of


def add_parser(sub) -> None:
    """The ``optimize`` command's options."""
    opt = sub.add_parser(
        "optimize",
        help="the push-off that jumps highest within the efforts, ranges, ground and friction "
        "(an optimal-control problem on Crocoddyl), tracked in the simulator",
    )
    opt.add_argument(
        "--effort-scale", type=float, default=1.0, help="factor on the URDF's efforts [1.0]"
    )
    opt.add_argument(
        "--contact",
        choices=("physical", "ideal"),
        default="physical",
        help="physical: the toe passive (the ground gives no moment) [default]; ideal: any "
        "toe moment",
    )
    opt.add_argument(
        "--duration", type=float, default=0.3, help="push-off duration [s], in [0.1, 0.6] [0.3]"
    )
    opt.add_argument(
        "--dt",
        type=float,
        default=None,
        help="the OCP's node step [s], in [1e-3, 1e-2] [0.004; 0.01 with --foot human]",
    )
    opt.add_argument("--mu", type=float, default=0.8, help="friction coefficient [0.8]")
    opt.add_argument(
        "--foot",
        choices=("toe", "human"),
        default="toe",
        help="toe: the paper's [default]; human: a flat-footed start, the heel off at "
        "--heel-off of the push-off, then the toe (physical contact; written, not tracked)",
    )
    opt.add_argument(
        "--heel-off",
        type=float,
        default=None,
        help="with --foot human: the heel-off's share of the push-off, in (0, 1) [0.6]",
    )
    opt.add_argument(
        "--crouch",
        type=angles_of,
        default=None,
        metavar="BETA,GAMMA,DELTA",
        help="the start's ankle, knee, hip angles [rad], at rest with the COM above the toe "
        "[default: the paper's 0.5,-2.0,1.4]; with --foot human the knee and hip, the ankle "
        "solved for a flat foot [default: -1.3,1.7]",
    )
    opt.add_argument(
        "--out",
        type=Path,
        required=True,
        help="folder for the optimum's files (its nodes as trajectory.csv, summary.json, "
        "figures, animation.html) and the tracked jump's, in tracked/",
    )
    opt.add_argument("--no-animation", action="store_true", help="skip animation.html")
    search = opt.add_mutually_exclusive_group()
    search.add_argument(
        "--paper-best",
        action="store_true",
        help="instead: the paper's com-zmp push-off at its best within the limits, CMA-ES over "
        "its profile and coupling; writes search.csv, search.json and best/ (the best case)",
    )
    search.add_argument(
        "--random",
        type=int,
        metavar="N",
        help="instead: seeded random com-zmp push-offs until N are feasible (the optimum's "
        "empirical check); writes as --paper-best",
    )
    opt.add_argument("--seed", type=int, default=1, help="the search's seed (CMA-ES: >= 1) [1]")
    opt.add_argument("--generations", type=int, default=40, help="CMA-ES iterations [40]")
    opt.add_argument("--popsize", type=int, default=12, help="CMA-ES candidates each [12]")
    opt.add_argument("--workers", type=int, help="the search's local worker processes [every core]")
    opt.add_argument(
        "--scheduler", help="run the search's cases on a Dask scheduler (tcp://host:8786)"
    )


def run(args: argparse.Namespace) -> int:
    """Solve, track the optimum in the simulator, write both cases' files, print the numbers."""
    from . import optimal_push_off
    from .flat import HUMAN_DT
    from .output import TRACKED, check_optimize_folder, write_optimum

    if args.paper_best or args.random is not None:
        return _search(args)

    check_optimize_folder(args.out)  # a file jumper did not write stops the run before it starts
    optimum = optimal_push_off(
        effort_scale=args.effort_scale,
        contact=args.contact,
        duration=args.duration,
        dt=args.dt if args.dt is not None else HUMAN_DT if args.foot == "human" else 0.004,
        mu=args.mu,
        foot=args.foot,
        **({} if args.crouch is None else {"crouch": args.crouch}),
        **({} if args.heel_off is None else {"heel_off": args.heel_off}),
    )
    # the human foot's scenario runs its own flat and toe controllers: its optimum is written,
    # not tracked
    result = optimum.simulate() if args.foot == "toe" else None
    out = write_optimum(optimum, result, args.out, animation=not args.no_animation)
    vx, vz = optimum.takeoff_com_velocity
    heel = "" if optimum.heel_off is None else f", heel-off at {optimum.t[optimum.heel_off]:.3f} s"
    foot = ", human foot" if args.foot == "human" else ""
    print(
        f"optimum ({args.contact}, efforts x {args.effort_scale:g}{foot}): "
        f"apex {optimum.apex:.3f} m, take-off at {optimum.duration:.3f} s with the COM at "
        f"{optimum.takeoff_com[1]:.3f} m, (vx, vz) = ({vx:.2f}, {vz:.2f}) m/s{heel}; box-FDDP "
        f"{optimum.iterations} iterations in {optimum.solve_time:.1f} s "
        f"({'converged' if optimum.converged else 'not converged'})"
    )
    if result is None:
        print(f"files in {out.resolve()} (the human foot's optimum is not tracked)")
        return 0
    s = result.summary
    apex = s.get("apex_com_z")
    print(
        f"tracked in the simulator: {s['status']} ({s['reason']}); "
        + (f"apex {apex:.3f} m" if apex is not None else "no flight")
    )
    print(f"files in {out.resolve()} (the tracked jump's in {TRACKED}/)")
    return 0


def _search(args: argparse.Namespace) -> int:
    """``--paper-best`` or ``--random N``: search, write the folder, print the best."""
    from ..exceptions import InvalidParameter
    from .paper_best import check_search_folder, paper_best, random_push_offs, write_search

    if args.foot != "toe":  # the paper's controller pushes off from its toe
        raise InvalidParameter("foot", args.foot, "'toe' with --paper-best or --random")

    check_search_folder(args.out)
    common = {"workers": args.workers, "scheduler": args.scheduler, "seed": args.seed}
    if args.paper_best:
        search = paper_best(
            args.effort_scale,
            args.contact,
            generations=args.generations,
            popsize=args.popsize,
            **common,
        )
    else:
        search = random_push_offs(
            args.effort_scale, args.contact, feasible_count=args.random, **common
        )
    write_search(search, args.out, animation=not args.no_animation)
    what = "CMA-ES" if args.paper_best else "random push-offs"
    found = ", ".join(f"{k} {v:.4g}" for k, v in search.parameters.items()) or "none feasible"
    print(
        f"{what} ({args.contact}, efforts x {args.effort_scale:g}): {len(search.rows)} "
        f"candidates, {len(search.feasible_rows)} feasible, in {search.wall_time:.1f} s on "
        f"{search.executor}; best apex {search.apex:.3f} m ({found})"
    )
    print(f"files in {Path(args.out).resolve()}")
    return 0
