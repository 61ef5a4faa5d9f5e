"""The viewer: trajectory.csv read back, the loopback-only server, the static page and the live
``jumper view`` in a real headless Chromium (Selenium), Ctrl-C leaving nothing behind.

The browser tests skip when /usr/bin/chromium or /usr/bin/chromedriver is absent, except when
the environment variable CI is set: then they fail.
"""

import contextlib
import html
import io
import math
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

import numpy as np
import psutil
import pytest

from sim.exceptions import InvalidParameter, TrajectoryFileError, ViewerError
from sim.outputs import write_case, write_csv
from sim.simulator import simulate
from sim.viz import viewer
from sim.viz.meshcat_server import LOOPBACK, MeshcatServer

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--window-size=900,700",
]
SKIN = (0.85, 0.45, 0.20)  # URDF material colours (foot, shank, thigh / trunk)
SHIRT = (0.15, 0.35, 0.75)
XML_NAMESPACE = re.compile(r"http://www\.w3\.org/[0-9]{4}/[A-Za-z0-9/]+")
URL = re.compile(r"https?://[^\s\"'<>)]*")


# ---------------------------------------------------------------------------------------------
# fixtures


@pytest.fixture(scope="module")
def short_result():
    """A short jump (push-off, take-off, part of the flight and landing): small pages."""
    return simulate("com-zmp", "qp", "ideal", t_max=1.0)


@pytest.fixture(scope="module")
def case_dir(short_result, tmp_path_factory):
    """An --out folder written by the real writer: trajectory.csv, summary.json, animation.html."""
    out = tmp_path_factory.mktemp("case")
    write_case(short_result, out)
    return out


@pytest.fixture(scope="module")
def frames(short_result, models):
    return viewer.compute_frames(short_result, models=models)


@contextlib.contextmanager
def chromium(page_load_timeout: float = 30):
    """A headless Chromium driver (skips without it, fails when CI is set), then quit."""
    missing = [p for p in (CHROMIUM, CHROMEDRIVER) if not os.access(p, os.X_OK)]
    if missing:
        reason = f"{' and '.join(missing)} not installed (apt-get install chromium chromium-driver)"
        if os.environ.get("CI"):
            pytest.fail(f"CI is set and the browser tests cannot run: {reason}")
        pytest.skip(reason)
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    profile = tempfile.mkdtemp(prefix="jumper-chromium-")
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in CHROMIUM_FLAGS + [f"--user-data-dir={profile}"]:
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    driver.set_page_load_timeout(page_load_timeout)
    try:
        yield driver
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)


@pytest.fixture(scope="module")
def browser():
    with chromium() as driver:
        yield driver


def start_view(*args):
    """Start ``jumper view`` as a subprocess; return (process, URL) once it prints the URL."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "sim.cli", "view", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    line = proc.stdout.readline()
    match = re.search(r"http://127\.0\.0\.1:\d+/static/", line)
    if not match:
        proc.kill()
        raise AssertionError(f"no URL: {line!r} {proc.communicate(timeout=10)}")
    return proc, match.group(0)


def stop(proc):
    with contextlib.suppress(ProcessLookupError):
        proc.send_signal(signal.SIGINT)
    try:
        proc.wait(timeout=15)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def port_of(url: str) -> int:
    return int(re.search(r":(\d+)/", url).group(1))


@pytest.fixture(scope="module")
def live(case_dir):
    """``jumper view`` replaying the case's trajectory.csv, with its server child."""
    proc, url = start_view("--csv", str(case_dir / "trajectory.csv"), "--port", "0")
    try:
        yield proc, url
    finally:
        stop(proc)


# ---------------------------------------------------------------------------------------------
# trajectory.csv


def test_load_trajectory_reads_back_what_write_csv_wrote(short_result, case_dir):
    loaded = viewer.load_trajectory(case_dir / "trajectory.csv")
    assert loaded.columns == short_result.columns
    assert len(loaded.rows) == len(short_result.rows)
    for ours, theirs in zip(loaded.rows, short_result.rows, strict=True):
        for a, b in zip(ours, theirs, strict=True):
            if isinstance(b, str):
                assert a == b
            else:
                assert a == b or (math.isnan(a) and math.isnan(b))  # bit for bit
    assert np.isnan(loaded.column("zmp_x")[loaded.phase_mask("flight")]).all()
    assert loaded.summary["controller"] == "com-zmp"  # the summary.json beside it
    assert viewer.load_trajectory(case_dir).columns == loaded.columns  # the folder works too


def test_viewer_draws_the_csv_exactly_as_the_result(short_result, case_dir, frames, models):
    from_csv = viewer.compute_frames(viewer.load_trajectory(case_dir), models=models)
    assert len(from_csv) == len(frames)
    for a, b in zip(from_csv, frames, strict=True):
        assert a.time == b.time
        for link in viewer.LINKS:
            np.testing.assert_array_equal(a.links[link], b.links[link])
        np.testing.assert_array_equal(a.com, b.com)
        assert (a.zmp is None) == (b.zmp is None) and (a.grf is None) == (b.grf is None)


