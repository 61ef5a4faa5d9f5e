"""The ``jumper`` command line: simulate, compare, sweep, view, bench and optimize.

``simulate`` runs one jump, ``compare`` the paper's three controllers in both contact modes,
``sweep`` many jumps over grids or random samples of their parameters (:mod:`sim.sweeps`),
``view`` replays a jump in a meshcat viewer on 127.0.0.1, ``bench`` prints the timings of
``docs/performance.md`` and writes them as JSON (from a source checkout: the benchmark is
``benchmarks/jumper_bench``, beside the package, not installed with it).

User errors print one line on stderr and exit with code 2 (no traceback).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import json
import math
import re
import signal
import sys
import tempfile
import threading
from pathlib import Path

from .controllers import CONTACTS, CONTROLLERS, SOLVERS
from .exceptions import OutputError
from .viz.viewer import MAX_LOOPS

BENCHMARKS_DIR = Path(__file__).resolve().parent.parent / "benchmarks"
"""The source tree's ``benchmarks`` folder, where ``jumper bench`` finds its package."""


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        # a value that starts as a number is one, not an option: argparse's own test knows only
        # -1 and -1.5, so "--dt -1e-3" was answered "expected one argument" and the range check
        # never spoke (also -inf, -nan, "--crouch -0.5,-2,1.4"); jumper has no option "-<digit>"
        self._negative_number_matcher = re.compile(r"^-(?:\d|\.\d|inf|nan)", re.IGNORECASE)

    def error(self, message):  # one line, exit 2
        sys.stderr.write(f"jumper: error: {message}\n")
        raise SystemExit(2)


