"""The page's legend, clock and end banner over the 3-D view, from ``overlay.html``."""

from __future__ import annotations

import html
import json
from importlib import resources
from string import Template

import numpy as np

from .scene import COM_COLOR, GRF_ARROW_PER_WEIGHT, GRF_COLOR, HEEL_COLOR, ZMP_COLOR, Frame

SUPPORT_LABEL = {"flat": "foot flat", "toe": "on the toe", "none": "airborne"}
"""The clock's words for a human-foot run's ``support``."""

PHASE_LABEL = {
    "push_off": "push-off",
    "flight": "flight",
    "landing": "landing",
    "rest": "at rest",
    "fallen": "fallen",
}


def _hex(color: int) -> str:
    return f"#{color:06x}"


def _template() -> Template:
    return Template(resources.files(__package__).joinpath("overlay.html").read_text("utf-8"))


def overlay_html(result, frames: list[Frame], fps: float) -> str:
    """The page's legend, its clock (time and phase) and the end of a failed run, in HTML.

    The page's script reads, each time the viewer renders, the time at which the animator
    posed that frame (frames at ``fps``) and shows that frame's trajectory time and phase; on
    the last frame of a run that did not land, a banner says how it ended and why.
    """
    times = result.column("t")
    phases = result.column("phase")
    index = np.searchsorted(times, [f.time for f in frames]).clip(0, len(times) - 1)
    index[-1] = len(times) - 1  # the last frame stands for the run's end (its last row)
    frame_phases = [PHASE_LABEL.get(str(phases[i]), str(phases[i])) for i in index]
    human = "support" in result.columns
    if human:  # a human-foot run: the support too (flat, toe, none)
        supports = result.column("support")
        frame_phases = [
            f"{label}, {SUPPORT_LABEL.get(str(supports[i]), str(supports[i]))}"
            for label, i in zip(frame_phases, index, strict=True)
        ]
    s = result.summary  # empty for a trajectory.csv read back without its summary.json
    status = str(s.get("status", ""))
    end = "" if status in ("", "landed") else f"{status.replace('_', ' ')}: {s.get('reason', '')}"
    if s.get("target_missed"):  # whatever the status: the rise it made against the one asked
        measured = s.get("measured_jump_height")
        rise = "no flight" if measured is None else f"rose {measured:.3f} m"
        missed = f"target missed: {rise} of the {s['requested_jump_height']:.3f} m asked"
        end = f"{end} · {missed}" if end else missed
    data = {
        "fps": fps,
        "times": [round(float(f.time), 4) for f in frames[:-1]] + [round(float(times[-1]), 4)],
        "phases": frame_phases,
        "status": status,
        "end": end,
    }
    title = "a jump read back from its trajectory.csv"
    if "controller" in s:
        title = f"{s['controller']} · {s.get('contact', '?')} contact · {s.get('solver', '?')}"
    if s.get("foot") == "human":
        title += " · human foot"
    heel = (
        f'<br><span class="jumper-swatch" style="background: {_hex(HEEL_COLOR)}; height: 6px">'
        "</span>heel on the ground (loaded)"
    )
    return _template().substitute(
        title=html.escape(title),
        com_color=_hex(COM_COLOR),
        zmp_color=_hex(ZMP_COLOR),
        grf_color=_hex(GRF_COLOR),
        zmp_word="CoP" if human else "ZMP",
        arrow=GRF_ARROW_PER_WEIGHT,
        heel=heel if human else "",
        payload=json.dumps(data).replace("</", "<\\/"),  # "</" never ends the script early
    )
