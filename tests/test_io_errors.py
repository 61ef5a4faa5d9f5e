"""Every I/O failure of the CLI is one line and exit 2 (issue 16, item 6); nothing is replaced
that is not a file."""

import errno
import os
import signal
import stat
import subprocess
import sys

import pytest

import sim
from sim.cli import main
from sim.exceptions import ViewerError

FAST = ["--t-max", "0.3", "--no-animation"]


def one_line(capsys) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


def test_a_name_too_long_is_one_line(tmp_path, capsys):
    capsys.readouterr()
    assert main(["simulate", *FAST, "--out", str(tmp_path / ("a" * 300))]) == 2
    assert "File name too long" in one_line(capsys)


def test_a_full_disk_is_one_line_and_writes_nothing(tmp_path, capsys, monkeypatch):
    """ENOSPC while the files are made (in the staging folder): one line, the folder empty."""
    import sim.outputs.case

    def full(result, path):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))

    # where write_case finds it (sim.outputs became a package: the case is its own module)
    monkeypatch.setattr(sim.outputs.case, "write_csv", full)
    out = tmp_path / "run"
    capsys.readouterr()
    assert main(["simulate", *FAST, "--out", str(out)]) == 2
    assert "No space left on device" in one_line(capsys)
    assert list(out.iterdir()) == []


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full on this system")
def test_a_device_is_never_replaced_by_results(capsys):
    """``bench --json /dev/full``: refused before the benchmark runs; the device stays."""
    capsys.readouterr()
    assert main(["bench", "--quick", "--json", "/dev/full"]) == 2
    assert "not a file that can be replaced" in one_line(capsys)
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)


def test_a_fifo_in_the_output_folder_is_left_alone(tmp_path, capsys):
    out = tmp_path / "run"
    out.mkdir()
    os.mkfifo(out / "summary.json")
    capsys.readouterr()
    assert main(["simulate", *FAST, "--out", str(out)]) == 2
    one_line(capsys)
    assert stat.S_ISFIFO(os.stat(out / "summary.json").st_mode)
    assert sorted(p.name for p in out.iterdir()) == ["summary.json"]


def test_a_bad_mplbackend_does_not_stop_a_run(tmp_path):
    """The figures are files, drawn by Agg whatever MPLBACKEND says."""
    out = tmp_path / "run"
    env = {**os.environ, "MPLBACKEND": "no-such-backend"}
    proc = subprocess.run(
        [sys.executable, "-m", "sim.cli", "simulate", *FAST, "--out", str(out)],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert (out / "com.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_meshcat_server_dying_during_view_is_a_viewer_error(monkeypatch):
    """The server is killed once the scene is up: the next drawing command gets no reply, and
    ``serve`` raises ViewerError (the CLI's one line) within the reply timeout."""
    from sim.viz import meshcat_server, viewer

    servers = []
    original = meshcat_server.MeshcatServer.visualizer

    def remember(self, timeout=30.0):
        servers.append(self)
        return original(self, timeout)

    monkeypatch.setattr(meshcat_server.MeshcatServer, "visualizer", remember)
    monkeypatch.setattr(viewer, "REPLY_TIMEOUT", 1.0)
    result = sim.simulate(t_max=0.3)
    with pytest.raises(ViewerError, match="stopped answering"):
        viewer.serve(
            result, loops=None, on_ready=lambda url: os.kill(servers[0].pid, signal.SIGKILL)
        )
