"""Writing results: trajectory.csv, summary.json, figures, comparison.md, animation.html.

Every file is written to a temporary name in the target folder and renamed when complete
(``os.replace`` is atomic on POSIX): a reader never sees a half-written file, and an
interrupted run leaves none behind. Every temporary name carries the writing process's id
(``.staging-<pid>-…``, ``.<name>.<pid>-….tmp``, ``.probe-<pid>-…``): what a killed run
(SIGKILL, a power cut) could not clean up, the next run into the folder removes
(:func:`remove_debris`), and never what a live concurrent run is still writing.

A case folder's files are moved in as one set (:func:`write_case`). jumper replaces or removes
only what it can prove it wrote: ``summary.json`` (a summary's keys) records the SHA-256 of every
other file of its case (``files``), and a file is jumper's where its bytes still have that hash;
the top of a ``compare`` folder is recorded the same way by the last line of ``comparison.md``
(:func:`write_comparison`), a sweep's maps by ``sweep.json``. So a rerun never mixes with an
earlier run (its files that the new one does not write, an ``animation.html`` where the rerun has
``--no-animation``, are removed with the move), and a file at one of jumper's names that jumper
did not write, or that was edited since (the user's own ``trajectory.csv``, an edited
``animation.html``, a folder named ``summary.json``), stops the run before anything is touched:
:class:`~sim.exceptions.OutputError`, the folder as it was (issue 31, item 2).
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
from pathlib import Path

from .exceptions import OutputError
from .result import JumpResult
from .schema import format_value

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
"""The files of a case folder: ``summary.json`` records the others' SHA-256 (``files``)."""

HUMANOID_FILES = (
    "trajectory.csv",
    "summary.json",
    "com.png",
    "forces.png",
    "cop.png",
    "torques.png",
    "momentum.png",
    "animation.html",
)
"""The files of a humanoid jump's case folder (:mod:`sim.humanoid.outputs`): a run of either
kind proves the other's from its ``summary.json`` and removes them, never a file not jumper's."""

COMPARE_FILES = ("comparison.md", "controllers.png")
"""The files at the top of a ``compare`` folder: ``comparison.md``'s last line records both."""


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
        with _sigint_deferred():  # Ctrl-C or SIGTERM between the two would leave the probe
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


def write_summary(result: JumpResult, path: Path, files: dict[str, str] | None = None) -> Path:
    """Write ``summary.json``; ``files``: the SHA-256 of the case's other files, by name."""
    summary = result.summary if files is None else {**result.summary, "files": dict(files)}
    text = json.dumps(_json_safe(summary), indent=2, sort_keys=True)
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


def _read_json(path: Path, keys: set[str]) -> dict | None:
    """A JSON object file that has ``keys`` (a document jumper writes), else None."""
    try:
        st = os.lstat(path)
        if not stat.S_ISREG(st.st_mode) or st.st_size > 1 << 24:
            return None
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and keys <= set(data) else None


def _record(data: dict | None) -> dict[str, set[str]]:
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


def _proven(out: Path, record: dict) -> set[str]:
    """The names of ``record`` whose file in ``out`` still has (one of) the recorded bytes."""
    proven = set()
    for name, digests in record.items():
        digests = {digests} if isinstance(digests, str) else digests
        if sha256_of(out / name) in digests:
            proven.add(name)
    return proven


SUMMARY_KEYS = {"controller", "status", "parameters"}
"""Keys every summary.json jumper writes has: a JSON object with them reads as jumper's."""


def _owned_case_files(out: Path) -> set[str]:
    """The case files in ``out`` that jumper can prove it wrote (module docstring)."""
    summary = _read_json(out / "summary.json", SUMMARY_KEYS)
    if summary is None or os.path.islink(out / "summary.json"):
        return set()
    ours = set(CASE_FILES) | set(HUMANOID_FILES)
    record = {k: v for k, v in _record(summary).items() if k in ours and k != "summary.json"}
    return {"summary.json", *_proven(out, record)}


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


def check_case_folder(out: str | os.PathLike, names=CASE_FILES) -> None:
    """Raise OutputError where a case run into ``out`` would replace a file not jumper's.

    A file that jumper cannot prove it wrote, at a name the run writes (``names``), or ``out``
    not a folder; nothing is touched (the run removes only files it proves are jumper's).
    """
    out = Path(out)
    if not (out.exists() or out.is_symlink()):
        return
    if not out.is_dir():
        raise OutputError(out, "exists and is not a folder")
    check_owned(out, names, _owned_case_files(out))


def _move_in(out: Path, staged: list[Path], remove) -> None:
    """Move the staged files into ``out`` and remove ``remove`` (Ctrl-C held over both)."""
    with _sigint_deferred():
        for path in staged:
            os.replace(path, out / path.name)
        for name in remove:
            with contextlib.suppress(FileNotFoundError):
                (out / name).unlink()