def test_frames_follow_the_trajectory(short_result, frames, models):
    import pinocchio as pin

    t = short_result.column("t")
    assert frames[0].time == t[0] and frames[-1].time <= t[-1]
    np.testing.assert_allclose(np.diff([f.time for f in frames]), 1 / viewer.DEFAULT_FPS)
    flight = [f for f in frames if f.zmp is None]
    stance = [f for f in frames if f.zmp is not None]
    assert flight and stance and all(f.grf is None for f in flight)
    first = dict(zip(short_result.columns, short_result.rows[0], strict=True))
    np.testing.assert_array_equal(frames[0].com[[0, 2], 3], [first["com_x"], first["com_z"]])
    assert frames[0].zmp[0, 3] == first["zmp_x"]
    weight = pin.computeTotalMass(models.flight) * 9.81
    force = math.hypot(first["grf_x"], first["grf_z"])
    assert frames[0].grf_length == pytest.approx(viewer.GRF_ARROW_PER_WEIGHT * force / weight)
    direction = frames[0].grf[:3, 2]  # the arrow's axis
    np.testing.assert_allclose(direction[[0, 2]] * force, [first["grf_x"], first["grf_z"]])


def write_bad(tmp_path, header, rows):
    path = tmp_path / "trajectory.csv"
    path.write_text("\n".join([header, *rows]) + "\n")
    return path


GOOD_HEADER = "t,phase,q_xF,q_zF,q_alpha,q_beta,q_gamma,q_delta"


@pytest.mark.parametrize(
    "header, rows, needle",
    [
        ("t,phase,q_xF", ["0,flight,0"], "missing column(s) q_zF"),
        (GOOD_HEADER, ["0,flight,0,0,0.4,0.5,-2.0,abc"], "q_delta = 'abc' is not a number"),
        (GOOD_HEADER, ["0,flight,0,0,0.4"], "line 2: 5 values for 8 columns"),
        (GOOD_HEADER, ["0,jumping,0,0,0.4,0.5,-2.0,1.4"], "unknown phase 'jumping'"),
        (GOOD_HEADER, [], "no rows"),
        (GOOD_HEADER, ["1,flight,0,0,0,0,0,0", "0,flight,0,0,0,0,0,0"], "non-decreasing"),
        ("", [], "missing column"),
    ],
)
def test_load_trajectory_errors(tmp_path, header, rows, needle):
    with pytest.raises(TrajectoryFileError) as info:
        viewer.load_trajectory(write_bad(tmp_path, header, rows))
    assert needle in str(info.value)


def test_load_trajectory_missing_file(tmp_path):
    with pytest.raises(TrajectoryFileError, match="cannot be read"):
        viewer.load_trajectory(tmp_path / "nope.csv")


def test_bad_arguments_are_sim_errors(short_result):
    with pytest.raises(InvalidParameter, match="JumpResult"):
        viewer.static_html(42)
    with pytest.raises(InvalidParameter, match="fps"):
        viewer.compute_frames(short_result, fps=0)
    with pytest.raises(InvalidParameter, match="loops"):
        viewer.serve(short_result, loops=0)


# ---------------------------------------------------------------------------------------------
# the server: loopback only, always stopped


def listening(pid):
    return [
        c
        for c in psutil.Process(pid).net_connections(kind="inet")
        if c.status == psutil.CONN_LISTEN
    ]


def non_loopback_addresses():
    return sorted(
        {
            a.address
            for addrs in psutil.net_if_addrs().values()
            for a in addrs
            if a.family == socket.AF_INET and not a.address.startswith("127.")
        }
    )


def test_server_listens_on_loopback_only():
    with MeshcatServer(port=0) as server:
        sockets = listening(server.pid)
        ports = {c.laddr.port for c in sockets}
        assert server.port in ports and len(ports) == 2, sockets  # HTTP/WebSocket and ZMQ
        assert {c.laddr.ip for c in sockets} == {LOOPBACK}, sockets
        assert server.web_url == f"http://127.0.0.1:{server.port}/static/"
        with socket.create_connection((LOOPBACK, server.port), timeout=5) as conn:
            conn.sendall(b"GET /static/ HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n")
            assert conn.recv(64).startswith(b"HTTP/1.1 200")
        for address in non_loopback_addresses():  # this machine's own other addresses
            for port in ports:
                with pytest.raises(ConnectionRefusedError):
                    socket.create_connection((address, port), timeout=5).close()


def test_static_html_stops_its_server(short_result):
    before = {p.pid for p in psutil.Process().children(recursive=True)}
    viewer.static_html(short_result)
    after = {p.pid for p in psutil.Process().children(recursive=True)}
    assert after <= before


