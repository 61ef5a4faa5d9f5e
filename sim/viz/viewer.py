"""meshcat: the jump as a self-contained HTML animation, in a notebook, or live in the browser.

The viewer reads the simulation's own trajectory (a :class:`~sim.result.JumpResult` or a
``trajectory.csv`` read back by :func:`~sim.trajectory.load_trajectory`); it never re-simulates.
The scene and its frames are :mod:`sim.viz.scene`'s, the legend and clock
:mod:`sim.viz.overlay`'s.

- :func:`static_html` — one self-contained page (three.js inlined, no URL fetched), looping.
- :func:`show` — that page embedded in a notebook cell.
- :func:`serve` — a live meshcat server on 127.0.0.1, the jump replayed in real time.

The static page is drawn in this process (:mod:`sim.viz.recording`); every meshcat server
this module starts (live) is a :class:`~sim.viz.meshcat_server.MeshcatServer`:
loopback only, and stopped before the function returns (or raises).
"""

from __future__ import annotations

import os
import sys
import time

from ..exceptions import InvalidParameter, ViewerError
from ..model_error import body_of
from ..result import JumpResult
from ..trajectory import load_trajectory
from .overlay import PHASE_LABEL, SUPPORT_LABEL, overlay_html
from .scene import (
    COM_COLOR,
    DEFAULT_FPS,
    GRF_ARROW_PER_WEIGHT,
    GRF_COLOR,
    HEEL_COLOR,
    LINKS,
    MAX_FRAMES,
    ZMP_COLOR,
    Frame,
    animation,
    build_scene,
    compute_frames,
    frame_times,
)

MAX_LOOPS = 1_000_000
"""The most plays :func:`serve` (``jumper view --loops``) is asked for: of a 3 s jump, 35 days.
A larger count was sent to the page and failed there ("huge unsigned int") after the run."""

__all__ = [
    "COM_COLOR",
    "DEFAULT_FPS",
    "GRF_ARROW_PER_WEIGHT",
    "GRF_COLOR",
    "HEEL_COLOR",
    "LINKS",
    "MAX_FRAMES",
    "MAX_LOOPS",
    "PHASE_LABEL",
    "SUPPORT_LABEL",
    "ZMP_COLOR",
    "Frame",
    "check_loops",
    "compute_frames",
    "frame_times",
    "load_trajectory",
    "overlay_html",
    "play_live",
    "serve",
    "show",
    "static_html",
]


def _as_result(result_or_path) -> JumpResult:
    if isinstance(result_or_path, JumpResult):
        return result_or_path
    if isinstance(result_or_path, str | os.PathLike):
        return load_trajectory(result_or_path)
    raise InvalidParameter(
        "result", type(result_or_path).__name__, "a JumpResult or the path of a trajectory.csv"
    )


def check_loops(loops) -> None:
    """``loops`` of :func:`serve`: None (forever) or a whole number in 1..:data:`MAX_LOOPS`."""
    if loops is not None and not (
        isinstance(loops, int) and not isinstance(loops, bool) and 1 <= loops <= MAX_LOOPS
    ):
        raise InvalidParameter(
            "loops", loops, f"a whole number in 1..{MAX_LOOPS} (or None: forever)"
        )


def static_html(result, fps: float = DEFAULT_FPS, models=None) -> str:
    """Return a self-contained page (no URL fetched) with the jump as a looping animation.

    Over the 3-D view: a legend (the run, the COM, ZMP and ground-force marks), the clock (the
    trajectory's time and phase of the frame shown) and, on the last frame of a run that did not
    land, how and why it ended (:func:`overlay_html`). meshcat's "Open Controls" panel pauses,
    plays and scrubs the animation (Animations, default: play, pause, time).

    Args:
        result: a :class:`~sim.simulator.JumpResult`, or the path of a ``trajectory.csv``.
        fps: animation frames per second [1/s]; the animation plays in real time.
        models: :func:`wbc.jumper.load_models` of the robot (loaded when ``None``).
    """
    from .recording import recording_visualizer

    result = _as_result(result)
    frame_times(result, fps)  # bounded before the robot is loaded
    models = models or body_of(result.summary)
    frames = compute_frames(result, fps, models)
    vis = recording_visualizer()  # the scene kept here: no server process
    build_scene(vis, models, frames)
    vis.set_animation(animation(vis, frames, fps), play=True, repetitions=1000)
    page = vis.static_html()
    # the legend, the clock (time, phase) and a failed run's end, over the 3-D pane
    head, body, tail = page.rpartition("</body>")
    return head + overlay_html(result, frames, fps) + body + tail


def show(result_or_path, height: int = 480, fps: float = DEFAULT_FPS, models=None):
    """The animation embedded in a notebook cell (an iframe holding :func:`static_html`).

    Args:
        result_or_path: a :class:`~sim.simulator.JumpResult`, or the path of a
            ``trajectory.csv`` (or of the folder holding it).
        height: height of the embedded view [px].

    Returns:
        An ``IPython.display.HTML`` object: the last expression of a cell displays it. Its
        ``data`` is the iframe's HTML; the page needs no server and no network.
    """
    from html import escape

    from IPython.display import HTML

    if not (isinstance(height, int) and height > 0):
        raise InvalidParameter("height", height, "a positive number of pixels")
    page = static_html(_as_result(result_or_path), fps=fps, models=models)
    return HTML(
        f'<div style="height: {height}px; width: 100%; overflow: hidden; resize: both">'
        f'<iframe srcdoc="{escape(page, quote=True)}" '
        'style="width: 100%; height: 100%; border: none"></iframe></div>'
    )