def write_case(result: JumpResult, out: Path, animation: bool = True) -> list[Path]:
    """Write one case's files into ``out``: CSV, JSON, figures and the HTML animation.

    The files are made in a hidden staging folder inside ``out`` and moved into place together
    at the end (Ctrl-C held over the moves), with the earlier run's files that this run does not
    write removed: a failing or interrupted run adds no file, and a rerun never mixes with an
    earlier run. ``summary.json`` records the others' SHA-256 (``files``; module docstring).

    Raises:
        OutputError: a file or folder in the way that jumper did not write (nothing is moved).
    """
    from .viz import plots

    check_case_folder(out)  # before the figures are drawn
    out = prepare_out_dir(out)
    staging = Path(tempfile.mkdtemp(prefix=f".staging-{_tag()}", dir=out))
    try:
        staged = [write_csv(result, staging / "trajectory.csv")]
        for name, fig in plots.case_figures(result).items():
            try:
                staged.append(write_figure(fig, staging / name))
            finally:
                plots.close(fig)
        if animation:
            from .viz.viewer import static_html

            staged.append(write_text(static_html(result), staging / "animation.html"))
        files = {path.name: sha256_of(path) for path in staged}
        summary = write_summary(result, staging / "summary.json", files=files)
        names = [path.name for path in staged] + ["summary.json"]
        owned = _owned_case_files(out)
        check_owned(out, CASE_FILES, owned)  # again: the folder may have changed meanwhile
        # first a summary that owns the earlier run's files and the new ones alike, so that a
        # SIGKILL between two moves leaves a folder whose every file a rerun can still prove
        earlier = _read_json(out / "summary.json", SUMMARY_KEYS) if owned else None
        both = {n: sorted(d) for n, d in _record(earlier).items() if n in owned}
        for name, digest in files.items():
            both[name] = sorted({digest, *both.get(name, ())})
        (staging / "interim").mkdir()
        interim = write_summary(result, staging / "interim" / "summary.json", files=both)
        with _sigint_deferred():
            os.replace(interim, out / "summary.json")
            _move_in(out, staged, owned - set(names))
            os.replace(summary, out / "summary.json")
        return [out / name for name in names]
    finally:
        shutil.rmtree(staging, ignore_errors=True)


_COMPARISON_MARK = re.compile(r"^<!-- written by jumper compare: (?P<files>[^>]*) -->\n\Z")


def _comparison_record(path: Path) -> dict[str, str]:
    """``comparison.md``'s record of the top of its folder: name -> SHA-256.

    Where its text above the record line is as jumper wrote it; ``{}`` for any other file.
    """
    try:
        st = os.lstat(path)
        if not stat.S_ISREG(st.st_mode) or st.st_size > 1 << 20:
            return {}
        text = path.read_bytes().decode("utf-8")
    except (OSError, ValueError):
        return {}
    body, _, last = text[:-1].rpartition("\n")
    match = _COMPARISON_MARK.match(last + "\n")
    if match is None:
        return {}
    record = dict(item.split("=", 1) for item in match["files"].split() if "=" in item)
    if record.get("comparison.md") != hashlib.sha256((body + "\n").encode()).hexdigest():
        return {}  # edited since
    return record


def check_compare_folder(out: str | os.PathLike, cases) -> None:
    """Raise OutputError where ``jumper compare`` into ``out`` would replace a file not jumper's.

    At the top (:data:`COMPARE_FILES`) or in a case folder; nothing is touched.
    """
    out = Path(out)
    if not (out.exists() or out.is_symlink()):
        return
    if not out.is_dir():
        raise OutputError(out, "exists and is not a folder")
    record = _comparison_record(out / "comparison.md")
    owned = {"comparison.md"} & set(record)
    owned |= _proven(out, {k: v for k, v in record.items() if k == "controllers.png"})
    check_owned(out, COMPARE_FILES, owned)
    for case in cases:
        check_case_folder(out / case)


def write_comparison(text: str, fig, out: Path) -> list[Path]:
    """Write ``controllers.png`` and ``comparison.md`` into ``out``, moved in together.

    ``comparison.md`` ends with a line (an HTML comment: not rendered) recording the SHA-256 of
    both, its own of the text above that line: what a rerun may replace (module docstring).

    Raises:
        OutputError: either is in the way and not jumper's (nothing is moved).
    """
    staging = Path(tempfile.mkdtemp(prefix=f".staging-{_tag()}", dir=out))
    try:
        png = write_figure(fig, staging / "controllers.png")
        body = text if text.endswith("\n") else text + "\n"
        record = {
            "controllers.png": sha256_of(png),
            "comparison.md": hashlib.sha256(body.encode()).hexdigest(),
        }
        files = " ".join(f"{name}={digest}" for name, digest in record.items())
        md = write_text(
            f"{body}<!-- written by jumper compare: {files} -->\n", staging / "comparison.md"
        )
        check_compare_folder(out, ())
        _move_in(out, [png, md], ())
        return [out / "controllers.png", out / "comparison.md"]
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
