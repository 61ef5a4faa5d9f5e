"""Parameter sweeps: many jumps over a grid or seeded random samples, on local processes or Dask.

A sweep is the product of its grids (each a parameter and its values, the first grid outermost)
with its seeded random samples (each sample a value of every ``random`` parameter, drawn
uniformly in its range; the same samples at every grid point). Any parameter of ``jumper
simulate`` is a sweep parameter (:data:`PARAMETERS`): the choices (controller, solver,
contact, priorities), every flat parameter of :class:`~sim.parameters.JumpParameters`, and
with them the model error, the plant's segment factors ``plant_<mass|length|inertia>_<segment>``
and the sensor noise ``noise_q``, ``noise_v``, ``noise_seed`` (:mod:`sim.model_error`).

Each case is one simulation (:func:`run_case`, the whole jump); a case that fails or raises is
a row with status ``error`` and the exception in ``reason``, and the sweep goes on. The cases
run in local worker processes (all cores by default) or, with ``scheduler``, on a Dask
distributed cluster; each case is deterministic (its noise seeded), so both give the same rows
bit for bit.

Outputs (``out``): ``sweep.csv`` (a row per case: ``case``, the swept parameters, ``status``,
``reason``, the summary's numbers of :data:`SUMMARY_COLUMNS`), appended a whole row at a time
as each case finishes and rewritten in case order at the end; ``sweep.json`` (the command,
versions, the sweep's definition and its counts); the maps ``sweep_status.png`` and
``sweep_jump_height.png``; with ``keep_runs`` each case's own files in ``runs/case-NNNNN/``.
``resume`` runs only the cases not yet in ``sweep.csv`` and ends with the file an uninterrupted
sweep writes.
"""

from __future__ import annotations

import contextlib
import csv
import io
import itertools
import json
import math
import os
import platform
import re
import sys
import time
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .cases import SUMMARY_COLUMNS, backend_in_use, format_cell, run_case  # noqa: F401 (API)
from .controllers import CONTACTS, CONTROLLERS, SOLVERS
from .exceptions import InvalidParameter, OutputError, SweepError
from .executors import WORKERS_PER_CORE, DaskExecutor, LocalExecutor  # noqa: F401 (API)
from .limit_controllers import PRIORITIES
from .parameters import FLAT, JumpParameters

CHOICES: dict[str, tuple[str, ...]] = {
    "controller": CONTROLLERS,
    "solver": SOLVERS,
    "contact": CONTACTS,
    "priorities": PRIORITIES,
    "impact_joints": ("locked", "free"),
}
"""The sweep parameters whose values are names."""

INTEGERS = ("substeps", "stance_substeps", "noise_seed")
BOOLEANS = ("limits",)
PROFILE = ("jump_height", "pushoff_duration", "stroke")
"""The profile's parameters: a value is checked with the others of its case (a height the
stroke and duration cannot give is that case's error, not the sweep's)."""

PARAMETERS: tuple[str, ...] = (
    "controller",
    "solver",
    "contact",
    "priorities",
    *(name for name in FLAT if name != "crouch"),
)
"""Every sweep parameter (the crouch, three angles, is not one)."""

STATUSES = ("landed", "fallen", "slipped", "timed_out", "error")
MAX_CASES = 100_000
"""The most cases a sweep runs (grid points times samples): a case is a whole jump (0.5-5 s on
a core), so 100k are days of a workstation; above, the sweep is refused before anything is
built (a billion samples ran out of memory after 41 s, a 1000 x 1000 grid grew to 2.6 GB)."""
MAPS = ("sweep_status.png", "sweep_jump_height.png")
FILES = ("sweep.csv", "sweep.json", *MAPS)
SWEEP_KEYS = {"command", "sweep", "cases", "complete"}
"""Keys of every ``sweep.json`` jumper writes: a JSON object with them reads as jumper's (and
its ``files`` records the SHA-256 of the maps: a map is replaced only where it still has it)."""