def test_server_stopped_when_the_block_raises():
    with pytest.raises(RuntimeError), MeshcatServer(port=0) as server:
        pid = server.pid
        raise RuntimeError("boom")
    assert not psutil.pid_exists(pid) or psutil.Process(pid).status() == psutil.STATUS_ZOMBIE


def test_server_dies_with_its_parent():
    """A parent killed by SIGKILL (no clean-up at all) does not leave its server behind."""
    code = (
        "import sys; from sim.viz.meshcat_server import MeshcatServer; "
        "s = MeshcatServer(port=0).start(); print(s.pid, flush=True); sys.stdin.read()"
    )
    parent = subprocess.Popen(
        [sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
    )
    server = psutil.Process(int(parent.stdout.readline()))
    parent.kill()
    parent.wait()
    server.wait(timeout=10)  # raises psutil.TimeoutExpired if it stayed


def test_port_in_use_is_a_clear_error(case_dir):
    with socket.socket() as taken:
        taken.bind((LOOPBACK, 0))
        taken.listen()
        port = taken.getsockname()[1]
        with pytest.raises(ViewerError, match=f"port {port}"):
            MeshcatServer(port=port).start()
        proc = subprocess.run(
            [sys.executable, "-m", "sim.cli", "view", "--csv", str(case_dir), "--port", str(port)],
            capture_output=True,
            text=True,
            timeout=60,
        )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and str(port) in lines[0] and "Traceback" not in proc.stderr


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--loops", "0"], "--loops"),
        (["--port", "http"], "http"),
        (["--port", "70000"], "70000"),
        (["--csv", "/nonexistent/trajectory.csv"], "/nonexistent/trajectory.csv"),
        (["--csv", "x.csv", "--controller", "zmp"], "--controller"),
        (["--contact", "sticky"], "sticky"),
    ],
)
def test_view_user_errors(args, needle):
    proc = subprocess.run(
        [sys.executable, "-m", "sim.cli", "view", *args], capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in proc.stderr, proc.stderr


def test_view_ctrl_c_stops_it_and_its_server():
    """The default path (it simulates), interrupted like a terminal Ctrl-C does."""
    proc, url = start_view("--controller", "com-zmp", "--contact", "ideal", "--port", "0")
    try:
        servers = psutil.Process(proc.pid).children(recursive=True)
        assert len(servers) == 1 and "sim.viz.meshcat_server" in " ".join(servers[0].cmdline())
        port = port_of(url)
        assert port in {c.laddr.port for c in listening(servers[0].pid)}
        time.sleep(0.5)  # replaying
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=15) == 130
    finally:
        stop(proc)
    assert "interrupted" in proc.stderr.read()
    for server in servers:
        server.wait(timeout=10)
    assert not psutil.pid_exists(proc.pid) or psutil.Process(proc.pid).status() == "zombie"
    with socket.socket() as again:  # the port is free again
        again.bind((LOOPBACK, port))


def test_view_loops_then_exits(case_dir):
    proc, _ = start_view("--csv", str(case_dir / "trajectory.csv"), "--port", "0", "--loops", "1")
    try:
        servers = psutil.Process(proc.pid).children(recursive=True)
        assert proc.wait(timeout=30) == 0
    finally:
        stop(proc)
    for server in servers:
        server.wait(timeout=10)


