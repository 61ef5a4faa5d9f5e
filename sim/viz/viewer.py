"""meshcat: the jump as a self-contained HTML animation, in a notebook, or live in the browser.

The viewer reads the simulation's own trajectory (a :class:`~sim.result.JumpResult` or a
``trajectory.csv`` read back by :func:`~sim.trajectory.load_trajectory`); it never re-simulates.
Geometry comes from the URDF's visual elements (boxes and cylinders) through Pinocchio's
geometry model; each link is placed from the trajectory's flight coordinates ``q_xF ...
q_delta`` (:data:`~sim.schema.Q_COLUMNS`). Drawn with it: the ground, the COM (a black
sphere, ``com_x, com_z``), and in stance the ZMP (a red disc on the ground, ``zmp_x``) and the
ground-reaction force (a green arrow from the ZMP, ``grf_x, grf_z``; body weight is
:data:`GRF_ARROW_PER_WEIGHT` long).

- :func:`static_html` — one self-contained page (three.js inlined, no URL fetched), looping.
- :func:`show` — that page embedded in a notebook cell.
- :func:`serve` — a live meshcat server on 127.0.0.1, the jump replayed in real time.

Every meshcat server this module starts is a :class:`~sim.viz.meshcat_server.MeshcatServer`:
loopback only, and stopped before the function returns (or raises).
"""

from __future__ import annotations

import math
import os
import sys
import time
from dataclasses import dataclass

import numpy as np

from ..exceptions import InvalidParameter, ViewerError
from ..model_error import body_of
from ..result import JumpResult
from ..schema import Q_COLUMNS, Phase
from ..trajectory import load_trajectory

ROBOT_PREFIX = "jumper"
OVERLAY_PREFIX = "overlays"
LINKS = ("foot", "shank", "thigh", "trunk")
DEFAULT_FPS = 50.0
"""Frames per second of the animation and of the live replay [1/s]."""
MAX_FRAMES = 6000
"""The most frames an animation has: two minutes at :data:`DEFAULT_FPS` (the longest run,
``t_max`` = 60 s, is 3001). A two-row ``trajectory.csv`` spanning 3599 s built 180k frames
(each a forward kinematics and a meshcat message); it is refused before any is computed."""
MAX_LOOPS = 1_000_000
"""The most plays :func:`serve` (``jumper view --loops``) is asked for: of a 3 s jump, 35 days.
A larger count was sent to the page and failed there ("huge unsigned int") after the run."""
GRF_ARROW_PER_WEIGHT = 0.6
"""Length of the ground-reaction-force arrow for a force equal to the robot's weight [m]."""
OVERLAY_Y = -0.25
"""The overlays are drawn this far in front of the sagittal plane (towards the camera) [m], so
the body does not hide them (the trunk is 0.34 m deep)."""
CAMERA_FOV = 75.0
"""meshcat's default camera: vertical field of view [deg]."""

COM_COLOR = 0x111111
ZMP_COLOR = 0xD01010
GRF_COLOR = 0x1E9E3E
GROUND_COLOR = 0x9A9A9A
HEEL_COLOR = 0x1F5FD0
"""The heel-contact marker of a ``--foot human`` run (shown while the heel carries load)."""


def _as_result(result_or_path) -> JumpResult:
    if isinstance(result_or_path, JumpResult):
        return result_or_path
    if isinstance(result_or_path, str | os.PathLike):
        return load_trajectory(result_or_path)
    raise InvalidParameter(
        "result", type(result_or_path).__name__, "a JumpResult or the path of a trajectory.csv"
    )


# ---------------------------------------------------------------------------------------------
# what is drawn, frame by frame


@dataclass(frozen=True)
class Frame:
    """One drawn instant: world transforms (4x4) of the links and the overlays.

    Attributes:
        time: trajectory time [s].
        links: {link name: transform of its visual}.
        com: transform of the COM sphere.
        zmp: transform of the ZMP disc, ``None`` when there is no ZMP (flight).
        grf: transform of the GRF arrow (at the ZMP, its z axis along the force), ``None``
            when there is no ground force.
        grf_length: length of the arrow [m] (:data:`GRF_ARROW_PER_WEIGHT` per body weight).
        heel: a ``--foot human`` run's heel-contact marker (at the heel, on the ground), while
            the heel carries load; ``None`` otherwise, and in the toe-only runs.
    """

    time: float
    links: dict
    com: np.ndarray
    zmp: np.ndarray | None
    grf: np.ndarray | None
    grf_length: float = 0.0
    heel: np.ndarray | None = None


