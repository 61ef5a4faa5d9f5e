"""``jumper compare``: the paper's three controllers in both contact modes, side by side."""

from __future__ import annotations

from pathlib import Path

from ..schema import Status
from ..toe.controllers import CONTACTS, CONTROLLERS, SOLVERS
from .common import (
    folder_name,
)
from .signals import check_signals

STATUS_WIDTH = max(len(status) for status in Status)
"""The status column's width in compare's lines (the longest status, ``limits_infeasible``)."""


def add_parser(sub) -> None:
    """The command's options."""
    cmp_ = sub.add_parser("compare", help="run the three controllers in both contact modes")
    cmp_.add_argument(
        "--out", type=folder_name, default=Path("results"), help="output folder [default: results]"
    )
    cmp_.add_argument("--solver", default="qp", choices=SOLVERS, help="[default: qp]")
    cmp_.add_argument("--no-animation", action="store_true", help="skip animation.html")


def run(args) -> int:
    """Run the six cases, write their folders and ``comparison.md``, print the table."""
    from ..outputs import (
        check_compare_folder,
        comparison_table,
        prepare_out_dir,
        write_case,
        write_comparison,
    )
    from ..simulator import simulate
    from ..viz import plots

    cases = [f"{controller}-{contact}" for controller in CONTROLLERS for contact in CONTACTS]
    check_compare_folder(args.out, cases)  # a file jumper did not write: before any run
    out = prepare_out_dir(args.out)
    results = {}
    for controller in CONTROLLERS:
        for contact in CONTACTS:
            case = out / f"{controller}-{contact}"
            prepare_out_dir(case)
            check_signals()
            result = simulate(controller, args.solver, contact)
            check_signals()
            write_case(result, case, animation=not args.no_animation)
            check_signals()
            results[(controller, contact)] = result
            s = result.summary
            print(f"{controller:8s} {contact:9s} {s['status']:{STATUS_WIDTH}s} {s['reason']}")
    fig = plots.side_by_side(results)
    try:
        write_comparison(comparison_table(results), fig, out)
    finally:
        plots.close(fig)
    print(f"files in {out.resolve()}")
    return 0