# -- the sweep's definition ------------------------------------------------------------------
def parse_value(name: str, text) -> object:
    """A sweep parameter's value from its text (or a Python value), checked on its own.

    Raises:
        SweepError: an unknown parameter, or a value that does not parse as the parameter's
            kind.
        InvalidParameter: a value out of the parameter's range.
    """
    if name not in PARAMETERS:
        raise SweepError(f"unknown parameter {name!r}; sweep parameters: {', '.join(PARAMETERS)}")
    raw = text.strip() if isinstance(text, str) else text
    if name in CHOICES:
        if raw not in CHOICES[name]:
            raise SweepError(f"{name}={raw!r}: expected one of {', '.join(CHOICES[name])}")
        return raw
    if name in BOOLEANS:
        if isinstance(raw, bool):
            return raw
        if isinstance(raw, str) and raw.lower() in ("true", "false"):
            return raw.lower() == "true"
        raise SweepError(f"{name}={raw!r}: expected true or false")
    try:
        if name in INTEGERS:
            if isinstance(raw, float) or isinstance(raw, bool):
                raise ValueError
            value = int(raw)
        else:
            if isinstance(raw, bool):
                raise ValueError
            value = float(raw)
    except (TypeError, ValueError):
        kind = "an integer" if name in INTEGERS else "a number"
        raise SweepError(f"{name}={raw!r}: expected {kind}") from None
    if name in PROFILE:
        if not (math.isfinite(value) and value > 0):
            raise InvalidParameter(name, value, "a finite value > 0")
    else:
        JumpParameters(**{name: value})  # the parameter's own range
    return value


def parse_grid(text: str) -> tuple[str, tuple]:
    """``"NAME=V1,V2,..."`` -> ``(NAME, (V1, V2, ...))``, each value parsed and checked."""
    name, equals, values = text.partition("=")
    name = name.strip()
    if not equals or not name:
        raise SweepError(f"--grid {text!r}: expected NAME=V1,V2,...")
    items = [v for v in values.split(",")]
    if not values.strip() or any(not v.strip() for v in items):
        raise SweepError(f"--grid {text!r}: expected NAME=V1,V2,... (an empty value)")
    return name, tuple(parse_value(name, v) for v in items)


def parse_random(text: str) -> tuple[str, float, float]:
    """``"NAME=LO:HI"`` -> ``(NAME, LO, HI)`` for a real-valued parameter, LO < HI."""
    name, equals, bounds = text.partition("=")
    name = name.strip()
    lo_text, colon, hi_text = bounds.partition(":")
    if not equals or not colon or not name:
        raise SweepError(f"--random {text!r}: expected NAME=LO:HI")
    return (name, *_random_range(name, lo_text, hi_text))


def _random_range(name: str, lo, hi) -> tuple[float, float]:
    if name in CHOICES or name in BOOLEANS or name in INTEGERS:
        raise SweepError(f"random {name}: not a real-valued parameter (sweep it with a grid)")
    lo, hi = parse_value(name, lo), parse_value(name, hi)
    if not lo < hi:
        raise SweepError(f"random {name}={lo}:{hi}: expected LO < HI")
    return lo, hi


