"""``jumper bench``: the timings of ``docs/performance.md``, from a source checkout."""

from __future__ import annotations

import importlib
import importlib.util
import json
import sys
import tempfile
from pathlib import Path

from ..exceptions import OutputError
from .common import (
    UsageError,
)

BENCHMARKS_DIR = Path(__file__).resolve().parents[2] / "benchmarks"
"""The source tree's ``benchmarks`` folder, where ``jumper bench`` finds its package."""


def add_parser(sub) -> None:
    """The command's options."""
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


def _bench_package():
    """Import ``benchmarks/jumper_bench`` from the source tree beside the package."""
    if not (BENCHMARKS_DIR / "jumper_bench" / "__init__.py").is_file():
        raise UsageError(
            f"jumper bench needs a source checkout (git clone, then pip install -e .): "
            f"its benchmark is not installed with the package ({BENCHMARKS_DIR} not found)"
        )
    return import_package(BENCHMARKS_DIR, "jumper_bench")


def import_package(folder: Path, name: str):
    """The package ``folder/name`` imported as ``name``, without adding ``folder`` to sys.path.

    Its own modules import as usual (``name.x``, relative imports); nothing else in ``folder``
    becomes importable. Already imported: that module.
    """
    if name in sys.modules:
        return sys.modules[name]
    init = folder / name / "__init__.py"
    spec = importlib.util.spec_from_file_location(
        name, init, submodule_search_locations=[str(init.parent)]
    )
    if spec is None or spec.loader is None:
        raise UsageError(f"{init} cannot be imported")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[name]
        raise
    return module


def run(args) -> int:
    """Time the benchmark (``jumper_bench`` from the source tree), print and write it."""
    from ..outputs import check_replaceable, write_text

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