def _geometry(models):
    import pinocchio as pin

    return pin.buildGeomFromUrdf(models.flight, str(models.urdf_path), pin.GeometryType.VISUAL)


# three.js cylinders run along y; URDF cylinders (and our arrow) along z
_Y_TO_Z = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]], dtype=float)


def _rgb(color) -> int:
    color = np.asarray(color)
    return int(color[0] * 255) << 16 | int(color[1] * 255) << 8 | int(color[2] * 255)


def _meshcat_object(geom_object):
    import meshcat.geometry as g

    shape = geom_object.geometry
    color = np.asarray(geom_object.meshColor)
    material = g.MeshLambertMaterial(color=_rgb(color), opacity=float(color[3]))
    name = type(shape).__name__
    if name == "Box":
        return g.Box(list(2.0 * np.asarray(shape.halfSide))), material, np.eye(4)
    if name == "Cylinder":
        return g.Cylinder(2.0 * shape.halfLength, shape.radius), material, _Y_TO_Z
    raise ValueError(f"unsupported visual geometry {name} (boxes and cylinders only)")


def _link_name(geom_object) -> str:
    return geom_object.name.rsplit("_", 1)[0]


def _half_extents(geom_object) -> np.ndarray:
    shape = geom_object.geometry
    if type(shape).__name__ == "Box":
        return np.asarray(shape.halfSide, dtype=float)
    return np.array([shape.radius, shape.radius, shape.halfLength])


def _translation(x, y, z) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def _weight(models) -> float:
    import pinocchio as pin

    return pin.computeTotalMass(models.flight) * 9.81


def compute_frames(result: JumpResult, fps: float = DEFAULT_FPS, models=None) -> list[Frame]:
    """Sample the trajectory at ``fps`` and place every drawn object (forward kinematics).

    Row k of the trajectory is drawn at time ``t[k]``; frame i shows the first row at or after
    ``t[0] + i / fps``, so the frames play in real time at ``fps``.
    """
    import pinocchio as pin

    times = frame_times(result, fps)
    models = models or body_of(result.summary)
    geom = _geometry(models)
    model = models.flight
    data = model.createData()
    gdata = geom.createData()
    weight = _weight(models)
    col = {name: i for i, name in enumerate(result.columns)}
    q_index = [col[name] for name in Q_COLUMNS]
    t = result.column("t")
    rows = np.searchsorted(t, times - 1e-12).clip(0, len(t) - 1)

    def value(row, name):
        return row[col[name]] if name in col else math.nan

    fixes = [(_link_name(obj), _meshcat_object(obj)[2]) for obj in geom.geometryObjects]
    frames = []
    for time_, k in zip(times, rows, strict=True):
        row = result.rows[k]
        q = np.array([row[i] for i in q_index], dtype=float)
        if not np.all(np.isfinite(q)):  # a JumpResult built by hand (the reader refuses it)
            name = Q_COLUMNS[int(np.flatnonzero(~np.isfinite(q))[0])]
            raise ViewerError(
                f"row {k} (t = {t[k]:g} s): {name} = {q[Q_COLUMNS.index(name)]}: expected a "
                "finite coordinate"
            )
        pin.forwardKinematics(model, data, q)
        pin.updateGeometryPlacements(model, data, geom, gdata)
        links = {link: gdata.oMg[i].homogeneous @ fix for i, (link, fix) in enumerate(fixes)}
        if "com_x" in col:
            com_x, com_z = value(row, "com_x"), value(row, "com_z")
        else:  # a trajectory without COM columns: compute it from q
            com = pin.centerOfMass(model, data, q)
            com_x, com_z = com[0], com[2]
        com = _translation(com_x, OVERLAY_Y, com_z)
        zmp_x = value(row, "zmp_x")
        stance = row[col["phase"]] != Phase.FLIGHT and math.isfinite(zmp_x)
        # the disc is a cylinder (three.js: along y) turned to stand on the ground
        zmp = _translation(zmp_x, OVERLAY_Y, 0.005) @ _Y_TO_Z if stance else None
        grf, length = None, 0.0
        fx, fz = value(row, "grf_x"), value(row, "grf_z")
        norm = math.hypot(fx, fz) if math.isfinite(fx) and math.isfinite(fz) else 0.0
        if stance and norm > 1e-3 * weight:
            angle = math.atan2(fx, fz)  # about +y: z towards +x
            c, s = math.cos(angle), math.sin(angle)
            rotation = np.array([[c, 0, s, 0], [0, 1, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1]])
            length = GRF_ARROW_PER_WEIGHT * norm / weight
            grf = _translation(zmp_x, OVERLAY_Y, 0.0) @ rotation
        heel = None
        if value(row, "f_heel_z") > 1e-3 * weight:  # NaN (no such column): never
            heel = _translation(value(row, "heel_x"), OVERLAY_Y, 0.012) @ _Y_TO_Z
        frames.append(Frame(float(time_), links, com, zmp, grf, length, heel))
    return frames


