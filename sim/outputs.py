"""Writing results: trajectory.csv, summary.json, figures, comparison.md, animation.html.

Every file is written to a temporary name in the target folder and renamed when complete
(``os.replace`` is atomic on POSIX): a reader never sees a half-written file, and an
interrupted run leaves none behind. Every temporary name carries the writing process's id
(``.staging-<pid>-…``, ``.<name>.<pid>-….tmp``, ``.probe-<pid>-…``): what a killed run
(SIGKILL, a power cut) could not clean up, the next run into the folder removes
(:func:`remove_debris`), and never what a live concurrent run is still writing.

A case folder's files are moved in as one set (:func:`write_case`): where the folder holds an
earlier run (its ``trajectory.csv`` or ``summary.json`` reads as jumper's), the files of that
run the new one does not write (an ``animation.html`` where the rerun has ``--no-animation``)
are removed with the move, so that a rerun never mixes with an earlier run. A file in the way
that jumper did not write (the user's own ``trajectory.csv``, a folder named ``summary.json``)
stops the run before anything is moved: :class:`~sim.exceptions.OutputError`, the folder as it
was.
"""

from __future__ import annotations

import contextlib
import csv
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
from pathlib import Path

from .exceptions import OutputError
from .result import JumpResult
from .schema import COLUMNS, HUMAN_COLUMNS, format_value

CASE_FILES = (
    "trajectory.csv",
    "summary.json",
    "com.png",
    "toe_torque.png",
    "joints.png",
    "ground.png",
    "stick.png",
    "animation.html",
)
"""The files of a case folder (an earlier run's, where its CSV or JSON reads as jumper's)."""


def _current_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _current_umask()

_DEBRIS = re.compile(
    r"^\.(?:(?:staging|probe)-jumper-(?P<pid>\d+)-[a-z0-9_]{8}"
    r"|.+\.jumper-(?P<pid_tmp>\d+)-[a-z0-9_]{8}\.tmp)$"
)
"""Exactly the temporary names this module makes: a marker (``jumper-``), the writer's pid and
tempfile's random 8 characters, ``.staging-…`` and ``.probe-…`` or ``.<file>.….tmp``. A name
that only looks like one (a user's ``.thesis.2023-draft``) is never removed: the marker and
the token's length are jumper's (issue 31, item 1)."""


def _tag() -> str:
    """The part of a temporary name that says which process wrote it."""
    return f"jumper-{os.getpid()}-"


def _alive(pid: int) -> bool:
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
        match = _DEBRIS.match(entry.name)
        if match is None or _alive(int(match["pid"] or match["pid_tmp"])):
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
        fd, probe = tempfile.mkstemp(prefix=f".probe-{_tag()}", dir=out)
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
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.{_tag()}", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        with open(tmp, mode, **kwargs) as handle:
            yield handle
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600; give the file the usual mode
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


def _json_safe(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_safe(v) for v in value]
    if hasattr(value, "item"):
        return _json_safe(value.item())
    return value


def write_summary(result: JumpResult, path: Path) -> Path:
    """Write ``summary.json``."""
    text = json.dumps(_json_safe(result.summary), indent=2, sort_keys=True)
    with atomic_open(path, "w") as handle:
        handle.write(text + "\n")
    return path


def write_text(text: str, path: Path) -> Path:
    """Write a text file atomically."""
    with atomic_open(path, "w") as handle:
        handle.write(text)
    return path