@dataclass(frozen=True)
class SweepSpec:
    """What a sweep runs: its grids, its random parameters, the samples and their seed.

    Build it with :meth:`build`, which checks every parameter and value.
    """

    grids: tuple[tuple[str, tuple], ...] = ()
    randoms: tuple[tuple[str, float, float], ...] = ()
    samples: int = 0
    seed: int = 0

    @classmethod
    def build(cls, grid=None, random=None, samples: int = 0, seed: int = 0) -> SweepSpec:
        """Check and build a sweep.

        Args:
            grid: parameter -> values (a dict, or pairs); the first is the outermost loop.
            random: parameter -> ``(lo, hi)``, sampled uniformly ``samples`` times.
            samples: the number of random samples (needs ``random``; > 0 with it).
            seed: the random samples' seed (an integer >= 0).

        Raises:
            SweepError: nothing to sweep, a parameter twice, an empty grid, samples without
                random parameters (or none with them), a bad seed.
            InvalidParameter: a value out of its parameter's range.
        """
        grids = []
        for label, given in (("grid", grid), ("random", random)):
            if given is not None and not isinstance(given, Mapping | list | tuple):
                raise SweepError(f"{label} {given!r}: expected a mapping parameter -> values")
        try:
            grid, random = dict(grid or {}), dict(random or {})
        except (TypeError, ValueError):
            raise SweepError(
                f"grid {grid!r} or random {random!r}: expected a mapping parameter -> values"
            ) from None
        for name, bounds in random.items():
            pair = () if isinstance(bounds, str) or not isinstance(bounds, Iterable) else bounds
            random[name] = pair = tuple(pair)
            if len(pair) != 2:
                raise SweepError(f"random {name}={bounds!r}: expected a pair (LO, HI)")
        for name, values in grid.items():
            if isinstance(values, str) or not isinstance(values, Iterable):
                values = (values,)  # one value: a fixed parameter
            values = tuple(values)
            if not values:
                raise SweepError(f"grid {name}: no values")
            grids.append((name, tuple(parse_value(name, v) for v in values)))
        randoms = [(name, *_random_range(name, *bounds)) for name, bounds in random.items()]
        names = [g[0] for g in grids] + [r[0] for r in randoms]
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise SweepError(f"parameter {twice[0]!r} is swept twice")
        if not names:
            raise SweepError("nothing to sweep: give a grid or random parameters")
        if isinstance(samples, bool) or not isinstance(samples, int) or samples < 0:
            raise SweepError(f"samples {samples!r}: expected an integer >= 1")
        if randoms and samples < 1:
            raise SweepError(f"samples {samples}: expected an integer >= 1 with random parameters")
        if samples and not randoms:
            raise SweepError(f"samples {samples}: no random parameter to sample (give random)")
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise SweepError(f"seed {seed!r}: expected an integer >= 0")
        if samples > MAX_CASES:
            raise SweepError(f"samples {samples}: expected at most {MAX_CASES}")
        total = math.prod(len(values) for _, values in grids) * max(samples, 1)
        if total > MAX_CASES:
            sizes = " x ".join(str(len(v)) for _, v in grids) + (f" x {samples}" if samples else "")
            raise SweepError(
                f"{total} cases ({sizes.removeprefix(' x ')}): a sweep runs at most {MAX_CASES}"
            )
        return cls(tuple(grids), tuple(randoms), samples, seed)

    @property
    def names(self) -> list[str]:
        """The swept parameters, grids first: the columns after ``case``."""
        return [g[0] for g in self.grids] + [r[0] for r in self.randoms]

    @property
    def columns(self) -> list[str]:
        """The columns of ``sweep.csv``."""
        return ["case", *self.names, "status", "reason", *SUMMARY_COLUMNS]

    def cases(self) -> list[dict]:
        """Every case's parameters, in case order."""
        rng = np.random.default_rng(self.seed)
        samples = [
            {name: float(rng.uniform(lo, hi)) for name, lo, hi in self.randoms}
            for _ in range(self.samples)
        ] or [{}]
        points = itertools.product(*(values for _, values in self.grids))
        grid_names = [g[0] for g in self.grids]
        return [
            {**dict(zip(grid_names, point, strict=True)), **sample}
            for point in points
            for sample in samples
        ]

    def to_json(self) -> dict:
        """The definition as ``sweep.json`` holds it (and ``--resume`` checks)."""
        return {
            "grids": {name: [format_cell(v) for v in values] for name, values in self.grids},
            "random": {name: [lo, hi] for name, lo, hi in self.randoms},
            "samples": self.samples,
            "seed": self.seed,
        }


# -- the files -------------------------------------------------------------------------------
def _read_rows(path: Path, columns: list[str]) -> list[list[str]]:
    """The whole rows of an existing ``sweep.csv`` (a torn last line is dropped).

    Raises:
        SweepError: its header is not this sweep's.
    """
    try:
        text = path.read_text()
    except UnicodeDecodeError:
        raise SweepError(f"{path}: not a sweep.csv (not UTF-8 text); cannot --resume") from None
    if text and not text.endswith("\n"):  # the last row was being written: not whole
        text = text[: text.rfind("\n") + 1]
    reader = csv.reader(io.StringIO(text))
    rows = []
    for row in reader:  # a cell holds no newline (the reasons' are replaced): a row, a line
        if rows and len(row) != len(columns):  # torn rows are only ever the last (cut above)
            raise SweepError(
                f"{path}, line {reader.line_num}: {len(row)} cells for {len(columns)} columns; "
                "not a row this sweep wrote, cannot --resume"
            )
        rows.append(row)
    if not rows or rows[0] != columns:
        found = ",".join(rows[0]) if rows else "nothing"
        raise SweepError(
            f"{path}: its columns ({found}) are not this sweep's ({','.join(columns)}): "
            "another sweep's file (a new --out, or the same command to --resume)"
        )
    return rows[1:]


