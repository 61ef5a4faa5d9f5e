"""talos and g1 stand, squat and take a push on Pinocchio's constrained dynamics, within their
soles, cones, efforts and ranges on every tick (sim.humanoid)."""

from __future__ import annotations

import time

import numpy as np
import pytest

import wbc
from sim.humanoid import load_humanoid, simulate_balance

pytestmark = pytest.mark.skipif(
    not wbc.compiled_available(), reason=f"wbc._core not built: {wbc.compiled_import_error()}"
)

PUSH_TIME = 0.3


@pytest.fixture(scope="module", params=["talos", "g1"])
def robot(request):
    return load_humanoid(request.param)


@pytest.fixture(scope="module")
def runs(robot):
    return {
        "stand": simulate_balance(robot, "stand", duration=0.5),
        "squat": simulate_balance(robot, "squat"),
        "push": simulate_balance(robot, "push", push_time=PUSH_TIME, duration=PUSH_TIME + 2.5),
    }


@pytest.mark.parametrize("scenario", ["stand", "squat", "push"])
def test_every_tick_is_solved_inside_the_soles_cones_efforts_and_ranges(runs, scenario):
    run = runs[scenario]
    c = run.checks()
    weight = run.humanoid.weight
    assert c["solved"] == c["steps"]
    for prefix in ("", "sim_"):  # the QP's forces, and the simulation's
        assert c[f"{prefix}cop_margin"] >= -1e-9
        assert c[f"{prefix}cone_margin"] >= -1e-9 * weight
        assert c[f"{prefix}normal_min"] >= 10.0 - 1e-9 * weight  # the limit's least normal force
    assert c["torque_margin"] >= -1e-9 * run.humanoid.model.effortLimit.max()
    assert c["range_margin"] >= -1e-9
    # the simulation applied the forces the QP commanded (the same model: its constrained
    # dynamics with the QP's torques gives the QP's forces)
    for side in ("left", "right"):
        np.testing.assert_allclose(run.sim_forces[side], run.forces[side], atol=1e-6 * weight)
    assert c["sole_drift_max"] < 2e-3  # the rigid contacts' numerical drift (no corrector)


def test_the_squat_goes_down_and_back_up(runs):
    run = runs["squat"]
    z0 = run.com[0, 2]
    assert run.com[:, 2].min() == pytest.approx(z0 - 0.15, abs=5e-3)
    assert abs(run.com[-1, 2] - z0) < 5e-3
    assert np.abs(run.com[:, 2] - run.com_ref[:, 2]).max() < 5e-3


def test_the_push_is_recovered_within_two_seconds(runs):
    run = runs["push"]
    k = run.push_step
    assert np.linalg.norm(run.v[k + 1, :2] - run.v[k - 1, :2]) > 0.1  # the push happened
    dev = np.linalg.norm(run.com[:, :2] - run.com[0, :2], axis=1)
    assert dev[k:].max() > 0.01  # it moved the COM by more than a centimetre
    back = run.t >= PUSH_TIME + 2.0
    assert dev[back].max() < 0.01


SCENE = """
const robot = viewer.scene_tree.children['meshcat'].children[arguments[0]];
const com = viewer.scene_tree.children['meshcat'].children['com'];
let meshes = 0;
robot.object.traverse(o => { if (o.isMesh) meshes += 1; });
com.object.updateMatrixWorld(true);
return {meshes: meshes,
        com: Array.from(com.object.matrixWorld.elements)};
"""


@pytest.mark.browser
def test_the_balance_page_shows_the_robots_meshes_moving_in_chromium(tmp_path):
    """The self-contained page of a squat: every visual geometry of talos is a mesh loaded,
    drawn on the screen (the picture changes when the robot is hidden), the COM
    mark moves as the animation plays, and the page logs no error."""
    from sim.humanoid.view import balance_html, visual_model

    from .test_viewer import chromium, js_errors

    run = simulate_balance("talos", "squat", duration=0.6)
    page = tmp_path / "talos.html"
    page.write_text(balance_html(run))
    assert page.stat().st_size < 3e6  # the meshes decimated (11.8 MB at full size)
    with chromium(page_load_timeout=120) as driver:
        driver.get(page.as_uri())
        scene = wait_for_meshes(driver, "talos", len(visual_model(run).geometryObjects))
        shown = driver.get_screenshot_as_png()
        driver.execute_script(
            "viewer.scene_tree.children['meshcat'].children['talos'].object.visible = false;"
        )
        deadline, changed = time.monotonic() + 30, 0
        while changed <= 2000 and time.monotonic() < deadline:  # a software-rendered frame
            time.sleep(0.2)
            changed = changed_pixels(shown, driver.get_screenshot_as_png())
        assert changed > 2000, changed
        assert moves(driver, "talos", scene), "the animation does not advance"
        assert not js_errors(driver), js_errors(driver)