def _folder(text: str) -> Path:
    """An output folder's name: not empty (``--out ''`` would write into the current folder)."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"{text!r}: expected a folder name, not an empty one")
    return Path(text)


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="jumper",
        description="Simulate the vertical jump of the four-segment jumper robot "
        "(Eq. 11, 14, 17 of 'Stability Control of Human Inspired Jumping Robot').",
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    sim = sub.add_parser("simulate", help="simulate one jump and write its files")
    sim.add_argument(
        "--controller",
        default=None,
        choices=CONTROLLERS,
        help="push-off controller: com (Eq. 11, COM only), zmp (Eq. 14, ZMP only), "
        "com-zmp (Eq. 17, both) [default: com-zmp]",
    )
    sim.add_argument(
        "--solver",
        default="qp",
        choices=SOLVERS,
        help="closed-form (the paper's matrix inverse) or qp (ProxSuite task-space QP) "
        "[default: qp]",
    )
    sim.add_argument(
        "--contact",
        default="ideal",
        choices=CONTACTS,
        help="ideal: the ground supplies the toe torque asked for; physical: passive toe "
        "hinge, unilateral contact with Coulomb friction [default: ideal]",
    )
    sim.add_argument(
        "--robot",
        default="jumper",
        choices=("jumper", "talos", "g1"),
        help="jumper: the paper's four-segment robot; talos, g1: a humanoid of "
        "example-robot-data (its jump: crouch, push-off, flight, landing, on the balance QP "
        "with its limits; sim/humanoid/jump.py) [default: jumper]",
    )
    sim.add_argument(
        "--foot",
        default="toe",
        choices=("toe", "human"),
        help="toe: the paper's robot on its toe from start to end; human: a flat-footed start, "
        "heel-off, the toe push-off, a forefoot landing, heel strike and a flat rest (needs "
        "--contact physical and --limits) [default: toe]",
    )
    sim.add_argument(
        "--impact-joints",
        default=None,
        choices=("locked", "free"),
        help="at touchdown the joints' servos hold them through the impact (locked), or not "
        "(free) [default: locked; free with --foot human]",
    )
    sim.add_argument(
        "--controller-from",
        metavar="MODULE:FACTORY",
        default=None,
        help="your own push-off controller instead of --controller: FACTORY(models, profile, "
        "params) in an importable MODULE returns control(q, v, t) -> (qdd, tau) "
        "(sim/custom.py; sim.TaskStack builds one from tasks)",
    )
    sim.add_argument(
        "--reference",
        type=Path,
        metavar="CSV",
        default=None,
        help="track this push-off instead of --controller (a trajectory.csv, e.g. jumper "
        "optimize's): a contact QP with the efforts (x --effort-scale), a normal force >= 0 "
        "and friction hard; its duration is the reference's",
    )
    sim.add_argument(
        "--crouch",
        type=_angles,
        default=None,
        metavar="BETA,GAMMA,DELTA",
        help="initial ankle, knee, hip angles [rad]; the toe angle is solved to put the COM "
        "above the toe [default: 0.5,-2.0,1.4]",
    )
    for name, default, meaning in (
        ("c1", -1.2, "Eq. 9: knee acceleration = c1 x ankle's (com, zmp controllers)"),
        ("c2", 1.0, "Eq. 9: hip acceleration = c2 x ankle's (com, zmp controllers)"),
        ("C1", -1.2, "Eq. 15: knee acceleration = C1 x ankle's (com-zmp controller)"),
    ):
        sim.add_argument(
            f"--{name}", type=float, default=None, help=f"{meaning} [default: {default}]"
        )
    sim.add_argument("--dt", type=float, default=1e-3, help="time step [s] [default: 0.001]")
    sim.add_argument(
        "--jump-height",
        type=float,
        default=None,
        help="desired jump height, apex COM minus take-off COM [m]; an explicit height the "
        "actuators cannot give is an error naming the largest reachable [default: 0.35]",
    )
    sim.add_argument(
        "--pushoff-duration",
        type=float,
        default=None,
        help="push-off duration T [s] [default: 0.28]",
    )
    sim.add_argument(
        "--mu",
        type=float,
        default=None,
        help="Coulomb friction coefficient at the toe (physical contact) [default: 0.8]",
    )
    sim.add_argument(
        "--t-max",
        type=float,
        default=None,
        help="end of the run at the latest [s] [default: 3.0; 5.0 with --foot human]",
    )
    sim.add_argument(
        "--limits",
        action="store_true",
        help="push-off and landing as the inverse-dynamics QP with the toe's contact force and "
        "limits: torques within --effort-scale x the URDF efforts, joint ranges, a ground that "
        "only pushes, and in physical contact friction and no toe torque (needs --solver qp)",
    )
    sim.add_argument(
        "--effort-scale",
        type=float,
        default=None,
        metavar="S",
        help="with --limits: the factor on every URDF effort limit, in [0.001, 10] [default: 1.0]",
    )
    sim.add_argument(
        "--priorities",
        choices=("hard-soft", "strict", "weighted"),
        default=None,
        help="with --limits: the stance stack. hard-soft: balance hard, the COM height and the "
        "posture weighted below; strict: four levels (limits, balance, COM height, posture), "
        "none traded for a lower one; weighted: one level, all weighted [default: hard-soft]",
    )
    sim.add_argument(
        "--urdf", type=Path, default=None, help="robot URDF [default: urdf/jumper.urdf]"
    )
    sim.add_argument(
        "--out",
        type=_folder,
        default=Path("results/run"),
        help="output folder [default: results/run]",
    )
    sim.add_argument("--no-animation", action="store_true", help="skip animation.html")
    cmp_ = sub.add_parser("compare", help="run the three controllers in both contact modes")
    cmp_.add_argument(
        "--out", type=_folder, default=Path("results"), help="output folder [default: results]"
    )
    cmp_.add_argument("--solver", default="qp", choices=SOLVERS, help="[default: qp]")
    cmp_.add_argument("--no-animation", action="store_true", help="skip animation.html")
    swp = sub.add_parser(
        "sweep",
        help="many jumps over grids or seeded random samples of any simulate parameter, on "
        "local processes or a Dask cluster",
        description="Simulate every case of the product of the grids (and of the seeded random "
        "samples) and write DIR/sweep.csv (a row per case, written as it finishes), "
        "DIR/sweep.json and the maps DIR/sweep_*.png. Parameters: controller, solver, contact, "
        "priorities and every flat parameter (jump_height, mu, kp_x, limits, effort_scale, ...; "
        "model error: plant_mass_<segment>, plant_length_<segment>, plant_inertia_<segment> "
        "for foot, shank, thigh, trunk, and noise_q, noise_v, noise_seed).",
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
        "--samples", type=_positive_int, default=None, metavar="N", help="random samples"
    )
    swp.add_argument(
        "--seed",
        type=_whole_number("seed", 0, 2**63 - 1, "an integer >= 0"),
        default=0,
        help="seed of the random samples [default: 0]",
    )
    swp.add_argument(
        "--out", type=_folder, default=Path("results/sweep"), help="[default: results/sweep]"
    )
    swp.add_argument(
        "--workers",
        type=_positive_int,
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
        type=_port,
        metavar="N",
        default=None,
        help="HTTP port of the page on 127.0.0.1; 0 takes any free port "
        "[default: the first free port from 7000]",
    )
    view.add_argument(
        "--loops",
        type=_whole_number("count", 1, MAX_LOOPS, f"1..{MAX_LOOPS}"),
        metavar="N",
        default=None,
        help="stay up for this many plays of the jump, then stop [default: until Ctrl-C]",
    )
    from .optimal.cli import add_parser as add_optimize

    add_optimize(sub)
    bench = sub.add_parser(
        "bench",
        help="time the control step (closed form vs QP), a whole jump, peers, scaling and "
        "QP backends, side by side in one run",
    )
    bench.add_argument(
        "--quick", action="store_true", help="fewer states and repeats, dt = 1 ms only (< 1 min)"
    )
    bench.add_argument("--json", type=Path, default=None, help="also write the results here")
    bench.add_argument(
        "--peer-python",
        action="append",
        default=[],
        metavar="NAME=PATH",
        help="interpreter that has a peer installed (placo, tsid; each pins its own Pinocchio, "
        "so it lives in its own venv); also JUMPER_PLACO_PYTHON, JUMPER_TSID_PYTHON",
    )
    return parser


def _angles(text: str) -> tuple[float, float, float]:
    """``"0.5,-2.0,1.4"`` -> three angles [rad]."""
    try:
        values = tuple(float(x) for x in text.split(","))
    except ValueError:
        values = ()
    if len(values) != 3:
        raise argparse.ArgumentTypeError(
            f"invalid crouch {text!r}: expected three angles BETA,GAMMA,DELTA [rad]"
        )
    return values


def _whole_number(kind: str, lo: int, hi: float, expected: str):
    """An argparse type: a whole number in [lo, hi], else "invalid <kind> ...: expected ..."."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"invalid {kind} {text!r}: expected {expected}")
        return value

    return parse


