"""``jumper view``: a jump replayed live in a meshcat viewer on 127.0.0.1."""

from __future__ import annotations

from pathlib import Path

from ..toe.controllers import CONTACTS, CONTROLLERS, SOLVERS
from ..viz.viewer import MAX_LOOPS
from .common import (
    UsageError,
    port_number,
    whole_number,
)


def add_parser(sub) -> None:
    """The command's options."""
    view = sub.add_parser(
        "view",
        help="replay a jump live in the browser (meshcat, on 127.0.0.1 only)",
        description="Simulate one jump (or read a trajectory.csv) and play it in real time, "
        "looping, in a meshcat viewer served on 127.0.0.1 only; prints the page's URL. The "
        "page's Open Controls (Animations) pause, play and scrub it. Ctrl-C stops it and its "
        "server.",
    )
    view.add_argument(
        "--controller", choices=CONTROLLERS, help="push-off controller [default: com-zmp]"
    )
    view.add_argument(
        "--robot",
        default="jumper",
        choices=("jumper", "talos", "g1"),
        help="talos, g1: a humanoid's jump (its own meshes) [default: jumper]",
    )
    view.add_argument(
        "--jump-height",
        type=float,
        default=None,
        help="with --robot talos|g1: the COM rise [m] [default: 0.05]",
    )
    view.add_argument("--solver", choices=SOLVERS, help="[default: qp]")
    view.add_argument("--contact", choices=CONTACTS, help="[default: ideal]")
    view.add_argument(
        "--csv",
        type=Path,
        metavar="PATH",
        help="replay this trajectory.csv (written by jumper simulate) instead of simulating",
    )
    view.add_argument(
        "--port",
        type=port_number,
        metavar="N",
        default=None,
        help="HTTP port of the page on 127.0.0.1; 0 takes any free port "
        "[default: the first free port from 7000]",
    )
    view.add_argument(
        "--loops",
        type=whole_number("count", 1, MAX_LOOPS, f"1..{MAX_LOOPS}"),
        metavar="N",
        default=None,
        help="stay up for this many plays of the jump, then stop [default: until Ctrl-C]",
    )


def run(args) -> int:
    """Simulate (or read) a jump and serve it live until Ctrl-C or its loops."""
    from ..simulator import simulate
    from ..viz import viewer

    if args.robot != "jumper":
        given = [f"--{n}" for n in ("controller", "solver", "contact", "csv") if getattr(args, n)]
        if given:
            raise UsageError(f"{given[0]} is an option of the paper's jumper, not --robot")
        from ..humanoid.jump import simulate_jump
        from ..humanoid.reach import aim
        from ..humanoid.view import serve_jump

        viewer.check_loops(args.loops)
        rise = 0.05 if args.jump_height is None else args.jump_height
        serve_jump(simulate_jump(args.robot, aim(args.robot, rise)), args.port, args.loops)
        return 0
    if args.jump_height is not None:
        raise UsageError("--jump-height is an option of --robot talos|g1 in jumper view")
    if args.csv is not None:
        given = [f"--{n}" for n in ("controller", "solver", "contact") if getattr(args, n)]
        if given:
            raise UsageError(f"--csv replays a file; {', '.join(given)} cannot be used with it")
        source = viewer.load_trajectory(args.csv)
    else:
        source = simulate(
            args.controller or "com-zmp", args.solver or "qp", args.contact or "ideal"
        )

    viewer.serve(source, port=args.port, loops=args.loops)  # SIGTERM stops it as Ctrl-C (main)
    return 0
