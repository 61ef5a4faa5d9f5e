"""Timing helpers: interleaved repeats, medians and IQRs, the Python references, the machine."""

from __future__ import annotations

import contextlib
import importlib
import os
import platform
import time
from collections.abc import Callable
from importlib import metadata
from pathlib import Path

import numpy as np

SEED = 20261213


def stats(samples: list[float]) -> dict:
    """Median, interquartile range, minimum and count of ``samples``."""
    a = np.asarray(samples, dtype=float)
    q1, med, q3 = np.percentile(a, [25, 50, 75])
    return {"median": float(med), "iqr": [float(q1), float(q3)], "min": float(a.min()), "n": a.size}


def interleaved(candidates: dict[str, Callable[[], int]], repeats: int) -> dict[str, dict]:
    """Time each candidate ``repeats`` times in rotating order; µs per item (median, IQR).

    A candidate runs its inner loop and returns how many items it processed.
    """
    names = list(candidates)
    samples: dict[str, list[float]] = {n: [] for n in names}
    for r in range(repeats):
        for k in range(len(names)):
            name = names[(r + k) % len(names)]
            start = time.perf_counter()
            count = candidates[name]()
            samples[name].append((time.perf_counter() - start) / count * 1e6)
    return {n: stats(s) for n, s in samples.items()}


CHECKOUT = Path(__file__).resolve().parent.parent.parent
"""The source checkout the benchmark runs from (``tests/reference`` is there, not installed)."""


def reference(module: str | None = None):
    """``tests.reference`` (or its submodule ``module``): the Python references of the engine,
    imported from the checkout.

    Not the engine: the unoptimized numpy and ProxSuite-Python versions of its steps, kept for
    the tests; timed here beside the engine to show what the engine buys.
    """
    from sim.cli.bench import import_package

    import_package(CHECKOUT, "tests")  # the checkout's tests package, not sys.path
    return importlib.import_module("tests.reference" + (f".{module}" if module else ""))


class _Patches:
    """The ``setattr``/undo part of pytest's ``monkeypatch``, for :func:`on_references`."""

    def __init__(self):
        self._undo: list[tuple[object, str, object]] = []

    def setattr(self, target, name: str, value) -> None:
        self._undo.append((target, name, getattr(target, name)))
        setattr(target, name, value)

    def undo(self) -> None:
        while self._undo:
            target, name, value = self._undo.pop()
            setattr(target, name, value)


@contextlib.contextmanager
def on_references():
    """Inside the block, every controller, integrator and flight control built runs on the
    Python references (``tests.reference.use_reference``), not on the engine."""
    patches = _Patches()
    reference().use_reference(patches)
    try:
        yield
    finally:
        patches.undo()


def machine() -> dict:
    """nproc, CPU model, Python and the versions of the packages that are timed."""
    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    dists = ("pin", "proxsuite", "numpy", "example-robot-data", "qpsolvers", "daqp", "quadprog")
    versions = {dist: _version(dist) for dist in (*dists, "osqp")}
    return {
        "nproc": os.cpu_count(),
        "cpu": cpu,
        "python": platform.python_version(),
        "platform": platform.platform(),
        "packages": versions,
    }


def _version(dist: str) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None