_port = _whole_number("port", 0, 65535, "0..65535")
_positive_int = _whole_number("count", 1, math.inf, "1, 2, ...")


def _view(args) -> int:
    from .simulate import simulate
    from .viz import viewer

    if args.robot != "jumper":
        given = [f"--{n}" for n in ("controller", "solver", "contact", "csv") if getattr(args, n)]
        if given:
            raise _UsageError(f"{given[0]} is an option of the paper's jumper, not --robot")
        from .humanoid.jump import simulate_jump
        from .humanoid.reach import aim
        from .humanoid.view import serve_jump

        viewer.check_loops(args.loops)
        rise = 0.05 if args.jump_height is None else args.jump_height
        serve_jump(simulate_jump(args.robot, aim(args.robot, rise)), args.port, args.loops)
        return 0
    if args.jump_height is not None:
        raise _UsageError("--jump-height is an option of --robot talos|g1 in jumper view")
    if args.csv is not None:
        given = [f"--{n}" for n in ("controller", "solver", "contact") if getattr(args, n)]
        if given:
            raise _UsageError(f"--csv replays a file; {', '.join(given)} cannot be used with it")
        source = viewer.load_trajectory(args.csv)
    else:
        source = simulate(
            args.controller or "com-zmp", args.solver or "qp", args.contact or "ideal"
        )

    viewer.serve(source, port=args.port, loops=args.loops)  # SIGTERM stops it as Ctrl-C (main)
    return 0


class _UsageError(Exception):
    """A command that cannot run as asked: options that cannot go together, no source tree."""