def _view(*args, timeout=60):
    return subprocess.run(
        [sys.executable, "-m", "sim.cli", "view", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def _one_line(proc) -> str:
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    return lines[0]


def test_a_huge_loops_is_refused_before_the_jump_is_simulated(short_result):
    """``--loops 99999999999999999999999`` simulated the jump, then failed sending the count to
    the page ("huge unsigned int", a traceback): now refused at once with the bound."""
    start = time.monotonic()
    line = _one_line(_view("--loops", "99999999999999999999999", "--port", "0"))
    assert "--loops" in line and f"1..{viewer.MAX_LOOPS}" in line, line
    assert time.monotonic() - start < 20  # no simulation, no server
    with pytest.raises(InvalidParameter, match=f"1..{viewer.MAX_LOOPS}"):
        viewer.serve(short_result, loops=viewer.MAX_LOOPS + 1, port=0)


def test_a_long_trajectory_is_refused_before_any_frame_is_built(tmp_path, short_result):
    """A two-row trajectory.csv spanning 3599 s (under the loader's 3600 s) built 180k frames;
    now the frame count is bounded before the robot is loaded, the bound in the one line."""
    path = write_bad(
        tmp_path,
        GOOD_HEADER,
        ["0,push_off,0,0,0.4,0.5,-2.0,1.4", "3599,flight,0,0,0.4,0.5,-2.0,1.4"],
    )
    line = _one_line(_view("--csv", str(path), "--port", "0"))
    assert f"at most {viewer.MAX_FRAMES} frames" in line and "179951 frames" in line, line
    with pytest.raises(ViewerError, match=f"at most {viewer.MAX_FRAMES} frames"):
        viewer.compute_frames(viewer.load_trajectory(path))
    with pytest.raises(ViewerError, match="at most"):  # a real run at a frame rate too high
        viewer.static_html(short_result, fps=1e4)
    assert len(viewer.frame_times(short_result)) == 51  # a 1 s run: 50 frames a second


@pytest.mark.parametrize("cell, column", [("nan", "q_zF"), ("inf", "q_delta"), ("-inf", "t")])
def test_a_non_finite_position_is_a_one_line_error(tmp_path, short_result, cell, column):
    """``view --csv`` with a NaN position ended in numpy's "Eigenvalues did not converge"
    traceback; now the reader names the line and the column (nan stays allowed elsewhere: the
    ZMP in flight), and a hand-built JumpResult's is a ViewerError naming the row."""
    values = dict(
        zip(GOOD_HEADER.split(","), "0.5,flight,0,0,0.4,0.5,-2.0,1.4".split(","), strict=True)
    )
    values[column] = cell
    path = write_bad(
        tmp_path, GOOD_HEADER, ["0,push_off,0,0,0.4,0.5,-2.0,1.4", ",".join(values.values())]
    )
    needle = f"line 3: {column} = '{cell}': expected a finite number"
    assert needle in _one_line(_view("--csv", str(path), "--port", "0"))
    with pytest.raises(TrajectoryFileError, match=re.escape(needle)):
        viewer.load_trajectory(path)
    rows = [list(r) for r in short_result.rows]
    rows[0][short_result.columns.index("q_beta")] = math.nan  # the first frame's row
    bad = type(short_result)(columns=short_result.columns, rows=rows, summary={})
    with pytest.raises(ViewerError, match=r"row 0 \(t = 0 s\): q_beta = nan"):
        viewer.compute_frames(bad)


@pytest.mark.parametrize(
    "text, needle",
    [
        ("[1, 2]", "a JSON array, expected an object"),
        ('"landed"', "a JSON string, expected an object"),
        ("3", "a JSON number, expected an object"),
        ('{"parameters": "plant_mass_trunk"}', "its parameters are a JSON string"),
    ],
    ids=["list", "string", "number", "parameters-string"],
)
def test_a_sibling_summary_that_is_not_an_object_is_named(tmp_path, text, needle):
    """A summary.json beside the trajectory.csv that is a JSON list or string ended in an
    AttributeError traceback (``.get`` on it); now a TrajectoryFileError naming the file."""
    path = write_bad(tmp_path, GOOD_HEADER, ["0,push_off,0,0,0.4,0.5,-2.0,1.4"])
    (tmp_path / "summary.json").write_text(text)
    with pytest.raises(TrajectoryFileError, match=re.escape(needle)) as info:
        viewer.load_trajectory(path)
    assert "summary.json" in str(info.value)
    line = _one_line(_view("--csv", str(tmp_path), "--port", "0"))
    assert needle in line and "summary.json" in line, line


# ---------------------------------------------------------------------------------------------
# the static page


def test_the_page_is_the_scene_meshcat_s_server_keeps(short_result, models):
    """The static page is drawn in this process (sim.viz.recording, no server): every command
    of the scene, sent to meshcat's own server and to the recording alike, is in both pages
    in the same order, bytes for bytes."""
    import base64

    import meshcat

    from sim.viz.meshcat_server import MeshcatServer
    from sim.viz.recording import RecordingWindow

    frames = viewer.compute_frames(short_result, models=models)
    recording = RecordingWindow()
    with MeshcatServer(port=0) as server:
        served = server.visualizer()

        class Both:  # one command object to both windows: the same UUIDs
            def send(self, command):
                served.window.send(command)
                recording.send(command)

        vis = meshcat.Visualizer(window=Both())
        viewer.build_scene(vis, models, frames)
        vis.set_animation(viewer.animation(vis, frames, 50.0), play=True, repetitions=3)
        server_page = served.static_html()
    blobs = re.findall(r"base64,([A-Za-z0-9+/=]+)\"", server_page)
    assert len(blobs) > 20
    assert [base64.b64decode(b) for b in blobs] == recording.commands()
    page = recording.get_scene()
    assert "MeshCat.Viewer" in page and page.rstrip().endswith("</html>")


def test_static_page_holds_no_url(case_dir):
    page = (case_dir / "animation.html").read_text()
    assert "MeshCat.Viewer" in page and not re.search(r"<script[^>]*\bsrc\s*=", page)  # inlined
    urls = set(URL.findall(page))
    assert urls and all(XML_NAMESPACE.fullmatch(u) for u in urls), urls
    assert not re.search(r"""(src|href)\s*=\s*["'](//|[a-z]+:)""", page)


def test_show_embeds_the_static_page(case_dir):
    shown = viewer.show(case_dir / "trajectory.csv", height=300)
    assert type(shown).__name__ == "HTML" and "height: 300px" in shown.data
    srcdoc = html.unescape(re.search(r'srcdoc="([^"]*)"', shown.data).group(1))
    assert "MeshCat.Viewer" in srcdoc and srcdoc.rstrip().endswith("</html>")
    with pytest.raises(InvalidParameter, match="height"):
        viewer.show(case_dir, height=0)


# ---------------------------------------------------------------------------------------------
# in the browser

LINK_MATRICES = """
const root = (typeof viewer !== 'undefined' && viewer.scene_tree)
    ? viewer.scene_tree.children['meshcat'] : undefined;
const robot = root && root.children['jumper'];
if (!robot) return null;
const out = {};
for (const name of Object.keys(robot.children)) {
  const obj = robot.children[name].object;
  obj.updateMatrixWorld(true);
  out[name] = {local: Array.from(obj.matrix.elements), world: Array.from(obj.matrixWorld.elements)};
}
return out;
"""

PROJECTION = """
const THREE = MeshCat.THREE;
const root = viewer.scene_tree.children['meshcat'].object;
root.updateMatrixWorld(true);
viewer.camera.updateMatrixWorld(true);
const p = (x, y, z) => {
  const v = new THREE.Vector3(x, y, z).applyMatrix4(root.matrixWorld).project(viewer.camera);
  return [v.x, v.y];
};
return [p(0, 0, 1), p(0.5, 0, 1), p(0, 0, 1.5)];
"""


def wait_for_links(driver, timeout=60.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        links = driver.execute_script(LINK_MATRICES)
        if links and set(viewer.LINKS) <= set(links):
            return links
        time.sleep(0.1)
    raise AssertionError(f"the robot's links never appeared: {links}")


def js_errors(driver, ignore=()):
    return [
        e
        for e in driver.get_log("browser")
        if e["level"] == "SEVERE" and not any(i in e["message"] for i in ignore)
    ]


def robot_pixels(png: bytes) -> dict:
    """Pixels of the skin (legs, foot) and shirt (trunk) colours: count and mean row."""
    from PIL import Image

    rgb = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(float) / 255.0
    # a lit Lambert surface is its colour times a brightness: compare chromaticity
    chroma = rgb / np.maximum(rgb.sum(axis=2, keepdims=True), 1e-6)
    bright = rgb.max(axis=2) > 0.25
    found = {}
    for name, colour in (("skin", SKIN), ("shirt", SHIRT)):
        target = np.asarray(colour) / sum(colour)
        rows, _ = np.nonzero(bright & (np.abs(chroma - target).max(axis=2) < 0.06))
        found[name] = (len(rows), rows.mean() if len(rows) else math.nan)
    return found


def check_page(driver, frames, url, ignore=(), keyframes=True):
    driver.get(url)
    first = wait_for_links(driver)
    # seen from the side: world x to the right, z up, nothing of x in the vertical
    (x0, y0), (x1, y1), (x2, y2) = driver.execute_script(PROJECTION)
    assert x1 - x0 > 0.05 and abs(y1 - y0) < 1e-6, "world +x is not to the right"
    assert y2 - y0 > 0.05 and abs(x2 - x0) < 1e-6, "world +z is not up"
    # the robot is on the screen in its colours
    pixels = robot_pixels(driver.get_screenshot_as_png())
    assert pixels["skin"][0] > 300 and pixels["shirt"][0] > 300, pixels
    assert pixels["shirt"][1] < pixels["skin"][1], pixels  # the trunk above the legs
    # it moves
    deadline, moved = time.monotonic() + 30.0, False  # on the first change
    while not moved and time.monotonic() < deadline:
        time.sleep(0.2)
        later = driver.execute_script(LINK_MATRICES)
        moved = any(
            not np.allclose(first[k]["world"], later[k]["world"], atol=1e-4) for k in viewer.LINKS
        )
    assert moved, "the animation does not advance"
    if keyframes:  # live, what it draws is the trajectory: a link is where a frame put it
        trunk = np.array(later["trunk"]["local"]).reshape(4, 4).T
        error = min(np.abs(trunk - f.links["trunk"]).max() for f in frames)
        assert error < 1e-5, error
    assert not js_errors(driver, ignore), js_errors(driver, ignore)


SEEK = """
viewer.animator.pause();
// the keyframe's own time (float32): a float64 frame time can fall just before it
const trunk = viewer.animator.actions.find(a => a.getRoot().name === 'trunk');
viewer.animator.seek(trunk.getClip().tracks[0].times[arguments[0]]);
const overlays = viewer.scene_tree.children['meshcat'].children['overlays'].children;
return {zmp: overlays['zmp'].object.visible, grf: overlays['grf'].object.visible};
"""


def check_keyframes(driver, frames):
    """Paused on a frame of the animation, the page shows exactly that frame."""
    stance = next(i for i, f in enumerate(frames) if f.grf is not None and i > 3)
    flight = next(i for i, f in enumerate(frames) if f.zmp is None)
    for i in (stance, flight):
        shown = driver.execute_script(SEEK, i)
        assert shown == {"zmp": i == stance, "grf": i == stance}, (i, shown)
        links = driver.execute_script(LINK_MATRICES)
        for link in viewer.LINKS:
            local = np.array(links[link]["local"]).reshape(4, 4).T
            np.testing.assert_allclose(local, frames[i].links[link], atol=1e-5)


@pytest.mark.browser
def test_static_page_in_chromium(browser, case_dir, frames):
    check_page(browser, frames, (case_dir / "animation.html").as_uri(), keyframes=False)
    check_keyframes(browser, frames)


PLAY = "viewer.animator.play();"


@pytest.mark.browser
def test_live_page_in_chromium(browser, live, frames, short_result):
    """``jumper view``: the jump plays, pauses and scrubs (meshcat's Animations) under the
    static page's legend and clock."""
    proc, url = live
    check_page(browser, frames, url, ignore=("/favicon.ico",), keyframes=False)
    check_keyframes(browser, frames)  # scrubbed to a frame and paused: exactly that frame
    paused = browser.execute_script(LINK_MATRICES)
    time.sleep(0.5)
    assert browser.execute_script(LINK_MATRICES) == paused  # paused, it stays
    legend = browser.find_element("id", "jumper-legend")
    s = short_result.summary
    assert f"{s['controller']} · {s['contact']} contact · {s['solver']}" in legend.text
    shot = swatches(legend.screenshot_as_png)
    assert min(shot.values()) > 10, shot  # on screen, each mark in its scene colour
    clock = browser.find_element("id", "jumper-clock")
    for i in (2, len(frames) // 2):
        browser.execute_script(SEEK, i)
        assert eventually(lambda i=i: shows_time(clock, frames[i].time)), (clock.text, i)
    assert clock.screenshot_as_png
    browser.execute_script(PLAY)  # and it plays on from there
    moved = eventually(lambda: browser.execute_script(LINK_MATRICES) != paused, 30.0)
    assert moved, "play does not resume the animation"
    assert not js_errors(browser, ("/favicon.ico",)), js_errors(browser, ("/favicon.ico",))
    assert proc.poll() is None  # still serving


@pytest.mark.browser
def test_a_live_page_whose_server_stopped_pauses_and_says_so(browser, case_dir):
    """Issue 31 (minor): after ``jumper view`` ended, its page went on animating in the browser
    alone. Now, once its WebSocket has closed, the animation pauses and a banner says the
    server has stopped."""
    proc, url = start_view("--csv", str(case_dir / "trajectory.csv"), "--port", "0")
    try:
        browser.get(url)
        wait_for_links(browser)
        banner = browser.find_element("id", "jumper-gone")
        assert not banner.is_displayed()
        browser.execute_script(PLAY)
    finally:
        stop(proc)
    assert proc.returncode is not None
    deadline = time.monotonic() + 10.0
    while not banner.is_displayed() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert "the viewer's server has stopped" in banner.text
    still = browser.execute_script(LINK_MATRICES)
    time.sleep(0.5)
    assert browser.execute_script(LINK_MATRICES) == still  # it no longer plays
    # the page's log read (and so emptied) here: no JS error, the live page's favicon apart
    errors = js_errors(browser, ("/favicon.ico",))
    assert all("WebSocket" in e["message"] for e in errors), errors  # its closing, at most


@pytest.mark.browser
def test_show_displays_in_chromium(browser, short_result, tmp_path):
    """What a notebook displays: the iframe, its page inside, the robot in it, no error."""
    notebook_cell = tmp_path / "cell.html"
    notebook_cell.write_text(f"<html><body>{viewer.show(short_result).data}</body></html>")
    browser.get(notebook_cell.as_uri())
    browser.switch_to.frame(browser.find_element("tag name", "iframe"))
    try:
        assert set(viewer.LINKS) <= set(wait_for_links(browser))
        # a favicon's 404 the live page before it logged late (Chromium fetches it after load)
        assert not js_errors(browser, ("/favicon.ico",)), js_errors(browser, ("/favicon.ico",))
    finally:
        browser.switch_to.default_content()


CLOCK = re.compile(r"t = (\d+\.\d{3}) s · (push-off|flight|landing|at rest|fallen)")


def eventually(condition, timeout: float = 10.0) -> bool:
    """Whether ``condition()`` holds within ``timeout`` seconds, polled every 50 ms: the page's
    clock and marks are redrawn by a 50 ms timer, and a loaded machine's software WebGL can take
    longer than a fixed sleep."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True


def shows_time(clock, t: float):
    """The clock reads ``t`` (to its 1 ms; whatever the phase's words after it), or None."""
    match = re.match(r"t = (\d+\.\d{3}) s · ", clock.text)
    return match if match and abs(float(match[1]) - t) < 1e-3 else None


def swatches(png: bytes) -> dict:
    """Pixels of the legend's COM (black), ZMP (red) and ground-force (green) swatches."""
    from PIL import Image

    rgb = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
    found = {}
    for name, colour in (
        ("com", viewer.COM_COLOR),
        ("zmp", viewer.ZMP_COLOR),
        ("grf", viewer.GRF_COLOR),
    ):
        target = np.array([colour >> 16, (colour >> 8) & 255, colour & 255])
        found[name] = int((np.abs(rgb - target).max(axis=2) < 40).sum())
    return found


RECORD_RENDERS = """
// from now on each render records the clock it leaves on screen and the trunk pose it drew
const trunk = viewer.scene_tree.children['meshcat'].children['jumper'].children['trunk'].object;
const clock = document.getElementById('jumper-clock');
window.jumperSeen = [];
const render = viewer.render.bind(viewer);
viewer.render = function () {
  render();
  window.jumperSeen.push([clock.textContent, Array.from(trunk.matrix.elements)]);
};
"""

SEEK_AND_RENDER = """
const done = arguments[arguments.length - 1];
const seen = window.jumperSeen.length;
viewer.animator.pause();
const trunk = viewer.animator.actions.find(a => a.getRoot().name === 'trunk');
viewer.animator.seek(trunk.getClip().tracks[0].times[arguments[0]]);
(function wait() {
  if (window.jumperSeen.length > seen) done(window.jumperSeen[window.jumperSeen.length - 1]);
  else requestAnimationFrame(wait);
})();
"""


def _clock_frame(text: str, frames) -> int:
    """The frame whose time the clock shows (frames are 20 ms apart, the clock reads 1 ms)."""
    match = CLOCK.fullmatch(text)
    assert match, text
    k = int(np.argmin([abs(f.time - float(match[1])) for f in frames]))
    assert abs(frames[k].time - float(match[1])) < 1e-3, (text, frames[k].time)
    return k


def _trunk(sample) -> np.ndarray:
    return np.array(sample[1]).reshape(4, 4).T


@pytest.mark.browser
def test_the_clock_shows_the_frame_on_screen(browser, case_dir, frames):
    """Issue 30: the clock polled the animation every 50 ms apart from rendering, so it could
    name a frame 2-3 frames from the one drawn (\"flight\" on a crouched frame). It is now read
    in the viewer's render: at 10 seeked and 10 played instants, the pose drawn is the frame
    the clock names."""
    browser.get((case_dir / "animation.html").as_uri())
    wait_for_links(browser)
    browser.execute_script(RECORD_RENDERS)
    browser.set_script_timeout(30)
    # seeked (paused on a keyframe): exactly that frame, and the clock names it
    for i in np.linspace(1, len(frames) - 2, 10).round().astype(int):
        sample = browser.execute_async_script(SEEK_AND_RENDER, int(i))
        assert _clock_frame(sample[0], frames) == i, (sample[0], i)
        np.testing.assert_allclose(_trunk(sample), frames[i].links["trunk"], atol=1e-5)
    # played: between keyframes the pose is interpolated; it is nearest the frame named
    browser.execute_script("window.jumperSeen = []; viewer.animator.play();")
    played: dict[int, np.ndarray] = {}
    deadline = time.monotonic() + 60.0
    while len(played) < 10 and time.monotonic() < deadline:
        time.sleep(0.2)
        for text, matrix in browser.execute_script("return window.jumperSeen.splice(0);"):
            k = _clock_frame(text, frames)
            step = [
                np.linalg.norm(frames[j].links["trunk"][:3, 3] - frames[k].links["trunk"][:3, 3])
                for j in (k - 1, k + 1)
                if 0 <= j < len(frames)
            ]
            if 0 < k < len(frames) - 1 and min(step) > 5e-3:  # frames far enough apart to tell
                played[k] = _trunk([text, matrix])[:3, 3]
    assert len(played) >= 10, f"{len(played)} moving frames seen in 60 s"
    for k, drawn in played.items():
        distance = {
            j: np.linalg.norm(drawn - frames[j].links["trunk"][:3, 3]) for j in (k - 1, k, k + 1)
        }
        step = min(
            np.linalg.norm(frames[j].links["trunk"][:3, 3] - frames[k].links["trunk"][:3, 3])
            for j in (k - 1, k + 1)
        )
        # nearest the named frame (up to a tenth of a frame's step, for the interpolation)
        assert distance[k] <= min(distance[k - 1], distance[k + 1]) + 0.1 * step, (k, distance)
    assert not js_errors(browser), js_errors(browser)


@pytest.mark.browser
def test_static_page_shows_legend_clock_and_the_end(browser, tmp_path):
    """Screenshots: the legend's marks and the clock (time and phase of the frame shown)
    follow the animation; a run that fell says so on its last frame."""
    result = simulate("com", "qp", "ideal")  # falls after its landing
    page = tmp_path / "fallen.html"
    page.write_text(viewer.static_html(result))
    browser.get(page.as_uri())
    wait_for_links(browser)
    legend = browser.find_element("id", "jumper-legend")
    assert "com · ideal contact · qp" in legend.text
    for word in ("COM", "ZMP", "ground force"):
        assert word in legend.text
    shot = swatches(legend.screenshot_as_png)
    assert min(shot.values()) > 10, shot  # each mark drawn in its scene colour
    clock = browser.find_element("id", "jumper-clock")
    seen = []
    deadline = time.monotonic() + 30.0  # on the third time seen
    while len({s[0] for s in seen}) < 3 and time.monotonic() < deadline:
        match = CLOCK.fullmatch(clock.text)
        assert match, clock.text
        seen.append((float(match[1]), match[2]))
        time.sleep(0.15)
    assert len({s[0] for s in seen}) >= 3, seen  # it runs with the animation
    assert all(0.0 <= t <= result.rows[-1][0] + 1e-9 for t, _ in seen)
    assert clock.screenshot_as_png  # on screen
    times = result.column("t")
    phases = result.column("phase")
    frames = viewer.compute_frames(result)
    for i in (3, next(i for i, f in enumerate(frames) if f.zmp is None)):  # push-off, flight
        browser.execute_script(SEEK, i)
        assert eventually(lambda i=i: shows_time(clock, frames[i].time)), (clock.text, i)
        match = CLOCK.fullmatch(clock.text)
        row = np.searchsorted(times, frames[i].time)
        assert match[2] == viewer.PHASE_LABEL[str(phases[row])]
    end = browser.find_element("id", "jumper-end")
    assert not end.is_displayed()
    browser.execute_script(SEEK, len(frames) - 1)
    assert eventually(end.is_displayed) and end.text == f"fallen: {result.summary['reason']}"
    assert CLOCK.fullmatch(clock.text)[2] == "fallen"
    assert not js_errors(browser), js_errors(browser)


def test_a_trajectory_without_its_summary_still_animates(short_result, tmp_path):
    """A trajectory.csv alone (no summary.json beside it): the page, with a neutral title."""
    write_csv(short_result, tmp_path / "trajectory.csv")
    page = viewer.static_html(tmp_path / "trajectory.csv")
    assert "a jump read back from its trajectory.csv" in page and "MeshCat.Viewer" in page


HEEL_SHOWN = """
const overlays = viewer.scene_tree.children['meshcat'].children['overlays'].children;
return overlays['heel'] ? overlays['heel'].object.visible : null;
"""


@pytest.mark.browser
def test_a_human_foot_page_shows_the_heel_contact_and_the_cop(browser, tmp_path):
    """Screenshots of a --foot human page: the heel marker while the heel is loaded, not in
    flight; the legend names the CoP and the heel; the clock says the support."""
    result = simulate("com-zmp", "qp", "physical", foot="human", limits=True)
    page = tmp_path / "human.html"
    page.write_text(viewer.static_html(result))
    browser.get(page.as_uri())
    wait_for_links(browser)
    legend = browser.find_element("id", "jumper-legend")
    assert "human foot" in legend.text
    assert "CoP (in stance)" in legend.text and "heel on the ground (loaded)" in legend.text
    frames = viewer.compute_frames(result)
    flat = next(i for i, f in enumerate(frames) if f.heel is not None and i > 3)
    flight = next(i for i, f in enumerate(frames) if f.zmp is None)
    clock = browser.find_element("id", "jumper-clock")
    for i, shown, words in ((flat, True, "foot flat"), (flight, False, "airborne")):
        browser.execute_script(SEEK, i)
        assert eventually(lambda i=i: shows_time(clock, frames[i].time)), (clock.text, i)
        assert browser.execute_script(HEEL_SHOWN) is shown, (i, shown)
        assert clock.text.endswith(words), clock.text
    browser.execute_script(SEEK, flat)
    assert eventually(lambda: shows_time(clock, frames[flat].time)), clock.text
    from PIL import Image

    rgb = np.asarray(Image.open(io.BytesIO(browser.get_screenshot_as_png())).convert("RGB"))
    colour = viewer.HEEL_COLOR
    target = np.array([colour >> 16, (colour >> 8) & 255, colour & 255])
    assert int((np.abs(rgb.astype(int) - target).max(axis=2) < 40).sum()) > 20  # on screen
    assert not js_errors(browser), js_errors(browser)
