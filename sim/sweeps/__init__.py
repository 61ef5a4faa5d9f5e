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

import io
import logging
import os
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path

from ..cases import SUMMARY_COLUMNS, backend_in_use, format_cell, run_case  # noqa: F401 (API)
from ..exceptions import OutputError, SweepError
from ..executors import WORKERS_PER_CORE, DaskExecutor, LocalExecutor  # noqa: F401 (API)
from .spec import (  # noqa: F401 (API)
    CHOICES,
    MAX_CASES,
    PARAMETERS,
    STATUSES,
    SweepSpec,
    parse_grid,
    parse_random,
    parse_value,
)
from .store import FILES, MAPS, SWEEP_KEYS, FileRecord, SweepFiles, csv_line  # noqa: F401 (API)

log = logging.getLogger("jumper.sweep")
"""Each case as it finishes (DEBUG)."""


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
    maps: Mapping[str, str | None] | None = None,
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
        maps: the maps' layout: ``x``, ``y``, ``facet`` (swept parameters) and ``color`` (a
            numeric summary column); what is not given is filled in
            (:func:`sim.viz.sweep_plots.map_layout`).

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
    layout = _check_maps(maps, spec)
    cases = spec.cases()
    files = None
    if out is not None:
        out = Path(out)
        if out.exists() and not out.is_dir():
            raise OutputError(out, "exists and is not a folder")
        kept: Sequence[Path] = ()
        if keep_runs:
            runs = out / "runs"
            if runs.exists() and not runs.is_dir():
                raise OutputError(runs, "exists and is not a folder")
            if runs.is_dir():
                kept = [runs / f"case-{i:05d}" for i in range(len(cases))]
                kept = [folder for folder in kept if folder.exists() or folder.is_symlink()]
        files = SweepFiles(out, spec, resume, command, kept)
    executor: DaskExecutor | LocalExecutor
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
    keep = str(out.resolve() / "runs") if keep_runs and out is not None else None  # (out given)
    jobs = [(i, values, spec.names, keep) for i, values in enumerate(cases) if i not in finished]
    complete = False
    if jobs:
        executor.start()  # local workers forked before the progress bar's thread
    bar = _progress(len(cases), len(rows), progress, spec)
    try:
        if files:
            files.start(len(cases), executor)
        for row in executor.run(jobs) if jobs else ():
            log.debug("case %s of %d: %s", row[0], len(cases), row[len(spec.names) + 1])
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
        _figures(files, spec, frame := _frame(spec, rows), layout)
        return frame
    return _frame(spec, rows)


def _frame(spec: SweepSpec, rows: list[list[str]]):
    """The rows as ``sweep.csv`` reads back in pandas (case order)."""
    import pandas as pd

    rows = sorted(rows, key=lambda r: int(r[0]))
    text = "".join(csv_line(r) for r in [spec.columns, *rows])
    frame = pd.read_csv(io.StringIO(text), keep_default_na=False, na_values=[""])
    return frame


def _check_maps(maps, spec: SweepSpec) -> dict[str, str | None]:
    """The maps' layout asked for, checked before any case runs."""
    layout = dict(maps or {})
    unknown = set(layout) - {"x", "y", "facet", "color"}
    if unknown:
        raise SweepError(f"maps {sorted(unknown)}: expected x, y, facet and color")
    from ..viz.sweep_plots import MAX_FACETS

    for key in ("x", "y", "facet"):
        name = layout.get(key)
        if name is not None and name not in spec.names:
            raise SweepError(f"--{key} {name!r}: not swept here (swept: {', '.join(spec.names)})")
    asked = [layout[k] for k in ("x", "y", "facet") if layout.get(k) is not None]
    if len(set(asked)) < len(asked):
        raise SweepError(f"a parameter is on two of the map's axes: {asked}")
    facet = layout.get("facet")
    values = dict(spec.grids).get(facet, ()) if facet is not None else ()
    if facet is not None and (facet not in dict(spec.grids) or len(values) > MAX_FACETS):
        raise SweepError(f"--facet {facet!r}: expected a grid of at most {MAX_FACETS} values")
    color = layout.get("color")
    numbers = [c for c in SUMMARY_COLUMNS if c != "within_effort_limits"]
    if color is not None and color not in numbers:
        raise SweepError(f"--color {color!r}: expected a summary column ({', '.join(numbers)})")
    return layout


def _figures(files: SweepFiles, spec: SweepSpec, frame, maps: dict) -> None:
    """The maps, moved in together; then ``sweep.json`` records their SHA-256."""
    import shutil
    import tempfile

    from .. import outputs
    from ..viz import plots, sweep_plots

    out = files.out
    staging = Path(tempfile.mkdtemp(prefix=f".staging-{outputs.files.tag()}", dir=out))
    try:
        staged = []
        layout = sweep_plots.map_layout(frame, spec.names, **maps)
        for name, fig in sweep_plots.sweep_figures(frame, spec.names, layout).items():
            try:
                staged.append(outputs.write_figure(fig, staging / name))
            finally:
                plots.close(fig)
        record: FileRecord = {path.name: outputs.sha256_of(path) for path in staged}
        outputs.check_owned(out, MAPS, outputs.files.proven(out, files.maps))
        with outputs.files.sigint_deferred():
            outputs.files.move_in(out, staged, ())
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