# ---------------------------------------------------------------------------------------------
# live


def serve(
    result_or_path,
    port: int | None = None,
    loops: int | None = None,
    fps: float = DEFAULT_FPS,
    models=None,
    on_ready=None,
) -> None:
    """Play the jump in a live meshcat viewer on 127.0.0.1, with pause and scrub.

    Starts a loopback-only meshcat server whose page carries the static page's legend, clock
    (time and phase) and end banner (:func:`overlay_html`), draws the scene and sends the jump
    as one animation (:func:`animation`): the browser plays it in real time, and meshcat's
    "Open Controls" panel (Animations) pauses, plays and scrubs it. The server stays up for
    ``loops`` plays of the jump (``None``: until interrupted), answering a heartbeat every
    :data:`HEARTBEAT` seconds, and is always stopped on return, on Ctrl-C
    (``KeyboardInterrupt`` is re-raised) and on error.

    Args:
        result_or_path: a :class:`~sim.simulator.JumpResult` or the path of a trajectory.csv.
        port: HTTP port of the page (``None``: the first free one from 7000; ``0``: any).
        loops: plays of the jump, 1..:data:`MAX_LOOPS`; ``None`` loops until interrupted.
        on_ready: called with the page's URL once the scene is drawn (default: print it).

    Raises:
        ViewerError: the server did not start (for instance, the port is in use), or stopped
            answering (it died) while the page was up; the jump would be more than
            :data:`MAX_FRAMES` frames (:func:`frame_times`, before the server starts).
        InvalidParameter: ``loops``, ``port`` or ``fps`` out of range.
    """
    check_loops(loops)
    if port is not None and not (isinstance(port, int) and 0 <= port <= 65535):
        raise InvalidParameter("port", port, "a TCP port number in 0..65535")
    result = _as_result(result_or_path)
    frame_times(result, fps)  # bounded before the robot is loaded
    models = models or body_of(result.summary)
    frames = compute_frames(result, fps, models)
    overlay = overlay_html(result, frames, fps)

    def draw(vis):
        build_scene(vis, models, frames)
        return animation(vis, frames, fps), len(frames) / fps

    play_live(draw, port=port, loops=loops, overlay=overlay, on_ready=on_ready)


def play_live(draw, port: int | None, loops: int | None, overlay=None, on_ready=None) -> None:
    """Serve ``draw(vis) -> (animation, length [s])`` live on 127.0.0.1 for ``loops`` plays.

    The page plays the animation on its own; the server stays up for the plays asked for
    (``None``: until interrupted), answering a heartbeat every :data:`HEARTBEAT` seconds, and
    is always stopped on return, on Ctrl-C and on error (the jumper's :func:`serve` and a
    humanoid's, :func:`sim.humanoid.view.serve_jump`).

    Raises:
        ViewerError: the server did not start, or stopped answering while the page was up.
    """
    import zmq

    from .meshcat_server import MeshcatServer

    with MeshcatServer(port=port, overlay=overlay) as server:
        try:
            vis = server.visualizer(REPLY_TIMEOUT)
            anim, length = draw(vis)
            plays = LIVE_REPETITIONS if loops is None else loops
            vis.set_animation(anim, play=True, repetitions=plays)
            url = server.web_url
            if url is None:  # pragma: no cover - a started server has its URL
                raise ViewerError(f"the meshcat server (pid {server.pid}) gave no URL")
            (on_ready or _print_url)(url)
            until = None if loops is None else time.monotonic() + loops * length
            while until is None or time.monotonic() < until:
                wait = HEARTBEAT if until is None else min(HEARTBEAT, until - time.monotonic())
                time.sleep(max(wait, 0.0))
                _heartbeat(vis)
        except zmq.ZMQError as exc:  # no reply within REPLY_TIMEOUT: the server is gone
            raise ViewerError(
                f"the meshcat server (pid {server.pid}) stopped answering: {exc}"
            ) from None


def _heartbeat(vis) -> None:
    """Ask the server for its URL and wait for the answer (raises zmq.ZMQError on timeout)."""
    socket = vis.window.zmq_socket
    socket.send(b"url")
    socket.recv()


HEARTBEAT = 1.0
"""Seconds between two checks that the live viewer's server still answers."""

LIVE_REPETITIONS = 1_000_000
"""Plays of the jump in a live viewer asked to loop until interrupted."""

REPLY_TIMEOUT = 30.0
"""Seconds :func:`serve` waits for the meshcat server's reply to a drawing command."""


def _print_url(url: str) -> None:
    print(f"meshcat viewer at {url} (Ctrl-C stops it)", flush=True)
    sys.stdout.flush()
