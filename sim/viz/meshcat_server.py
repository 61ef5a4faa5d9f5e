"""A meshcat server that listens on the loopback address only, and a handle that stops it.

meshcat 0.3.2's ``meshcat.servers.zmqserver`` binds its ZMQ socket to 127.0.0.1 but its tornado
HTTP/WebSocket server to every interface (``app.listen(port)`` with no address), with no option
to change that. This module runs meshcat's own :class:`ZMQWebSocketBridge` with the HTTP server
bound to 127.0.0.1 only; run as ``python -m sim.viz.meshcat_server`` it is the server subprocess.

The parent talks to it as meshcat's own launcher does (two lines on stdout: ``zmq_url=...`` and
``web_url=...``) and keeps a pipe to its stdin open: the server exits when that pipe closes, so
it cannot outlive its parent, even one killed by SIGKILL. :class:`MeshcatServer` starts it,
connects a ``meshcat.Visualizer`` and always stops it (``with`` block or :meth:`stop`).
"""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
import tempfile
import threading
from pathlib import Path
from typing import IO, cast

from ..exceptions import ViewerError

LOOPBACK = "127.0.0.1"
"""The only address the server listens on."""

DEFAULT_PORT = 7000
"""First HTTP port tried when no port is asked for (meshcat's own default)."""

MAX_PORT_ATTEMPTS = 100


def _bind(port: int | None) -> list:
    """Bind the HTTP socket(s) on 127.0.0.1: ``port``, or the first free one from 7000."""
    import tornado.netutil

    if port is not None:
        return tornado.netutil.bind_sockets(port, address=LOOPBACK)
    for candidate in range(DEFAULT_PORT, DEFAULT_PORT + MAX_PORT_ATTEMPTS):
        with contextlib.suppress(OSError):
            return tornado.netutil.bind_sockets(candidate, address=LOOPBACK)
    raise OSError(f"no free port in {DEFAULT_PORT}..{DEFAULT_PORT + MAX_PORT_ATTEMPTS - 1}")


def page_with(overlay: str) -> str:
    """The page of meshcat's viewer (its ``index.html``) with ``overlay`` (HTML) ending its body."""
    from meshcat.servers import zmqserver

    page = (Path(zmqserver.VIEWER_ROOT) / zmqserver.VIEWER_HTML).read_text(encoding="utf-8")
    head, body, tail = page.rpartition("</body>")
    return head + overlay + body + tail


LIVE_WATCH = (
    '<div id="jumper-gone" style="position:fixed;left:50%;top:40%;transform:translateX(-50%);'
    "display:none;padding:8px 10px;background:rgba(255,255,255,0.92);border:1px solid #999;"
    'border-radius:4px;font:16px/1.5 sans-serif;color:#111;z-index:11">'
    "the viewer's server has stopped: this page is no longer live (run jumper view again)</div>"
    "<script>(function () {"
    "const watch = setInterval(function () {"
    "  const c = (typeof viewer !== 'undefined') ? viewer.connection : null;"
    "  if (!c || c.readyState !== WebSocket.CLOSED) return;"
    "  clearInterval(watch);"
    "  if (viewer.animator) viewer.animator.pause();"
    "  document.getElementById('jumper-gone').style.display = 'block';"
    "}, 200);"
    "})();</script>"
)
"""Added to every live page: once its WebSocket to the server has closed (the server stopped),
the animation pauses and a banner says so. It played on, in the browser alone, after
``jumper view`` had ended (issue 31, minor). A static page has no connection, so no watch."""


