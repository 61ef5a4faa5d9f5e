"""``jumper compare``'s folder: ``comparison.md`` with its table, and ``controllers.png``."""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import stat
import tempfile
from pathlib import Path

from ..exceptions import OutputError
from ..result import JumpResult
from .case import check_case_folder
from .files import check_owned, move_in, proven, sha256_of, tag, write_figure, write_text

COMPARE_FILES = ("comparison.md", "controllers.png")
"""The files at the top of a ``compare`` folder: ``comparison.md``'s last line records both."""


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
    owned |= proven(out, {k: v for k, v in record.items() if k == "controllers.png"})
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
    staging = Path(tempfile.mkdtemp(prefix=f".staging-{tag()}", dir=out))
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
        move_in(out, [png, md], ())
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
        height = s["measured_jump_height"]
        height = height if height is not None else float("nan")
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