def _csv_line(row: list[str]) -> str:
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerow(row)
    return buffer.getvalue()


def _versions() -> dict:
    import importlib.metadata as metadata

    versions = {"python": platform.python_version()}
    for package in ("jumper", "pin", "proxsuite", "numpy", "dask", "distributed"):
        with contextlib.suppress(metadata.PackageNotFoundError):
            versions[package] = metadata.version(package)
    return versions


class _Files:
    """``sweep.csv`` appended row by row, ``sweep.json`` rewritten whole, in one folder."""

    def __init__(self, out: Path, spec: SweepSpec, resume: bool, command, kept=()):
        from .outputs import check_replaceable

        self.out, self.spec, self.command = out, spec, command
        self.csv = out / "sweep.csv"
        self.json = out / "sweep.json"
        for path in (self.csv, self.json):
            check_replaceable(path)
        self.done: list[list[str]] = []
        self.recorded_backend = None
        if self.csv.exists() and not resume:
            raise SweepError(
                f"{self.csv} exists: --resume completes that sweep, or give another --out"
            )
        self.maps = self._check_owned(kept)
        if resume and self.csv.exists():
            self._check_json()
            self.done = _read_rows(self.csv, spec.columns)
            cases = spec.cases()
            seen: dict[str, int] = {}
            for line, row in enumerate(self.done, start=2):
                self._check_row(row, cases, line, seen)

    def _check_owned(self, kept) -> dict[str, str]:
        """Stop, touching nothing, where the sweep would replace a file jumper did not write.

        ``sweep.json`` must read as a sweep's, each map be the one its record names, each
        case folder of ``kept`` (``runs/case-NNNNN`` to write) hold only jumper's case files.
        Returns the record of the maps still as written (kept until the new maps replace them).
        """
        from . import outputs

        info = None
        if self.json.exists() or self.json.is_symlink():
            info = outputs._read_json(self.json, SWEEP_KEYS)
            if info is None or self.json.is_symlink():
                outputs.check_owned(self.out, ["sweep.json"], set())
        record = {k: v for k, v in outputs._record(info).items() if k in MAPS}
        proven = outputs._proven(self.out, record)
        outputs.check_owned(self.out, MAPS, proven)
        for folder in kept:
            outputs.check_case_folder(folder)
        return {k: sorted(v) for k, v in record.items() if k in proven}

    def _check_json(self) -> None:
        try:
            info = json.loads(self.json.read_text())
            recorded = info["sweep"]
            self.recorded_backend = info.get("backend")
        except (OSError, ValueError, KeyError, TypeError):
            raise SweepError(f"{self.json}: missing or unreadable; cannot --resume") from None
        if recorded != json.loads(json.dumps(self.spec.to_json())):
            raise SweepError(
                f"{self.json}: another sweep ({json.dumps(recorded)}); --resume needs the same "
                "grids, random parameters, samples and seed"
            )

    def _check_row(self, row: list[str], cases: list[dict], line: int, seen: dict) -> None:
        """A row as this sweep writes it: its case once, in range, its parameters, a status.

        ``line`` is the row's line in the file (the header is line 1); ``seen`` maps each case
        checked to its line. A tampered file was accepted: a duplicated row or a case -1 (read
        as the last one by Python's indexing) made "41 cases: 41 landed" of a 40-case sweep.
        """
        names = self.spec.names
        where = f"{self.csv}, line {line}"
        # the index as format_cell writes it: ASCII digits, no sign, no leading zero, in range
        if not re.fullmatch(r"0|[1-9][0-9]*", row[0]) or int(row[0]) >= len(cases):
            raise SweepError(
                f"{where}: case {row[0]!r}, expected a case index 0..{len(cases) - 1} of this "
                f"sweep's {len(cases)}; cannot --resume"
            )
        if row[0] in seen:
            raise SweepError(
                f"{where}: case {row[0]} again (first on line {seen[row[0]]}); each case has one "
                "row, cannot --resume"
            )
        seen[row[0]] = line
        values = cases[int(row[0])]
        if row[1 : 1 + len(names)] != [format_cell(values[n]) for n in names]:
            raise SweepError(f"{where}: case {row[0]} has other parameters than this sweep's")
        if row[1 + len(names)] not in STATUSES:
            raise SweepError(
                f"{where}: case {row[0]} has status {row[1 + len(names)]!r}, "
                f"expected one of {', '.join(STATUSES)}"
            )

    def start(self, total: int, executor) -> None:
        """Write ``sweep.json`` (incomplete) and the CSV's header (where it is new)."""
        from .outputs import prepare_out_dir

        prepare_out_dir(self.out)
        self.total, self.executor = total, executor
        self.started = time.time()
        self.write_json(complete=False)
        # the kept rows, the torn line dropped; then appended to, a whole line per write
        text = "".join(_csv_line(r) for r in [self.spec.columns, *self.done])
        from .outputs import write_text

        write_text(text, self.csv)
        self.handle = open(self.csv, "a", newline="")

    def append(self, row: list[str]) -> None:
        """One finished case, on disk before the next (one write of a whole line)."""
        self.handle.write(_csv_line(row))
        self.handle.flush()
        self.done.append(row)

    def finish(self, complete: bool) -> None:
        """Close the CSV; when complete, rewrite it in case order; ``sweep.json`` either way."""
        self.complete = complete
        self.handle.close()
        if complete:
            from .outputs import write_text

            rows = sorted(self.done, key=lambda r: int(r[0]))
            write_text("".join(_csv_line(r) for r in [self.spec.columns, *rows]), self.csv)
        self.write_json(complete)

    def write_json(self, complete: bool) -> None:
        """``sweep.json``: the command, versions, the sweep, where it ran, its counts."""
        from .outputs import write_text

        counts = {status: 0 for status in STATUSES}
        for row in self.done:
            counts[row[len(self.spec.names) + 1]] += 1
        info = {
            "command": self.command,
            "versions": _versions(),
            "sweep": self.spec.to_json(),
            "parameters": self.spec.names,
            "cases": self.total,
            "done": len(self.done),
            "complete": complete,
            "counts": counts,
            "executor": self.executor.name,
            "workers": self.executor.workers,
            "backend": self.executor.backend,
            "wall_time": round(time.time() - self.started, 3),
            "files": dict(self.maps),
        }
        write_text(json.dumps(info, indent=2) + "\n", self.json)