def frame_times(result: JumpResult, fps: float = DEFAULT_FPS) -> np.ndarray:
    """The times of the frames of ``result`` at ``fps``, checked before any frame is drawn.

    Raises:
        InvalidParameter: ``fps`` is not a positive number.
        ViewerError: the trajectory would be more than :data:`MAX_FRAMES` frames at ``fps``.
    """
    if not (isinstance(fps, int | float) and math.isfinite(fps) and fps > 0):
        raise InvalidParameter("fps", fps, "a positive number of frames per second")
    t = result.column("t")
    span = float(t[-1] - t[0])
    intervals = span * fps + 1e-9
    if not intervals < MAX_FRAMES:  # NaN and inf too
        count = f"{math.floor(intervals) + 1}" if math.isfinite(intervals) else "unbounded"
        raise ViewerError(
            f"the trajectory spans {span:.6g} s: {count} frames at {fps:g} frames/s; an "
            f"animation has at most {MAX_FRAMES} frames ({(MAX_FRAMES - 1) / fps:.6g} s at "
            "that rate)"
        )
    return t[0] + np.arange(int(math.floor(intervals)) + 1) / fps


def check_loops(loops) -> None:
    """``loops`` of :func:`serve`: None (forever) or a whole number in 1..:data:`MAX_LOOPS`."""
    if loops is not None and not (
        isinstance(loops, int) and not isinstance(loops, bool) and 1 <= loops <= MAX_LOOPS
    ):
        raise InvalidParameter(
            "loops", loops, f"a whole number in 1..{MAX_LOOPS} (or None: forever)"
        )


def _extent(frames: list[Frame], models) -> tuple[np.ndarray, np.ndarray]:
    """World x-z box (lower, upper corners) holding every link in every frame, and the ground."""
    geom = _geometry(models)
    half = {_link_name(o): _half_extents(o) for o in geom.geometryObjects}
    fixes = {_link_name(o): _meshcat_object(o)[2] for o in geom.geometryObjects}
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    lower = np.array([np.inf, 0.0])
    upper = np.array([-np.inf, 0.0])
    for frame in frames:
        for link, T in frame.links.items():
            placement = T @ np.linalg.inv(fixes[link])
            corners = (placement[:3, :3] @ (signs * half[link]).T).T + placement[:3, 3]
            lower = np.minimum(lower, corners[:, [0, 2]].min(axis=0))
            upper = np.maximum(upper, corners[:, [0, 2]].max(axis=0))
    return lower, upper


# ---------------------------------------------------------------------------------------------
# the meshcat scene


def _human(frames: list[Frame]) -> bool:
    """Frames of a ``--foot human`` run (a heel contact somewhere)."""
    return any(f.heel is not None for f in frames)