def write_figure(fig, path: Path) -> Path:
    """Save a matplotlib figure as PNG atomically."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110)
    with atomic_open(path, "wb") as handle:
        handle.write(buffer.getvalue())
    return path


@contextlib.contextmanager
def _sigint_deferred():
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


def _previous_files(out: Path) -> set[str]:
    """The case files of an earlier run in ``out`` (none where its CSV or JSON is not jumper's).

    A ``trajectory.csv`` with the schema's header or a ``summary.json`` with a summary's keys
    says the folder is an earlier run's; its other case files (figures, animation) go with it.
    A case file whose own contents are not jumper's is never counted.
    """
    csv_ours, json_ours = _is_ours(out / "trajectory.csv"), _is_ours(out / "summary.json")
    if not (csv_ours or json_ours):
        return set()
    names = {n for n in CASE_FILES if (out / n).is_file() and not (out / n).is_symlink()}
    for name, ours in (("trajectory.csv", csv_ours), ("summary.json", json_ours)):
        if not ours:
            names.discard(name)
    return names


_HEADERS = (",".join(COLUMNS), ",".join((*COLUMNS, *HUMAN_COLUMNS)))
"""The header lines of the trajectory.csv files jumper writes (toe foot, human foot)."""


def _is_ours(path: Path) -> bool:
    """Whether a ``trajectory.csv`` or ``summary.json`` reads as one jumper wrote.

    Only a regular file is opened (a FIFO would block the run); a large one is not jumper's
    summary and its CSV header is read alone.
    """
    try:
        st = os.stat(path)
        if not stat.S_ISREG(st.st_mode):
            return False
        if path.name == "trajectory.csv":  # the toe's columns, or the human foot's after them
            with open(path, encoding="utf-8", errors="replace") as handle:
                return handle.readline().strip() in _HEADERS
        if st.st_size > 1 << 20:  # a summary is a few kB
            return False
        data = json.loads(path.read_text(encoding="utf-8"))
        return isinstance(data, dict) and {"controller", "status", "parameters"} <= set(data)
    except (OSError, ValueError):
        return False


def _check_in_the_way(out: Path, names, previous: set[str]) -> None:
    """Raise OutputError where a name to be written is a folder, or a file jumper did not write."""
    for name in names:
        target = out / name
        if target.is_dir() and not target.is_symlink():
            raise OutputError(
                target, "is a folder where the run writes a file (move it or choose another --out)"
            )
        if (target.exists() or target.is_symlink()) and name not in previous:
            raise OutputError(
                target,
                "was not written by jumper; it is left as it is (move it or choose another --out)",
            )


def write_case(result: JumpResult, out: Path, animation: bool = True) -> list[Path]:
    """Write one case's files into ``out``: CSV, JSON, figures and the HTML animation.

    The files are made in a hidden staging folder inside ``out`` and moved into place together
    at the end (Ctrl-C held over the moves), with the earlier run's files that this run does not
    write removed: a failing or interrupted run adds no file, and a
    rerun never mixes with an earlier run (module docstring).

    Raises:
        OutputError: a file or folder in the way that jumper did not write (nothing is moved).
    """
    from .viz import plots

    out = prepare_out_dir(out)
    staging = Path(tempfile.mkdtemp(prefix=f".staging-{_tag()}", dir=out))
    try:
        staged = [
            write_csv(result, staging / "trajectory.csv"),
            write_summary(result, staging / "summary.json"),
        ]
        for name, fig in plots.case_figures(result).items():
            try:
                staged.append(write_figure(fig, staging / name))
            finally:
                plots.close(fig)
        if animation:
            from .viz.viewer import static_html

            staged.append(write_text(static_html(result), staging / "animation.html"))
        names = [path.name for path in staged]
        previous = _previous_files(out)
        _check_in_the_way(out, names, previous)
        with _sigint_deferred():
            for path in staged:
                os.replace(path, out / path.name)
            for name in previous - set(names):  # the earlier run's, not rewritten: not kept
                with contextlib.suppress(FileNotFoundError):
                    (out / name).unlink()
        return [out / name for name in names]
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _cell(text: str) -> str:
    """A Markdown table cell: a ``|`` in the text escaped, so that it does not split the cell."""
    return str(text).replace("|", "\\|")


def over_limits(summary: dict) -> list[tuple[str, float, float]]:
    """The joints whose push-off peak torque is above its URDF effort limit.

    Returns ``(joint, push-off peak torque, effort limit)`` for each [N m].
    """
    limit = summary["effort_limit"]
    return [
        (joint, torque, limit[joint])
        for joint, torque in summary["pushoff_peak_joint_torque"].items()
        if torque > limit[joint]
    ]


def comparison_table(results: dict[tuple[str, str], JumpResult]) -> str:
    """Markdown table of the controllers in both contact modes.

    Every push-off torque above its joint's effort limit is flagged in its own column.
    """
    lines = [
        "| controller | contact | status | max abs(x_com - x_F) push-off [mm] | "
        "max abs(tau_alpha) required / applied [N m] | take-off vx [m/s] | "
        "jump height [m] | push-off torque above the effort limit [N m] | reason |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for (controller, contact), result in results.items():
        s = result.summary
        vx = s["takeoff_com_velocity"][0] if s["takeoff_com_velocity"] else float("nan")
        height = s["jump_height"] if s["jump_height"] is not None else float("nan")
        over = over_limits(s)
        flags = (
            ", ".join(f"**{joint} {torque:.0f} > {limit:.0f}**" for joint, torque, limit in over)
            if over
            else "none"
        )
        lines.append(
            f"| {controller} | {contact} | {s['status']} | {1e3 * s['pushoff_max_abs_com_x']:.3f} "
            f"| {s['pushoff_max_abs_tau_alpha_required']:.3g} / "
            f"{s['pushoff_max_abs_tau_alpha']:.3g} | {vx:.4f} | {height:.3f} | {flags} "
            f"| {_cell(s['reason'])} |"
        )
    return "\n".join(lines) + "\n"