def _simulate_humanoid(args) -> int:
    """``jumper simulate --robot talos|g1``: the humanoid's jump (sim.humanoid.jump)."""
    jumper_only = (
        ("--foot human", args.foot != "toe"),
        ("--controller", args.controller is not None),
        ("--controller-from", args.controller_from is not None),
        ("--reference", args.reference is not None),
        ("--contact physical", args.contact != "ideal"),
        ("--crouch", args.crouch is not None),
        ("--urdf", args.urdf is not None),
        ("--priorities", args.priorities is not None),
        ("--impact-joints", args.impact_joints is not None),
    )
    not_yet = (
        ("--dt", args.dt != 1e-3),
        ("--mu", args.mu is not None),
        ("--effort-scale", args.effort_scale is not None),
    )
    for options, why in (
        (
            jumper_only,
            "an option of the paper's jumper; --robot {robot} runs the humanoid's "
            "jump (its own soles, controller and limits)",
        ),
        (
            not_yet,
            "not an option of --robot {robot} yet (its jump is aimed at the rise asked "
            "with dt 1 ms, mu 0.7 and the URDF's efforts)",
        ),
    ):
        given = [flag for flag, value in options if value]
        if given:
            raise _UsageError(f"{given[0]} is {why.format(robot=args.robot)}")
    from .humanoid.jump import simulate_jump
    from .humanoid.outputs import write_jump
    from .humanoid.reach import aim
    from .outputs import HUMANOID_FILES, check_case_folder

    check_case_folder(args.out, HUMANOID_FILES)  # a file not jumper's: before the run
    rise = 0.05 if args.jump_height is None else args.jump_height
    asked = aim(args.robot, rise)  # above what the robot reaches: an error, nothing written
    run = simulate_jump(args.robot, asked, t_max=5.0 if args.t_max is None else args.t_max)
    write_jump(run, args.out, animation=not args.no_animation, requested=rise)
    print(
        f"{args.robot} jump: {run.status} ({run.reason}); COM rise {run.achieved_height:.4f} m "
        f"for {rise} m asked (the push-off profile aimed at {asked:.4f} m)"
    )
    print(f"files in {args.out.resolve()}")
    return 0


def _simulate(args) -> int:
    from .outputs import check_case_folder, prepare_out_dir, write_case
    from .simulate import simulate

    if args.robot != "jumper":
        return _simulate_humanoid(args)

    if args.reference is not None:
        return _simulate_reference(args)
    if args.effort_scale is not None and not args.limits:
        raise _UsageError("--effort-scale scales the limits of --limits: give --limits too")
    if args.priorities is not None and not args.limits:
        raise _UsageError("--priorities orders the tasks of --limits: give --limits too")
    if args.limits and args.solver != "qp":
        raise _UsageError("--limits are rows of the QP: they need --solver qp")
    if args.foot == "human":
        for flag, ok in (
            ("--contact physical", args.contact == "physical"),
            ("--limits", args.limits),
        ):
            if not ok:
                raise _UsageError(
                    f"--foot human stands on a toe and a heel of the contact QP: give {flag}"
                )
        if args.crouch is not None:
            raise _UsageError(
                "--crouch is the toe's start; --foot human starts flat-footed from "
                "human_knee and human_hip (the ankle solved)"
            )
    overrides = {"dt": args.dt}
    names = ("jump_height", "pushoff_duration", "mu", "t_max", "effort_scale", "crouch")
    for name in (*names, "c1", "c2", "C1", "impact_joints"):
        if getattr(args, name) is not None:
            overrides[name] = getattr(args, name)
    if args.limits:
        overrides["limits"] = True
    from .parameters import JumpParameters

    # a bad value or robot is an error before the output folder is touched
    params = JumpParameters(**overrides)
    if args.mu is not None and args.contact != "physical":
        raise _UsageError(
            f"--mu is the toe's friction in physical contact; with --contact {args.contact} "
            "nothing slides (add --contact physical)"
        )
    import wbc

    from .simulate import initial_crouch

    # the URDF checked (and cached for the run), the crouch in its joint ranges
    models = wbc.load_models(args.urdf)
    if args.foot == "human":
        from .human import flat_crouch

        flat_crouch(models, params.human.knee, params.human.hip)
    else:
        initial_crouch(models, params.crouch)
    controller = args.controller or "com-zmp"
    if args.controller_from is not None:
        from .custom import load_factory

        if args.controller is not None:
            raise _UsageError("--controller-from replaces --controller: give one of them")
        if args.limits:
            raise _UsageError("--controller-from runs without --limits (the paper's controllers)")
        controller = load_factory(args.controller_from)
    check_case_folder(args.out)  # a file jumper did not write stops the run before it starts
    existed = args.out.exists()
    out = prepare_out_dir(args.out)
    try:
        result = _run(simulate, controller, args, overrides)
    except BaseException:
        if not existed:  # a run that failed leaves no folder it made (empty: rmdir only)
            with contextlib.suppress(OSError):
                out.rmdir()
        raise
    write_case(result, out, animation=not args.no_animation)
    s = result.summary
    foot = " / human foot" if s.get("foot") == "human" else ""
    print(
        f"{s['controller']} / {s['contact']} / {s['solver']}{foot}: {s['status']} ({s['reason']})"
    )
    print(f"files in {out.resolve()}")
    return 0


