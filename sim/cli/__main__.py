"""``python -m sim.cli``: the ``jumper`` command."""

from . import main

raise SystemExit(main())
