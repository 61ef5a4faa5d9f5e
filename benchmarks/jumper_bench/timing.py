"""Timing helpers: interleaved repeats, medians and IQRs, the backend switch, the machine."""

from __future__ import annotations

import contextlib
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


@contextlib.contextmanager
def backend_env(name: str | None):
    """``JUMPER_BACKEND=name`` inside the block (nothing when ``name`` is None)."""
    if name is None:
        yield
        return
    before = os.environ.get("JUMPER_BACKEND")
    os.environ["JUMPER_BACKEND"] = name
    try:
        yield
    finally:
        if before is None:
            del os.environ["JUMPER_BACKEND"]
        else:
            os.environ["JUMPER_BACKEND"] = before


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