def _simulate_reference(args) -> int:
    """``jumper simulate --reference CSV``: the push-off tracked, then flight and landing."""
    from .outputs import check_case_folder, prepare_out_dir, write_case
    from .simulate import simulate

    for flag, given in (
        ("--controller", args.controller is not None),
        ("--controller-from", args.controller_from is not None),
        ("--limits", args.limits),
        ("--foot human", args.foot == "human"),
        ("--solver", args.solver != "qp"),
        ("--priorities", args.priorities is not None),
        ("--jump-height", args.jump_height is not None),
        ("--pushoff-duration", args.pushoff_duration is not None),
        ("--crouch", args.crouch is not None),
    ):
        if given:
            raise _UsageError(
                f"--reference tracks its own push-off (its limits hard, from its crouch): drop "
                f"{flag}"
            )
    overrides = {"dt": args.dt}
    for name in ("mu", "t_max", "effort_scale"):
        if getattr(args, name) is not None:
            overrides[name] = getattr(args, name)
    from .trajectory import load_trajectory

    reference = load_trajectory(args.reference)  # a bad file before the folder is touched
    check_case_folder(args.out)
    existed = args.out.exists()
    out = prepare_out_dir(args.out)
    try:
        result = simulate(contact=args.contact, urdf=args.urdf, reference=reference, **overrides)
    except BaseException:
        if not existed:
            with contextlib.suppress(OSError):
                out.rmdir()
        raise
    write_case(result, out, animation=not args.no_animation)
    s = result.summary
    apex = s.get("apex_com_z")
    print(
        f"{args.reference} tracked ({s['contact']}): {s['status']} ({s['reason']})"
        + (f"; apex {apex:.3f} m" if apex is not None else "")
    )
    print(f"files in {out.resolve()}")
    return 0


def _run(simulate, controller, args, overrides):
    """``jumper simulate``'s run, with the options parsed."""
    return simulate(
        controller,
        args.solver,
        args.contact,
        urdf=args.urdf,
        # with --limits the torques are held within the limits by the QP: a height they cannot
        # give is jumped lower, not refused
        enforce_effort_limits=args.jump_height is not None and not args.limits,
        priorities=args.priorities or "hard-soft",
        foot=args.foot,
        **overrides,
    )


def _compare(args) -> int:
    from .outputs import (
        check_compare_folder,
        comparison_table,
        prepare_out_dir,
        write_case,
        write_comparison,
    )
    from .simulate import simulate
    from .viz import plots

    cases = [f"{controller}-{contact}" for controller in CONTROLLERS for contact in CONTACTS]
    check_compare_folder(args.out, cases)  # a file jumper did not write: before any run
    out = prepare_out_dir(args.out)
    results = {}
    for controller in CONTROLLERS:
        for contact in CONTACTS:
            case = out / f"{controller}-{contact}"
            prepare_out_dir(case)
            _check_signals()
            result = simulate(controller, args.solver, contact)
            _check_signals()
            write_case(result, case, animation=not args.no_animation)
            _check_signals()
            results[(controller, contact)] = result
            s = result.summary
            print(f"{controller:8s} {contact:9s} {s['status']:8s} {s['reason']}")
    fig = plots.side_by_side(results)
    try:
        write_comparison(comparison_table(results), fig, out)
    finally:
        plots.close(fig)
    print(f"files in {out.resolve()}")
    return 0


def _sweep(args) -> int:
    from .sweeps import STATUSES, parse_grid, parse_random, sweep

    if args.samples is not None and not args.random:
        raise _UsageError("--samples counts the samples of --random: give --random too")
    if args.random and args.samples is None:
        raise _UsageError("--random needs --samples N (how many samples to draw)")
    if args.workers is not None and args.scheduler is not None:
        raise _UsageError("--workers are local processes; with --scheduler the cluster's run")
    grids = dict()
    randoms = dict()
    for text in args.grid:
        name, values = parse_grid(text)
        if name in grids:
            raise _UsageError(f"--grid {name} is given twice")
        grids[name] = values
    for text in args.random:
        name, lo, hi = parse_random(text)
        if name in randoms or name in grids:
            raise _UsageError(f"{name} is swept twice")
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


def _bench_package():
    """Import ``benchmarks/jumper_bench`` from the source tree beside the package."""
    if not (BENCHMARKS_DIR / "jumper_bench" / "__init__.py").is_file():
        raise _UsageError(
            f"jumper bench needs a source checkout (git clone, then pip install -e .): "
            f"its benchmark is not installed with the package ({BENCHMARKS_DIR} not found)"
        )
    if str(BENCHMARKS_DIR) not in sys.path:
        sys.path.insert(0, str(BENCHMARKS_DIR))
    return importlib.import_module("jumper_bench")


