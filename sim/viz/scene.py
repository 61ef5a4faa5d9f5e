"""The jump as a meshcat scene: each frame's link and overlay transforms, the scene, the animation.

Geometry comes from the URDF's visual elements (boxes and cylinders) through Pinocchio's
geometry model; each link is placed from the trajectory's flight coordinates ``q_xF ...
q_delta`` (:data:`~sim.schema.Q_COLUMNS`). Drawn with it: the ground, the COM (a black
sphere, ``com_x, com_z``), and in stance the ZMP (a red disc on the ground, ``zmp_x``) and the
ground-reaction force (a green arrow from the ZMP, ``grf_x, grf_z``; body weight is
:data:`GRF_ARROW_PER_WEIGHT` long).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..exceptions import InvalidParameter, ViewerError
from ..model_error import body_of
from ..result import JumpResult
from ..schema import Q_COLUMNS, Phase

ROBOT_PREFIX = "jumper"
OVERLAY_PREFIX = "overlays"
LINKS = ("foot", "shank", "thigh", "trunk")
DEFAULT_FPS = 50.0
"""Frames per second of the animation and of the live replay [1/s]."""
MAX_FRAMES = 6000
"""The most frames an animation has: two minutes at :data:`DEFAULT_FPS` (the longest run,
``t_max`` = 60 s, is 3001). A two-row ``trajectory.csv`` spanning 3599 s built 180k frames
(each a forward kinematics and a meshcat message); it is refused before any is computed."""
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
