"""The ``jumper`` command's launcher (``python -m jumper`` is the same command).

The library is :mod:`wbc` (control) and :mod:`sim` (simulation, outputs, the CLI in
:mod:`sim.cli`). This package imports nothing but the standard library, so that a Ctrl-C
while the library loads (numpy, Pinocchio, matplotlib: about half a second) ends the command
as one later does, in one line and exit code 130, not in an import's traceback.
"""

import sys


def main() -> int:
    """Load the CLI and run it; an interrupt before the CLI handles its own ends in one line."""
    try:
        from sim.cli import main as run

        return run()
    except KeyboardInterrupt:
        sys.stderr.write("jumper: interrupted\n")
        return 130