def build_scene(vis, models, frames: list[Frame] | None = None):
    """Add the links, ground, overlays, camera and lighting to a meshcat visualizer.

    The camera looks along +y at the sagittal plane (x to the right, z up), from far enough to
    hold the whole motion of ``frames``; the scene is shifted so that the middle of the motion
    is at meshcat's orbit target (the origin, which meshcat 0.3.2 cannot move).
    """
    import meshcat.geometry as g

    geom = _geometry(models)
    skin = None
    for obj in geom.geometryObjects:
        shape, material, _ = _meshcat_object(obj)
        vis[f"{ROBOT_PREFIX}/{_link_name(obj)}"].set_object(shape, material)
        if _link_name(obj) == "shank":
            skin = material
    # a head on the trunk, and the joints closed by spheres, as children of the links' visuals
    # (their local frames: a cylinder's axis is its y, the trunk box's its z; each visual is
    # centred on its segment): they move with the links, no frame of their own
    half = {_link_name(o): _half_extents(o) for o in geom.geometryObjects}
    for link, name, radius, offset in (
        ("shank", "ankle", 0.052, (0.0, -half["shank"][2], 0.0)),
        ("thigh", "knee", 0.08, (0.0, -half["thigh"][2], 0.0)),
        ("trunk", "hip", 0.09, (0.0, 0.0, -half["trunk"][2])),
        ("trunk", "head", 0.11, (0.0, 0.0, half["trunk"][2] + 0.12)),
    ):
        node = vis[f"{ROBOT_PREFIX}/{link}/{name}"]
        node.set_object(g.Sphere(radius), skin)
        node.set_transform(_translation(*offset))
    vis["ground"].set_object(g.Box([6.0, 1.2, 0.04]), g.MeshLambertMaterial(color=GROUND_COLOR))
    vis["ground"].set_transform(_translation(0.0, 0.0, -0.02))
    overlays = vis[OVERLAY_PREFIX]
    overlays["com"].set_object(g.Sphere(0.04), g.MeshLambertMaterial(color=COM_COLOR))
    overlays["zmp"].set_object(g.Cylinder(0.01, 0.045), g.MeshLambertMaterial(color=ZMP_COLOR))
    arrow = g.MeshLambertMaterial(color=GRF_COLOR)
    # a unit arrow along its node's z: shaft 0..0.8, head 0.8..1; the node is scaled along z
    overlays["grf/shaft"].set_object(g.Cylinder(0.8, 0.012), arrow)
    overlays["grf/shaft"].set_transform(_translation(0, 0, 0.4) @ _Y_TO_Z)
    overlays["grf/head"].set_object(g.Cylinder(0.2, radiusTop=0.0, radiusBottom=0.035), arrow)
    overlays["grf/head"].set_transform(_translation(0, 0, 0.9) @ _Y_TO_Z)
    if frames and _human(frames):
        heel = g.MeshLambertMaterial(color=HEEL_COLOR)
        overlays["heel"].set_object(g.Cylinder(0.024, 0.03), heel)

    lower, upper = (np.array([-0.5, 0.0]), np.array([0.5, 1.8]))
    if frames:
        lower, upper = _extent(frames, models)
    center = 0.5 * (lower + upper)
    half_width, half_height = 0.5 * (upper - lower) + 0.15
    tan = math.tan(math.radians(CAMERA_FOV / 2))
    # fit the motion's box in the view (aspect >= 1.3 assumed), measured from the front of the
    # body and the overlays, which stand up to 0.3 m closer to the camera than the plane y = 0
    distance = 0.3 + max(1.5, half_height / tan, half_width / (1.3 * tan))
    vis.set_transform(_translation(-center[0], 0.0, -center[1]))
    # /Cameras/default/rotated is a three.js y-up frame: (x, y, z) there is world (x, -z, y);
    # +z there is world -y, so the camera stands on -y and looks along +y
    vis["/Cameras/default/rotated/<object>"].set_property("position", [0.0, 0.0, distance])
    vis["/Grid"].set_property("visible", False)
    vis["/Axes"].set_property("visible", False)
    vis["/Background"].set_property("visible", False)  # white: the robot's colours stand out
    return geom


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