def _bridge(sockets: list, overlay: str | None = None):
    """Build meshcat's own bridge serving the given (loopback) sockets, ZMQ on any free port.

    The page (``/static/``) is meshcat's own with :data:`LIVE_WATCH` and ``overlay`` (HTML)
    added (:func:`page_with`); its scripts and the WebSocket are meshcat's.
    """
    import tornado.httpserver
    import tornado.web
    import zmq
    from meshcat.servers import zmqserver

    page = page_with(LIVE_WATCH + (overlay or ""))

    class _Page(tornado.web.RequestHandler):
        def get(self):
            self.set_header("Content-Type", "text/html; charset=utf-8")
            self.set_header("Cache-Control", "no-store")
            self.write(page)

    routes = [(r"/static/(?:index\.html)?", _Page)]

    class _LoopbackApplication(tornado.web.Application):
        """A tornado application whose ``listen`` serves the sockets bound on 127.0.0.1."""

        def listen(self, port, address=None, **kwargs):
            server = tornado.httpserver.HTTPServer(self, **kwargs)
            server.add_sockets(sockets)
            return server

    class LoopbackBridge(zmqserver.ZMQWebSocketBridge):
        def make_app(self):
            return _LoopbackApplication(
                [
                    *routes,
                    (
                        r"/static/(.*)",
                        zmqserver.StaticFileHandlerNoCache,
                        {"path": zmqserver.VIEWER_ROOT, "default_filename": zmqserver.VIEWER_HTML},
                    ),
                    (r"/", zmqserver.WebSocketHandler, {"bridge": self}),
                ]
            )

        def setup_zmq(self, url):
            socket, stream, _ = super().setup_zmq(url)
            return socket, stream, socket.getsockopt_string(zmq.LAST_ENDPOINT)

    port = sockets[0].getsockname()[1]
    return LoopbackBridge(zmq_url=f"tcp://{LOOPBACK}:*", host=LOOPBACK, port=port)


def _serve(port: int | None, overlay_file: str | None = None) -> int:
    """Run the server (in the subprocess): print the two URL lines, serve until stdin closes."""
    import tornado.ioloop

    try:
        overlay = None
        if overlay_file is not None:
            overlay = Path(overlay_file).read_text(encoding="utf-8")
        bridge = _bridge(_bind(port), overlay)
    except OSError as exc:
        print(f"error={exc.strerror or exc}", flush=True)
        return 1
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    # from now on meshcat's chatter (a line per browser connection) goes nowhere: nobody reads
    # the pipes, and a full pipe would block the server
    devnull = open(os.devnull, "w")  # noqa: SIM115 - lives as long as the process
    os.dup2(devnull.fileno(), 1)
    os.dup2(devnull.fileno(), 2)
    sys.stdout = sys.stderr = devnull
    loop = tornado.ioloop.IOLoop.current()

    def watch_parent():
        sys.stdin.buffer.read()  # returns at EOF: the parent closed the pipe, or died
        loop.add_callback(loop.stop)

    threading.Thread(target=watch_parent, daemon=True).start()
    with contextlib.suppress(KeyboardInterrupt):
        loop.start()
    bridge.zmq_socket.close(linger=0)
    return 0


