"""The ``jumper`` command line: simulate, compare, sweep, view, bench and optimize.

``simulate`` runs one jump, ``compare`` the paper's three controllers in both contact modes,
``sweep`` many jumps over grids or random samples of their parameters (:mod:`sim.sweeps`),
``view`` replays a jump in a meshcat viewer on 127.0.0.1, ``bench`` prints the timings of
``docs/performance.md`` and writes them as JSON (from a source checkout: the benchmark is
``benchmarks/jumper_bench``, beside the package, not installed with it).

User errors print one line on stderr and exit with code 2 (no traceback).
"""

from __future__ import annotations

import signal
import sys

from . import bench, compare, simulate, sweep, view
from .common import Parser, UsageError
from .signals import (
    RECEIVED,
    Terminated,
    check_signals,
    quiet_interrupts,
    terminate_as_interrupt,
)


def _commands() -> dict:
    """Each command's module, in ``--help``'s order: ``add_parser(sub)`` and ``run(args)``.

    ``optimize``'s is :mod:`sim.optimal.cli`, imported here (it brings Crocoddyl).
    """
    from ..optimal import cli as optimize

    return {
        "simulate": simulate,
        "compare": compare,
        "sweep": sweep,
        "view": view,
        "optimize": optimize,
        "bench": bench,
    }


def _parser(commands: dict) -> Parser:
    parser = Parser(
        prog="jumper",
        description="Simulate the vertical jump of the four-segment jumper robot "
        "(Eq. 11, 14, 17 of 'Stability Control of Human Inspired Jumping Robot').",
    )
    parser.add_argument(
        "-v",
        "--verbose",
        action="count",
        default=0,
        help="log to stderr what the run does: -v each run's end, -vv each phase and sweep case",
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for command in commands.values():
        command.add_parser(sub)
    return parser


def _verbose(level: int):
    """``-v``: the ``jumper.*`` loggers to stderr (INFO; ``-vv`` DEBUG); returns the undo."""
    import logging

    if not level:
        return lambda: None
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("jumper: %(name)s: %(message)s"))
    logger = logging.getLogger("jumper")
    before = logger.level
    logger.addHandler(handler)
    logger.setLevel(logging.INFO if level == 1 else logging.DEBUG)

    def undo() -> None:
        logger.removeHandler(handler)
        logger.setLevel(before)

    return undo


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``jumper`` console script."""
    from wbc.exceptions import JumperError

    commands = _commands()
    args = _parser(commands).parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)  # as given, for sweep.json
    verbose = _verbose(args.verbose)
    previous = terminate_as_interrupt()
    hook = sys.unraisablehook
    sys.unraisablehook = quiet_interrupts(hook)
    try:
        code = commands[args.command].run(args)
        check_signals()  # one that a callback swallowed (below) still ends the run as asked
        return code
    except (JumperError, UsageError) as exc:
        sys.stderr.write(f"jumper: error: {exc}\n")
        return 2
    except OSError as exc:  # any other I/O failure (a full disk, a name too long): one line
        where = f"{exc.filename}: " if exc.filename else ""
        reason = exc.strerror or str(exc)
        sys.stderr.write(f"jumper: error: {where}{reason}\n".replace("\n", " ").rstrip() + "\n")
        return 2
    except Terminated:
        sys.stderr.write("jumper: terminated\n")
        return 128 + signal.SIGTERM
    except KeyboardInterrupt:
        sys.stderr.write("jumper: interrupted\n")
        return 130
    finally:
        verbose()
        sys.unraisablehook = hook
        if previous is not None:
            for signum, handler in previous.items():
                signal.signal(signum, handler)
        RECEIVED.clear()
