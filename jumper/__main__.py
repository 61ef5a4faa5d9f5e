"""``python -m jumper``: the ``jumper`` command."""

from . import main

raise SystemExit(main())