class MeshcatServer:
    """A loopback-only meshcat server subprocess; a context manager that always stops it.

    Args:
        port: HTTP/WebSocket port; ``None`` tries 7000, 7001, ... (meshcat's default); ``0``
            takes any free port. ZMQ always takes a free port on 127.0.0.1.
        timeout: seconds to wait for the server to start [s].
        overlay: HTML added to the end of the page's body (``None``: meshcat's page as it is).

    Attributes:
        web_url: the page, ``http://127.0.0.1:<port>/static/``.
        zmq_url: where :meth:`visualizer` connects.
        port: the HTTP port.
        pid: the server process id.

    Raises:
        ViewerError: the server did not start (port in use, meshcat missing, timeout).
    """

    def __init__(self, port: int | None = None, timeout: float = 30.0, overlay: str | None = None):
        self.requested_port = port
        self.timeout = timeout
        self.overlay = overlay
        self.process: subprocess.Popen | None = None
        self.web_url: str | None = None
        self.zmq_url: str | None = None
        self.port: int | None = None

    @property
    def pid(self) -> int | None:
        """The server process id (``None`` before :meth:`start`)."""
        return self.process.pid if self.process else None

    def start(self) -> MeshcatServer:
        """Start the server and wait for its URLs (on any failure, stop it and raise)."""
        try:
            return self._start()
        except BaseException:
            self.stop()
            raise

    def _start(self) -> MeshcatServer:
        args = [sys.executable, "-u", "-m", "sim.viz.meshcat_server"]
        if self.requested_port is not None:
            args += ["--port", str(self.requested_port)]
        with contextlib.ExitStack() as stack:
            if self.overlay is not None:  # read by the server at start-up, removed after
                folder = stack.enter_context(tempfile.TemporaryDirectory(prefix="jumper-view-"))
                overlay = Path(folder) / "overlay.html"
                overlay.write_text(self.overlay, encoding="utf-8")
                args += ["--overlay", str(overlay)]
            return self._launch(args)

    def _launch(self, args: list[str]) -> MeshcatServer:
        env = dict(os.environ)
        package_root = str(Path(__file__).resolve().parents[2])  # the folder holding sim/
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [package_root, env.get("PYTHONPATH")]))
        self.process = subprocess.Popen(
            args,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            env=env,
            start_new_session=True,  # a Ctrl-C in the terminal reaches the parent only
        )
        lines: list[str] = []

        def read_urls():
            for raw in self.process.stdout:
                line = raw.decode("utf-8", "replace").strip()
                lines.append(line)
                if line.startswith(("web_url=", "error=")):
                    return

        reader = threading.Thread(target=read_urls, daemon=True)
        reader.start()
        reader.join(self.timeout)
        values = dict(line.split("=", 1) for line in lines if "=" in line)
        if "web_url" not in values:
            stderr = b""
            if reader.is_alive():
                problem = f"did not start within {self.timeout:g} s"
            else:
                with contextlib.suppress(subprocess.TimeoutExpired):
                    stderr = self.process.communicate(timeout=5)[1]
                problem = values.get("error") or _last_line(stderr) or "exited at start-up"
            self.stop()
            where = f"port {self.requested_port}" if self.requested_port is not None else ""
            raise ViewerError(f"meshcat server {where}".strip() + f": {problem}")
        # the pipes exist (stdin, stdout, stderr=PIPE); typeshed types them as optional
        cast(IO[bytes], self.process.stdout).close()
        cast(IO[bytes], self.process.stderr).close()
        self.zmq_url, self.web_url = values["zmq_url"], values["web_url"]
        self.port = int(self.web_url.rsplit(":", 1)[1].split("/", 1)[0])
        return self

    def visualizer(self, timeout: float = 30.0):
        """A ``meshcat.Visualizer`` connected to this server (replies awaited ``timeout`` s)."""
        import meshcat
        import zmq

        with contextlib.redirect_stdout(io.StringIO()):  # it prints the URL
            vis = meshcat.Visualizer(zmq_url=self.zmq_url)
        socket = vis.window.zmq_socket
        socket.setsockopt(zmq.RCVTIMEO, int(1e3 * timeout))
        socket.setsockopt(zmq.LINGER, 0)
        return vis

    def stop(self) -> None:
        """Stop the server and wait until it is gone (idempotent)."""
        proc, self.process = self.process, None
        if proc is None:
            return
        with contextlib.suppress(OSError):
            # the server's watchdog sees EOF and stops its loop (stdin=PIPE: it exists)
            cast(IO[bytes], proc.stdin).close()
        try:
            proc.wait(timeout=3)
        except subprocess.TimeoutExpired:
            proc.terminate()
            try:
                proc.wait(timeout=3)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()

    def __enter__(self) -> MeshcatServer:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()


def _last_line(data: bytes) -> str:
    text = data.decode("utf-8", "replace").strip()
    return text.splitlines()[-1] if text else ""


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``python -m sim.viz.meshcat_server [--port N]``."""
    import argparse

    parser = argparse.ArgumentParser(description="meshcat server on 127.0.0.1 only")
    parser.add_argument("--port", type=int, default=None, help="HTTP port (0: any free port)")
    parser.add_argument("--overlay", default=None, help="a file of HTML added to the page")
    args = parser.parse_args(argv)
    return _serve(args.port, args.overlay)


if __name__ == "__main__":
    raise SystemExit(main())