def _optimize(args) -> int:
    from .optimal.cli import run

    return run(args)


def _bench(args) -> int:
    from .outputs import check_replaceable, write_text

    bench = _bench_package()
    peers = bench.parse_peer_pythons(args.peer_python)
    if args.json is not None:  # fail before the run, not after it
        if args.json.is_dir():
            raise OutputError(args.json, "is a folder, expected a file name for the JSON")
        check_replaceable(args.json)  # a device or a pipe is never replaced by the results
        try:
            args.json.parent.mkdir(parents=True, exist_ok=True)
            probe = tempfile.NamedTemporaryFile(dir=args.json.parent, prefix=".probe-")
            probe.close()  # a file can be made there (deleted on close)
        except OSError as exc:
            raise OutputError(args.json.parent, exc.strerror or str(exc)) from None
    result = bench.run(quick=args.quick, peer_pythons=peers, log=lambda m: print(m, flush=True))
    print(bench.table(result))
    if args.json is not None:
        try:
            write_text(json.dumps(result, indent=2) + "\n", args.json)
        except OSError as exc:
            raise OutputError(args.json, exc.strerror or str(exc)) from None
        print(f"results in {args.json.resolve()}")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``jumper`` console script."""
    from wbc.exceptions import JumperError

    args = _parser().parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)  # as given, for sweep.json
    commands = {
        "simulate": _simulate,
        "compare": _compare,
        "sweep": _sweep,
        "view": _view,
        "bench": _bench,
        "optimize": _optimize,
    }
    previous = _terminate_as_interrupt()
    hook = sys.unraisablehook
    sys.unraisablehook = _quiet_interrupts(hook)
    try:
        code = commands[args.command](args)
        _check_signals()  # one that a callback swallowed (below) still ends the run as asked
        return code
    except (JumperError, _UsageError) as exc:
        sys.stderr.write(f"jumper: error: {exc}\n")
        return 2
    except OSError as exc:  # any other I/O failure (a full disk, a name too long): one line
        where = f"{exc.filename}: " if exc.filename else ""
        reason = exc.strerror or str(exc)
        sys.stderr.write(f"jumper: error: {where}{reason}\n".replace("\n", " ").rstrip() + "\n")
        return 2
    except _Terminated:
        sys.stderr.write("jumper: terminated\n")
        return 128 + signal.SIGTERM
    except KeyboardInterrupt:
        sys.stderr.write("jumper: interrupted\n")
        return 130
    finally:
        sys.unraisablehook = hook
        if previous is not None:
            for signum, handler in previous.items():
                signal.signal(signum, handler)
        _RECEIVED.clear()


class _Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the program is, so that it cleans up as for Ctrl-C."""


_RECEIVED: list[int] = []
"""The signals received while a command runs. Python ignores an exception raised inside a
weakref callback or a ``__del__`` ("Exception ignored in ...": matplotlib's figures have such
callbacks), so a Ctrl-C that lands there would be lost; the commands check this list at their
safe points (:func:`_check_signals`) and end as interrupted."""


def _quiet_interrupts(hook):
    """An unraisable hook that keeps quiet about a swallowed interrupt.

    The interrupt is acted on at the next safe point (:func:`_check_signals`); anything else
    goes to ``hook``.
    """

    def quiet(unraisable):
        if isinstance(unraisable.exc_value, KeyboardInterrupt) and _RECEIVED:
            return
        hook(unraisable)

    return quiet


def _check_signals() -> None:
    """Raise the interrupt of a signal received and not yet acted on (swallowed)."""
    if _RECEIVED:
        signum = _RECEIVED[0]
        raise _Terminated if signum == signal.SIGTERM else KeyboardInterrupt


def _terminate_as_interrupt():
    """SIGINT raises KeyboardInterrupt and SIGTERM :class:`_Terminated` (main thread only).

    Both are recorded in :data:`_RECEIVED`. Returns the previous handlers.
    """
    if threading.current_thread() is not threading.main_thread():
        return None

    def interrupt(signum, frame):
        _RECEIVED.append(signum)
        raise _Terminated if signum == signal.SIGTERM else KeyboardInterrupt

    return {s: signal.signal(s, interrupt) for s in (signal.SIGINT, signal.SIGTERM)}


if __name__ == "__main__":
    raise SystemExit(main())