def moves(driver, robot: str, scene: dict, timeout: float = 30.0) -> bool:
    """Whether the page's COM mark of ``robot`` leaves where ``scene`` saw it within ``timeout``
    seconds (polled: a loaded machine draws the ~40 meshes of a frame slowly)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        time.sleep(0.2)
        later = driver.execute_script(SCENE, robot)
        if not np.allclose(later["com"], scene["com"], atol=1e-4):
            return True
    return False


def wait_for_meshes(driver, robot: str, n: int, timeout: float = 300.0) -> dict:
    """The page's scene once its ``n`` meshes of ``robot`` are loaded (asserts within timeout:
    it returns as soon as they are, ~30 s for talos here, software WebGL)."""
    deadline, scene = time.monotonic() + timeout, None
    while time.monotonic() < deadline:
        try:
            scene = driver.execute_script(SCENE, robot)
        except Exception:  # the scene tree is not built yet
            scene = None
        if scene and scene["meshes"] == n:
            break
        time.sleep(0.5)
    assert scene and scene["meshes"] == n, (scene, n)
    return scene


def changed_pixels(a: bytes, b: bytes) -> int:
    import io

    from PIL import Image

    pa = np.asarray(Image.open(io.BytesIO(a)).convert("RGB")).astype(int)
    pb = np.asarray(Image.open(io.BytesIO(b)).convert("RGB")).astype(int)
    return int((np.abs(pa - pb).max(axis=2) > 30).sum())


def test_a_face_answer_is_the_answer_of_a_controller_without_one(robot, runs):
    """Along the push, the wide QP answers some binding ticks on the last tick's face (no
    ProxSuite): each such answer equals a fresh controller's at that state (ProxSuite, then the
    certificate), to 1e-8 of the weight."""
    from sim.humanoid import balance_controller

    run = runs["push"]
    ctrl, _ = balance_controller(robot)
    faces = []
    for k in range(len(run.t)):
        r = ctrl.solve(run.q[k], run.v[k])
        if r.answered_by == "FACE":
            faces.append((k, r.x.copy()))
    assert len(faces) > 10, len(faces)
    for k, x in faces[:: max(1, len(faces) // 8)]:
        fresh, _ = balance_controller(robot)
        r = fresh.solve(run.q[k], run.v[k])
        assert r.answered_by not in ("FACE", "KKT")  # a binding tick, ProxSuite's
        np.testing.assert_allclose(r.x, x, atol=1e-8 * robot.weight)


def test_a_binary_stl_is_read_with_its_vertices_merged(tmp_path):
    """A tetrahedron written as a binary STL (12 corners, 4 distinct): 4 vertices, 4 faces
    whose corners are the triangles written; a file that is not a binary STL: None."""
    from sim.humanoid.meshes import read_binary_stl

    p = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    tris = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    body = b"".join(
        np.zeros(3, "<f4").tobytes() + p[t].astype("<f4").tobytes() + b"\0\0" for t in tris
    )
    path = tmp_path / "tetra.stl"
    path.write_bytes(b"\0" * 80 + np.uint32(4).tobytes() + body)
    vertices, faces = read_binary_stl(path)
    assert vertices.shape == (4, 3) and faces.shape == (4, 3)
    np.testing.assert_array_equal(vertices[faces], p[tris])
    (tmp_path / "ascii.stl").write_text("solid t\nendsolid t\n")
    assert read_binary_stl(tmp_path / "ascii.stl") is None


def test_g1s_meshes_are_decimated_near_their_surfaces():
    """Each of g1's meshes keeps SHARE of its triangles (or LEAST) near the original: every
    decimated vertex within 2 % of its size outside the original's bounding box, the extent
    within 3 %."""
    from sim.humanoid.meshes import LEAST, SHARE, decimated_mesh, read_binary_stl
    from sim.humanoid.view import visual_model

    class Run:
        humanoid = load_humanoid("g1")

    before = after = 0
    for obj in visual_model(Run()).geometryObjects:
        vertices, faces = read_binary_stl(obj.meshPath)
        mesh = decimated_mesh(obj)
        target = max(LEAST, int(SHARE * len(faces)))
        assert len(mesh.faces) <= max(target, len(faces)) * 1.05 + 2, obj.name
        lo, hi = vertices.min(axis=0), vertices.max(axis=0)
        size = float(np.linalg.norm(hi - lo))
        assert np.all(mesh.vertices >= lo - 0.02 * size), obj.name
        assert np.all(mesh.vertices <= hi + 0.02 * size), obj.name
        extent = mesh.vertices.max(axis=0) - mesh.vertices.min(axis=0)
        assert np.all(np.abs(extent - (hi - lo)) <= 0.03 * size), obj.name
        before, after = before + len(faces), after + len(mesh.faces)
    assert after < 0.2 * before  # 289,931 -> about 42,600 triangles
