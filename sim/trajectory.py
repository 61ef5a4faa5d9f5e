"""``trajectory.csv`` read back: the reader of :mod:`sim.schema` (the writer is in outputs).

:func:`load_trajectory` reads a file that :func:`sim.outputs.write_csv` wrote back into a
:class:`~sim.result.JumpResult` with the same columns and values (bit for bit), checking it
against the schema.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import stat
from pathlib import Path

import numpy as np

from .exceptions import InvalidParameter, TrajectoryFileError
from .human.foot import SUPPORTS
from .result import JumpResult
from .schema import PHASE_NAMES, Q_COLUMNS, REQUIRED_COLUMNS, Phase

MAX_TRAJECTORY_BYTES = 256 * 2**20
"""The largest ``trajectory.csv`` read [bytes]: a 3 s jump at dt = 0.25 ms is ~6 MB."""

MAX_TRAJECTORY_SPAN = 3600.0
"""The longest time a trajectory may span [s]: a jump lasts seconds; its replay is sampled at
the viewer's frame rate, so a span of 1e9 s would be 3e10 frames."""


def load_trajectory(path: str | os.PathLike) -> JumpResult:
    """Read a ``trajectory.csv`` written by :func:`sim.outputs.write_csv` back into a result.

    Floats are read at full precision (``write_csv`` writes the shortest round-tripping repr),
    ``phase`` as a :class:`~sim.schema.Phase`, ``nan`` is allowed (the ZMP in flight). The
    summary is the ``summary.json`` beside the file when there is one, else empty.

    Args:
        path: the CSV file, or a folder holding ``trajectory.csv``.

    Raises:
        TrajectoryFileError: the file is missing or unreadable, lacks a required column (``t``,
            ``phase``, ``q_xF ... q_delta``), has a row of the wrong length, a value that is not
            a number, a time or coordinate ``q_*`` that is not finite (nan or inf), an unknown
            phase, no rows, or times that go backwards; or it is not a regular file (a device,
            a FIFO: refused before it is opened), is larger than :data:`MAX_TRAJECTORY_BYTES`
            or spans more than :data:`MAX_TRAJECTORY_SPAN`.
    """
    if not isinstance(path, str | os.PathLike):
        raise InvalidParameter("path", path, "a path (str or os.PathLike)")
    path = Path(path)
    if "\x00" in str(path):  # the OS refuses it with a bare ValueError
        raise TrajectoryFileError(path, "its path holds a NUL byte")
    if path.is_dir():
        path = path / "trajectory.csv"
    try:
        info = os.stat(path)  # before opening: a FIFO without a writer would block the open
        if not stat.S_ISREG(info.st_mode):
            raise TrajectoryFileError(path, "not a regular file (a device, FIFO or socket)")
        if info.st_size > MAX_TRAJECTORY_BYTES:
            raise TrajectoryFileError(path, _too_large(info.st_size))
        with open(path, newline="", encoding="utf-8") as handle:
            text = handle.read(MAX_TRAJECTORY_BYTES + 1)  # bounded, should the file grow
        if len(text) > MAX_TRAJECTORY_BYTES:
            raise TrajectoryFileError(path, _too_large(len(text)))
        table = list(csv.reader(io.StringIO(text, newline="")))
    except (OSError, UnicodeDecodeError) as exc:
        problem = getattr(exc, "strerror", None) or str(exc)
        raise TrajectoryFileError(path, f"cannot be read ({problem})") from None
    except csv.Error as exc:
        raise TrajectoryFileError(path, f"not a CSV file ({exc})") from None
    if not table:
        raise TrajectoryFileError(path, "empty (no header)")
    columns = table[0]
    missing = [c for c in REQUIRED_COLUMNS if c not in columns]
    if missing:
        raise TrajectoryFileError(path, f"missing column(s) {', '.join(missing)}", line=1)
    phase_index = columns.index("phase")
    # the time and the coordinates the viewer places the links from: never nan or inf (a NaN
    # position ended in numpy's "Eigenvalues did not converge" traceback in view --csv)
    finite = {columns.index(name) for name in ("t", *Q_COLUMNS)}
    support_index = columns.index("support") if "support" in columns else -1  # --foot human
    rows = []
    for line, raw in enumerate(table[1:], start=2):
        if not raw:
            continue
        if len(raw) != len(columns):
            raise TrajectoryFileError(
                path, f"{len(raw)} values for {len(columns)} columns", line=line
            )
        row: list = []
        for i, (name, text) in enumerate(zip(columns, raw, strict=True)):
            if i == phase_index:
                if text not in PHASE_NAMES:
                    raise TrajectoryFileError(
                        path, f"unknown phase {text!r}; valid: {', '.join(PHASE_NAMES)}", line=line
                    )
                row.append(Phase(text))
                continue
            if i == support_index:
                if text not in SUPPORTS:
                    raise TrajectoryFileError(
                        path, f"unknown support {text!r}; valid: {', '.join(SUPPORTS)}", line=line
                    )
                row.append(text)
                continue
            try:
                value = float(text)
            except ValueError:
                raise TrajectoryFileError(
                    path, f"{name} = {text!r} is not a number", line=line
                ) from None
            if i in finite and not math.isfinite(value):
                raise TrajectoryFileError(
                    path, f"{name} = {text!r}: expected a finite number", line=line
                )
            row.append(value)
        rows.append(row)
    if not rows:
        raise TrajectoryFileError(path, "no rows")
    result = JumpResult(columns=columns, rows=rows, summary=_sibling_summary(path))
    t = result.column("t")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
        raise TrajectoryFileError(path, "column t must be finite and non-decreasing")
    if t[-1] - t[0] > MAX_TRAJECTORY_SPAN:
        raise TrajectoryFileError(
            path,
            f"spans {t[-1] - t[0]:.6g} s; a trajectory spans at most {MAX_TRAJECTORY_SPAN:g} s",
        )
    return result


def _too_large(size: int) -> str:
    limit = MAX_TRAJECTORY_BYTES / 2**20
    return f"{size / 2**20:.1f} MiB or more; a trajectory.csv is at most {limit:g} MiB"


def _sibling_summary(csv_path: Path) -> dict:
    summary = csv_path.with_name("summary.json")
    if not summary.is_file():
        return {}
    try:
        info = json.loads(summary.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise TrajectoryFileError(summary, f"cannot be read ({exc})") from None
    # the viewer reads it as an object (a list or a string ended in an AttributeError traceback)
    if not isinstance(info, dict):
        raise TrajectoryFileError(
            summary, f"a JSON {_json_kind(info)}, expected an object (jumper's summary.json)"
        )
    parameters = info.get("parameters")
    if parameters is not None and not isinstance(parameters, dict):
        raise TrajectoryFileError(
            summary, f"its parameters are a JSON {_json_kind(parameters)}, expected an object"
        )
    return info


def _json_kind(value) -> str:
    """The JSON name of a parsed value's type."""
    kinds = ((bool, "boolean"), (str, "string"), (list, "array"), (int | float, "number"))
    return next((name for kind, name in kinds if isinstance(value, kind)), "null")