# -- the sweep -------------------------------------------------------------------------------
def sweep(
    grid=None,
    random=None,
    samples: int = 0,
    seed: int = 0,
    out: str | os.PathLike | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    keep_runs: bool = False,
    progress: bool = False,
    command: list[str] | None = None,
):
    """Run a sweep (module docstring); returns its rows as a pandas DataFrame, in case order.

    Args:
        grid: parameter -> values; random: parameter -> ``(lo, hi)``; samples, seed: the
            random samples (:meth:`SweepSpec.build`).
        out: the folder of ``sweep.csv``, ``sweep.json`` and the maps; None writes nothing.
        workers: local worker processes (default: every core); ignored with ``scheduler``.
        scheduler: a Dask distributed scheduler's address (``tcp://host:8786``).
        resume: run only the cases not yet in ``out/sweep.csv`` (needs ``out``).
        keep_runs: also write each case's own files into ``out/runs/case-NNNNN/``.
        progress: a progress bar on stderr (cases done, failures, rate, time left).
        command: the command line recorded in ``sweep.json``.

    Raises:
        SweepError, InvalidParameter: a bad sweep (nothing is written); the scheduler cannot be
            reached; ``out`` holds another sweep.
        KeyboardInterrupt: the finished cases are in ``sweep.csv`` and ``sweep.json`` says how
            many (``--resume`` completes it).
    """
    spec = SweepSpec.build(grid, random, samples, seed)
    for label, flag in (("resume", resume), ("keep_runs", keep_runs), ("progress", progress)):
        if not isinstance(flag, bool):
            raise SweepError(f"{label} {flag!r}: expected True or False")
    if out is not None and (not isinstance(out, str | os.PathLike) or "\x00" in str(out)):
        raise SweepError(f"out {out!r}: expected a folder's path (str or os.PathLike)")
    if command is not None and (
        not isinstance(command, list | tuple) or not all(isinstance(c, str) for c in command)
    ):
        raise SweepError(f"command {command!r}: expected a list of strings")
    if (resume or keep_runs) and out is None:
        raise SweepError("resume and keep_runs need an output folder (out)")
    cases = spec.cases()
    files = None
    if out is not None:
        out = Path(out)
        if out.exists() and not out.is_dir():
            raise OutputError(out, "exists and is not a folder")
        kept = ()
        if keep_runs:
            runs = out / "runs"
            if runs.exists() and not runs.is_dir():
                raise OutputError(runs, "exists and is not a folder")
            if runs.is_dir():
                kept = [runs / f"case-{i:05d}" for i in range(len(cases))]
                kept = [folder for folder in kept if folder.exists() or folder.is_symlink()]
        files = _Files(out, spec, resume, command, kept)
    if scheduler is not None:
        executor = DaskExecutor(scheduler)
    else:
        pending = len(cases) - len(files.done) if files else len(cases)
        executor = LocalExecutor(workers, cases=pending)
    if files and files.recorded_backend not in (None, executor.backend):
        executor.close()
        raise SweepError(
            f"{files.csv}: its rows ran on the {files.recorded_backend} backend, these would run "
            f"on the {executor.backend} one (they differ to ~1e-12): resume it where it ran"
        )
    rows = list(files.done) if files else []
    finished = {int(r[0]) for r in rows}
    # absolute: a Dask worker writes it from its own folder (a filesystem the workers share)
    keep = str(out.resolve() / "runs") if keep_runs else None
    jobs = [(i, values, spec.names, keep) for i, values in enumerate(cases) if i not in finished]
    complete = False
    if jobs:
        executor.start()  # local workers forked before the progress bar's thread
    bar = _progress(len(cases), len(rows), progress, spec)
    try:
        if files:
            files.start(len(cases), executor)
        for row in executor.run(jobs) if jobs else ():
            if files:
                files.append(row)
            else:
                rows.append(row)
            bar.update(row)
        complete = True
    finally:
        bar.close()
        executor.close()
        if files and hasattr(files, "handle"):
            files.finish(complete)
    if files:
        rows = files.done
        _figures(files, spec, frame := _frame(spec, rows))
        return frame
    return _frame(spec, rows)


