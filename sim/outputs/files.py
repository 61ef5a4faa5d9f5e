"""Files written whole or not at all, and proof of which files jumper wrote.

Every file is written to a temporary name in the target folder and renamed when complete
(``os.replace`` is atomic on POSIX): a reader never sees a half-written file, and an
interrupted run leaves none behind. Every temporary name carries the writing process's id
(``.staging-<pid>-…``, ``.<name>.<pid>-….tmp``, ``.probe-<pid>-…``): what a killed run
(SIGKILL, a power cut) could not clean up, the next run into the folder removes
(:func:`remove_debris`), and never what a live concurrent run is still writing. A document's
``files`` record (:func:`files_record`) names the SHA-256 of the files it owns; a file is
jumper's where its bytes still have that hash (:func:`proven`).
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import io
import json
import math
import os
import re
import shutil
import signal
import stat
import tempfile
import threading
from collections.abc import Mapping
from pathlib import Path

from ..exceptions import OutputError
from ..result import JumpResult
from ..schema import format_value


def _current_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


UMASK = _current_umask()

DEBRIS = re.compile(
    r"^\.(?:(?:staging|probe)-jumper-(?P<pid>\d+)-[a-z0-9_]{8}"
    r"|.+\.jumper-(?P<pid_tmp>\d+)-[a-z0-9_]{8}\.tmp)$"
)
"""Exactly the temporary names this module makes: a marker (``jumper-``), the writer's pid and
tempfile's random 8 characters, ``.staging-…`` and ``.probe-…`` or ``.<file>.….tmp``. A name
that only looks like one (a user's ``.thesis.2023-draft``) is never removed: the marker and
the token's length are jumper's (issue 31, item 1)."""


def tag() -> str:
    """The part of a temporary name that says which process wrote it."""
    return f"jumper-{os.getpid()}-"


def alive(pid: int) -> bool:
    """Whether a process ``pid`` runs (another user's counts as running)."""
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_debris(out: Path) -> list[Path]:
    """Remove the temporaries of runs into ``out`` whose process is gone; return them.

    A staging folder or a temporary file whose writer was killed before it could clean up;
    those of a live process (a concurrent run into the same folder) are left alone.
    """
    removed = []
    for entry in out.iterdir():
        match = DEBRIS.match(entry.name)
        if match is None or alive(int(match["pid"] or match["pid_tmp"])):
            continue
        if entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry, ignore_errors=True)
        else:
            with contextlib.suppress(FileNotFoundError):
                entry.unlink()
        removed.append(entry)
    return removed


def prepare_out_dir(path: str | os.PathLike) -> Path:
    """Create ``path`` if needed and check that it is writable, before any simulation runs.

    Raises:
        OutputError: it exists and is not a folder, cannot be created, or is not writable.
    """
    out = Path(path)
    try:
        if out.exists() and not out.is_dir():
            raise OutputError(out, "exists and is not a folder")
        out.mkdir(parents=True, exist_ok=True)
        with sigint_deferred():  # Ctrl-C or SIGTERM between the two would leave the probe
            fd, probe = tempfile.mkstemp(prefix=f".probe-{tag()}", dir=out)
            os.close(fd)
            os.unlink(probe)
        remove_debris(out)
    except OSError as exc:
        raise OutputError(out, f"not writable ({exc.strerror or exc})") from None
    return out


@contextlib.contextmanager
def atomic_open(path: Path, mode: str = "w", **kwargs):
    """Open a temporary file beside ``path``; rename it to ``path`` only on success.

    Raises:
        OutputError: ``path`` exists and is not a regular file (a device, a pipe, a folder):
            renaming onto it would replace it, so it is refused before anything is written.
    """
    path = Path(path)
    check_replaceable(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.{tag()}", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        with open(tmp, mode, **kwargs) as handle:
            yield handle
        os.chmod(tmp, 0o666 & ~UMASK)  # mkstemp makes 0600; give the file the usual mode
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def check_replaceable(path: Path) -> None:
    """Raise OutputError if ``path`` exists as anything but a regular file (or a link to one)."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        return
    except OSError as exc:
        raise OutputError(path, exc.strerror or str(exc)) from None
    if not stat.S_ISREG(mode):
        kind = "a folder" if stat.S_ISDIR(mode) else "a device, a pipe or a socket"
        raise OutputError(path, f"is {kind}, not a file that can be replaced")


def write_csv(result: JumpResult, path: Path) -> Path:
    """Write ``trajectory.csv`` (one row per step, full double precision; :mod:`sim.schema`).

    :func:`sim.trajectory.load_trajectory` reads it back, bit for bit.
    """
    with atomic_open(path, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(result.columns)
        for row in result.rows:
            writer.writerow([format_value(v) for v in row])
    return path


def json_safe(value):
    """``value`` as JSON can hold it: NaN and infinities as null, numpy scalars as numbers."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if hasattr(value, "item"):
        return json_safe(value.item())
    return value


def write_summary(
    result: JumpResult, path: Path, files: Mapping[str, str | list[str]] | None = None
) -> Path:
    """Write ``summary.json``; ``files``: the SHA-256 of the case's other files, by name."""
    summary = result.summary if files is None else {**result.summary, "files": dict(files)}
    text = json.dumps(json_safe(summary), indent=2, sort_keys=True)
    with atomic_open(path, "w") as handle:
        handle.write(text + "\n")
    return path


def write_text(text: str, path: Path) -> Path:
    """Write a text file atomically."""
    with atomic_open(path, "w") as handle:
        handle.write(text)
    return path


FIGURE_FORMATS = ("png", "svg", "pdf")
"""The figure formats :func:`write_figure` writes, by the file's suffix."""

_NO_DATE = {"svg": {"Date": None}, "pdf": {"CreationDate": None}, "png": {}}
"""No time stamp in the file: the same figure is the same bytes (runs reproducible)."""


def write_figure(fig, path: Path) -> Path:
    """Save a matplotlib figure atomically, as PNG, SVG or PDF by ``path``'s suffix.

    Raises:
        OutputError: a suffix that is none of :data:`FIGURE_FORMATS`.
    """
    kind = Path(path).suffix.lstrip(".").lower()
    if kind not in FIGURE_FORMATS:
        raise OutputError(
            path, f"is no figure file: expected a suffix in {', '.join(FIGURE_FORMATS)}"
        )
    import matplotlib

    buffer = io.BytesIO()
    # an SVG's element ids are random unless salted: salted, the same figure is the same bytes;
    # its text stays text (editable, searchable in a paper), not paths
    with matplotlib.rc_context({"svg.hashsalt": "jumper", "svg.fonttype": "none"}):
        fig.savefig(buffer, format=kind, dpi=110, metadata=_NO_DATE[kind])
    with atomic_open(path, "wb") as handle:
        handle.write(buffer.getvalue())
    return path


@contextlib.contextmanager
def sigint_deferred():
    """Hold Ctrl-C and SIGTERM over a short critical section, then deliver the first."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    received = []
    held = (signal.SIGINT, signal.SIGTERM)
    previous = {s: signal.signal(s, lambda signum, _: received.append(signum)) for s in held}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        if received:  # as it would have been delivered: the handler (it raises), or the default
            signum = received[0]
            handler = previous[signum]
            if callable(handler):
                handler(signum, None)
            elif handler == signal.SIG_DFL:
                signal.raise_signal(signum)


def written_sha256(path: Path) -> str:
    """The SHA-256 of a file this run has just written (it is there, a regular file)."""
    digest = sha256_of(path)
    if digest is None:
        raise OutputError(path, "vanished or was replaced while the run wrote it")
    return digest


def sha256_of(path: Path) -> str | None:
    """The SHA-256 (hex) of a regular file's bytes; None for anything else (a FIFO is not opened).

    A symbolic link is never counted as a file jumper wrote: jumper writes regular files.
    """
    try:
        st = os.lstat(path)
        if not stat.S_ISREG(st.st_mode):
            return None
        digest = hashlib.sha256()
        with open(path, "rb") as handle:
            for block in iter(lambda: handle.read(1 << 20), b""):
                digest.update(block)
        return digest.hexdigest()
    except OSError:
        return None


def read_json(path: Path, keys: set[str]) -> dict | None:
    """A JSON object file that has ``keys`` (a document jumper writes), else None."""
    try:
        st = os.lstat(path)
        if not stat.S_ISREG(st.st_mode) or st.st_size > 1 << 24:
            return None
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and keys <= set(data) else None


def files_record(data: dict | None) -> dict[str, set[str]]:
    """The ``files`` record of a jumper document: file name -> its SHA-256s (hex), checked.

    A name has one hash, or a list of them while a rerun moves its files in (the earlier run's
    and the new one's: either is jumper's, :func:`write_case`).
    """
    files = (data or {}).get("files")
    if not isinstance(files, dict):
        return {}
    record = {}
    for name, value in files.items():
        digests = [value] if isinstance(value, str) else value
        if isinstance(name, str) and isinstance(digests, list):
            record[name] = {d for d in digests if isinstance(d, str)}
    return record


def proven(out: Path, record: dict) -> set[str]:
    """The names of ``record`` whose file in ``out`` still has (one of) the recorded bytes."""
    proven = set()
    for name, digests in record.items():
        digests = {digests} if isinstance(digests, str) else digests
        if sha256_of(out / name) in digests:
            proven.add(name)
    return proven


def check_owned(out: Path, names, owned: set[str]) -> None:
    """Raise OutputError where one of ``names`` in ``out`` is a folder or a file not in ``owned``.

    ``names``: every name the run writes or removes there. Nothing is touched.
    """
    for name in names:
        target = out / name
        if target.is_dir() and not target.is_symlink():
            raise OutputError(
                target, "is a folder where the run writes a file (move it or choose another --out)"
            )
        if (target.exists() or target.is_symlink()) and name not in owned:
            raise OutputError(
                target,
                "was not written by jumper (or was edited since); it is left as it is "
                "(move it or choose another --out)",
            )


def move_in(out: Path, staged: list[Path], remove) -> None:
    """Move the staged files into ``out`` and remove ``remove`` (Ctrl-C held over both)."""
    with sigint_deferred():
        for path in staged:
            os.replace(path, out / path.name)
        for name in remove:
            with contextlib.suppress(FileNotFoundError):
                (out / name).unlink()