def overlay_html(result, frames, fps: float) -> str:
    """The page's legend, its clock (time and phase) and the end of a failed run, in HTML.

    A script reads the animation's time (its actions' time, frames at ``fps``) and shows
    the trajectory time and phase of the frame on screen; on the last frame of a run that did
    not land, a banner says how it ended and why.
    """
    import html
    import json

    times = result.column("t")
    phases = result.column("phase")
    index = np.searchsorted(times, [f.time for f in frames]).clip(0, len(times) - 1)
    index[-1] = len(times) - 1  # the last frame stands for the run's end (its last row)
    frame_phases = [PHASE_LABEL.get(str(phases[i]), str(phases[i])) for i in index]
    if "support" in result.columns:  # a human-foot run: the support too (flat, toe, none)
        supports = result.column("support")
        frame_phases = [
            f"{label}, {SUPPORT_LABEL.get(str(supports[i]), str(supports[i]))}"
            for label, i in zip(frame_phases, index, strict=True)
        ]
    s = result.summary  # empty for a trajectory.csv read back without its summary.json
    status = str(s.get("status", ""))
    data = {
        "fps": fps,
        "times": [round(float(f.time), 4) for f in frames[:-1]] + [round(float(times[-1]), 4)],
        "phases": frame_phases,
        "status": status,
        "end": ""
        if status in ("", "landed")
        else f"{status.replace('_', ' ')}: {s.get('reason', '')}",
    }
    title = "a jump read back from its trajectory.csv"
    if "controller" in s:
        title = f"{s['controller']} · {s.get('contact', '?')} contact · {s.get('solver', '?')}"
    if s.get("foot") == "human":
        title += " · human foot"
    title = html.escape(title)
    human = "support" in result.columns
    swatch = "display:inline-block;width:12px;height:12px;margin-right:6px;vertical-align:middle"
    legend = (
        f'<div id="jumper-legend" style="{BOX};left:12px">'
        f"<b>{title}</b><br>"
        f'<span style="{swatch};border-radius:6px;background:{_hex(COM_COLOR)}"></span>COM<br>'
        f'<span style="{swatch};border-radius:6px;background:{_hex(ZMP_COLOR)};height:5px"></span>'
        f"{'CoP' if human else 'ZMP'} (in stance)<br>"
        f'<span style="{swatch};background:{_hex(GRF_COLOR)};width:4px;height:14px"></span>'
        f"ground force (arrow: {GRF_ARROW_PER_WEIGHT} m per body weight)"
        + (
            f'<br><span style="{swatch};background:{_hex(HEEL_COLOR)};height:6px"></span>'
            "heel on the ground (loaded)"
            if human
            else ""
        )
        + "</div>"
    )
    # below meshcat's "Open Controls" bar (top right)
    clock = (
        f'<div id="jumper-clock" style="{BOX};right:12px;top:30px;font-size:16px">t = 0.000 s</div>'
    )
    end = (
        f'<div id="jumper-end" style="{BOX};left:50%;transform:translateX(-50%);top:auto;'
        'bottom:16px;display:none;color:#fff;background:rgba(200,20,20,0.85);font-size:16px">'
        "</div>"
    )
    payload = json.dumps(data).replace("</", "<\\/")  # "</" never ends the script early
    script = (
        "<script>(function () {"
        f"const J = {payload};"
        "const clock = document.getElementById('jumper-clock');"
        "const end = document.getElementById('jumper-end');"
        "end.textContent = J.end;"
        "function show() {"
        "  const a = (typeof viewer !== 'undefined') ? viewer.animator : null;"
        # the actions' own time: also right after a seek while paused (a.time is the display's)
        "  const time = a ? a.actions.reduce((m, x) => Math.max(m, x.time), 0) : 0;"
        "  const k = Math.max(0, Math.min(J.times.length - 1, Math.round(time * J.fps)));"
        "  clock.textContent = 't = ' + J.times[k].toFixed(3) + ' s · ' + J.phases[k];"
        "  end.style.display = (J.end && k === J.times.length - 1) ? 'block' : 'none';"
        "}"
        "setInterval(show, 50); show();"
        "})();</script>"
    )
    return legend + clock + end + script


BOX = (
    "position:fixed;top:12px;padding:8px 10px;background:rgba(255,255,255,0.88);"
    "border:1px solid #999;border-radius:4px;font:13px/1.5 sans-serif;color:#111;z-index:10"
)


def animation(vis, frames: list[Frame], fps: float):
    """The frames as one ``meshcat.animation.Animation`` (frame ``i`` at ``i / fps`` s).

    Sent with ``vis.set_animation``, it plays in the browser, and meshcat's "Open Controls"
    panel (Animations) plays, pauses and scrubs it: in the static page and in the live viewer.
    """
    import meshcat.animation as ma

    anim = ma.Animation(default_framerate=fps)
    human = _human(frames)
    for i, frame in enumerate(frames):
        with anim.at_frame(vis, i) as f:
            for link, T in frame.links.items():
                f[f"{ROBOT_PREFIX}/{link}"].set_transform(T)
            f[f"{OVERLAY_PREFIX}/com"].set_transform(frame.com)
            zmp = f[f"{OVERLAY_PREFIX}/zmp"]
            zmp.set_property("visible", "boolean", frame.zmp is not None)
            if frame.zmp is not None:
                zmp.set_transform(frame.zmp)
            grf = f[f"{OVERLAY_PREFIX}/grf"]
            grf.set_property("visible", "boolean", frame.grf is not None)
            if frame.grf is not None:
                grf.set_transform(frame.grf)
                grf.set_property("scale", "vector3", [1.0, 1.0, frame.grf_length])
            if human:
                heel = f[f"{OVERLAY_PREFIX}/heel"]
                heel.set_property("visible", "boolean", frame.heel is not None)
                if frame.heel is not None:
                    heel.set_transform(frame.heel)
    return anim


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
    from .meshcat_server import MeshcatServer

    result = _as_result(result)
    frame_times(result, fps)  # bounded before the robot is loaded
    models = models or body_of(result.summary)
    frames = compute_frames(result, fps, models)
    with MeshcatServer(port=0) as server:
        vis = server.visualizer()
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
            (on_ready or _print_url)(server.web_url)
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