def _frame(spec: SweepSpec, rows: list[list[str]]):
    """The rows as ``sweep.csv`` reads back in pandas (case order)."""
    import pandas as pd

    rows = sorted(rows, key=lambda r: int(r[0]))
    text = "".join(_csv_line(r) for r in [spec.columns, *rows])
    frame = pd.read_csv(io.StringIO(text), keep_default_na=False, na_values=[""])
    return frame


def _figures(files: _Files, spec: SweepSpec, frame) -> None:
    """The maps, moved in together; then ``sweep.json`` records their SHA-256."""
    import shutil
    import tempfile

    from . import outputs
    from .viz import plots, sweep_plots

    out = files.out
    staging = Path(tempfile.mkdtemp(prefix=f".staging-{outputs._tag()}", dir=out))
    try:
        staged = []
        for name, fig in sweep_plots.sweep_figures(frame, spec.names).items():
            try:
                staged.append(outputs.write_figure(fig, staging / name))
            finally:
                plots.close(fig)
        record = {path.name: outputs.sha256_of(path) for path in staged}
        outputs.check_owned(out, MAPS, outputs._proven(out, files.maps))
        with outputs._sigint_deferred():
            outputs._move_in(out, staged, ())
            files.maps = record
            files.write_json(files.complete)
    finally:
        shutil.rmtree(staging, ignore_errors=True)


class _progress:
    """tqdm on stderr: cases done, failures (not landed), rate and time left; or nothing."""

    def __init__(self, total: int, done: int, show: bool, spec: SweepSpec):
        self.status_at = len(spec.names) + 1
        self.failed = 0
        self.bar = None
        if show:
            from tqdm import tqdm

            self.bar = tqdm(
                total=total, initial=done, unit="case", file=sys.stderr, dynamic_ncols=True
            )

    def update(self, row: list[str]) -> None:
        if row[self.status_at] != "landed":
            self.failed += 1
        if self.bar is not None:
            self.bar.set_postfix_str(f"not landed {self.failed}", refresh=False)
            self.bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
