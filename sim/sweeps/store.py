"""A sweep's files: ``sweep.csv`` appended row by row, ``sweep.json`` rewritten whole, resumed."""

from __future__ import annotations

import contextlib
import csv
import io
import json
import platform
import re
import time
from pathlib import Path
from typing import TypeAlias

from ..cases import format_cell
from ..exceptions import SweepError
from .spec import STATUSES, SweepSpec

FileRecord: TypeAlias = dict[str, str | list[str] | None]
"""``sweep.json``'s ``files``: a map's name -> its SHA-256 (hex; None: not a regular file), or
the SHA-256s it may have (the maps kept from the last run, until the new ones replace them)."""

MAPS = ("sweep_status.png", "sweep_jump_height.png")
FILES = ("sweep.csv", "sweep.json", *MAPS)
SWEEP_KEYS = {"command", "sweep", "cases", "complete"}
"""Keys of every ``sweep.json`` jumper writes: a JSON object with them reads as jumper's (and
its ``files`` records the SHA-256 of the maps: a map is replaced only where it still has it)."""


def read_rows(path: Path, columns: list[str]) -> list[list[str]]:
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
    rows: list[list[str]] = []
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


def csv_line(row: list[str]) -> str:
    """One CSV line of text cells, newline-terminated."""
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerow(row)
    return buffer.getvalue()


def versions() -> dict:
    """The versions ``sweep.json`` records: Python and the packages a row depends on."""
    import importlib.metadata as metadata

    versions = {"python": platform.python_version()}
    for package in ("jumper", "pin", "proxsuite", "numpy", "dask", "distributed"):
        with contextlib.suppress(metadata.PackageNotFoundError):
            versions[package] = metadata.version(package)
    return versions


class SweepFiles:
    """``sweep.csv`` appended row by row, ``sweep.json`` rewritten whole, in one folder."""

    def __init__(self, out: Path, spec: SweepSpec, resume: bool, command, kept=()):
        from ..outputs import check_replaceable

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
        self.maps: FileRecord = self._check_owned(kept)
        if resume and self.csv.exists():
            self._check_json()
            self.done = read_rows(self.csv, spec.columns)
            cases = spec.cases()
            seen: dict[str, int] = {}
            for line, row in enumerate(self.done, start=2):
                self._check_row(row, cases, line, seen)

    def _check_owned(self, kept) -> FileRecord:
        """Stop, touching nothing, where the sweep would replace a file jumper did not write.

        ``sweep.json`` must read as a sweep's, each map be the one its record names, each
        case folder of ``kept`` (``runs/case-NNNNN`` to write) hold only jumper's case files.
        Returns the record of the maps still as written (kept until the new maps replace them).
        """
        from .. import outputs

        info = None
        if self.json.exists() or self.json.is_symlink():
            info = outputs.files.read_json(self.json, SWEEP_KEYS)
            if info is None or self.json.is_symlink():
                outputs.check_owned(self.out, ["sweep.json"], set())
        record = {k: v for k, v in outputs.files.files_record(info).items() if k in MAPS}
        proven = outputs.files.proven(self.out, record)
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
        from ..outputs import prepare_out_dir

        prepare_out_dir(self.out)
        self.total, self.executor = total, executor
        self.started = time.time()
        self.write_json(complete=False)
        # the kept rows, the torn line dropped; then appended to, a whole line per write
        text = "".join(csv_line(r) for r in [self.spec.columns, *self.done])
        from ..outputs import write_text

        write_text(text, self.csv)
        self.handle = open(self.csv, "a", newline="")

    def append(self, row: list[str]) -> None:
        """One finished case, on disk before the next (one write of a whole line)."""
        self.handle.write(csv_line(row))
        self.handle.flush()
        self.done.append(row)

    def finish(self, complete: bool) -> None:
        """Close the CSV; when complete, rewrite it in case order; ``sweep.json`` either way."""
        self.complete = complete
        self.handle.close()
        if complete:
            from ..outputs import write_text

            rows = sorted(self.done, key=lambda r: int(r[0]))
            write_text("".join(csv_line(r) for r in [self.spec.columns, *rows]), self.csv)
        self.write_json(complete)

    def write_json(self, complete: bool) -> None:
        """``sweep.json``: the command, versions, the sweep, where it ran, its counts."""
        from ..outputs import write_text

        counts = {status: 0 for status in STATUSES}
        for row in self.done:
            counts[row[len(self.spec.names) + 1]] += 1
        info = {
            "command": self.command,
            "versions": versions(),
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
