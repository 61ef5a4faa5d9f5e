"""A balance run in meshcat with the robot's own meshes: a self-contained HTML animation.

The robot's visual geometry is the URDF's (example-robot-data's meshes, read through
Pinocchio's geometry model and pinocchio's ``MeshcatVisualizer``); each frame places it from the
run's recorded ``q`` (never re-simulated). Drawn with it: the ground, the COM (a black sphere)
and each sole's CoP (a red sphere on the ground).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from wbc.robots import EXAMPLE_ROBOTS, example_robots_dir

from .balance import BalanceRun

if TYPE_CHECKING:  # a jump's run draws as a balance run does
    from .jump import JumpRun

FPS = 25.0
"""Frames per second of the animation [1/s] (it plays in real time)."""


def visual_model(run: BalanceRun | JumpRun) -> pin.GeometryModel:
    """The URDF's visual geometry of the run's robot (meshes from example-robot-data)."""
    relative, _ = EXAMPLE_ROBOTS[run.humanoid.name]
    robots = example_robots_dir()
    return pin.buildGeomFromUrdf(
        run.humanoid.model,
        str(robots / relative),
        pin.GeometryType.VISUAL,
        package_dirs=[str(robots.parent.parent)],
    )


def balance_html(run: BalanceRun | JumpRun, fps: float = FPS) -> str:
    """The run as one self-contained page (three.js and the meshes inlined), looping.

    ``run``: a :class:`BalanceRun` or a :class:`~sim.humanoid.jump.JumpRun` (its open soles'
    CoPs NaN: drawn under the ground).
    """
    from sim.viz.recording import recording_visualizer

    vis = recording_visualizer()  # the scene kept here: no server process
    anim, _ = draw(vis, run, fps)
    vis.set_animation(anim, play=True, repetitions=1000)
    return vis.static_html()


def serve_jump(run, port: int | None = None, loops: int | None = None, on_ready=None) -> None:
    """Play ``run`` live in meshcat on 127.0.0.1 (``jumper view --robot``).

    The static page's scene, served until ``loops`` plays or Ctrl-C
    (:func:`sim.viz.viewer.play_live`).
    """
    from sim.viz.viewer import check_loops, play_live

    check_loops(loops)
    play_live(lambda vis: draw(vis, run, FPS), port=port, loops=loops, on_ready=on_ready)


def draw(vis, run, fps: float = FPS):
    """Draw the run in ``vis``: the robot's meshes, the ground, the COM, the CoPs.

    Returns (the animation of its recorded ``q``, its length [s]).
    """
    import meshcat.animation
    import meshcat.geometry as g
    from pinocchio.visualize import MeshcatVisualizer
    from pinocchio.visualize.meshcat_visualizer import applyScalingOnHomegeneousTransform

    from .meshes import decimated_mesh

    model = run.humanoid.model
    visual = visual_model(run)
    data, vdata = model.createData(), visual.createData()
    step = max(1, int(round(1.0 / (fps * run.dt))))
    rows = range(0, len(run.t), step)
    viz = MeshcatVisualizer(model, pin.GeometryModel(), visual)
    viz.initViewer(viewer=vis)
    load_file = viz.loadMeshFromFile  # the meshes decimated (sim.humanoid.meshes), each once
    viz.loadMeshFromFile = lambda obj: decimated_mesh(obj) or load_file(obj)
    viz.loadViewerModel(rootNodeName=run.humanoid.name)
    vis["ground"].set_object(
        g.Box([3.0, 3.0, 0.01]), g.MeshLambertMaterial(color=0x9A9A9A, opacity=0.6)
    )
    vis["ground"].set_transform(_translation(0.0, 0.0, -0.005))
    vis["com"].set_object(g.Sphere(0.03), g.MeshLambertMaterial(color=0x111111))
    for side in ("left", "right"):
        vis[f"cop_{side}"].set_object(g.Sphere(0.015), g.MeshLambertMaterial(color=0xD01010))
    names = [viz.getViewerNodeName(o, pin.GeometryType.VISUAL) for o in visual.geometryObjects]
    anim = meshcat.animation.Animation(default_framerate=fps)
    sole_ids = [model.getFrameId(s.frame) for s in run.humanoid.soles]
    cops = run.cop
    for i, k in enumerate(rows):
        q = run.q[k]
        pin.framesForwardKinematics(model, data, q)
        pin.updateGeometryPlacements(model, data, visual, vdata)
        with anim.at_frame(vis, i) as frame:
            for name, obj, M in zip(names, visual.geometryObjects, vdata.oMg, strict=True):
                T = applyScalingOnHomegeneousTransform(M.homogeneous, obj.meshScale)
                frame[name].set_transform(T)
            frame["com"].set_transform(_translation(*run.com[k]))
            for side, fid in zip(("left", "right"), sole_ids, strict=True):
                local = np.array([*cops[side][k], 0.0])
                if not np.all(np.isfinite(local)):  # an open sole: its CoP under the ground
                    local = np.array([0.0, 0.0, -1.0])
                cop = data.oMf[fid].act(local)
                frame[f"cop_{side}"].set_transform(_translation(*cop))
    return anim, len(rows) / fps


def _translation(x: float, y: float, z: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T
