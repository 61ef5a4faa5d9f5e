"""Sweeps hardened (issue 31): sizes bounded before work starts (item 7), a ``--scheduler``
that is not a Dask scheduler a timeout, not a hang (item 6), a tampered ``sweep.csv`` refused
on ``--resume`` (the minor ones).

``--samples 1000000000`` ran out of memory after 41 s; a 1000 x 1000 grid grew to 2.6 GB with
no case run; ``--workers 24`` forked 24 processes for 2 cases. Now each is refused at once (one
line naming the bound, exit 2, nothing written), and a sweep forks no more workers than cases.
"""

import contextlib
import http.server
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

import sim
from sim.cli import main
from sim.sweeps import MAX_CASES, SUMMARY_COLUMNS, WORKERS_PER_CORE, SweepSpec

from .test_sweep import LOOPBACK, WORKER_LOOPBACK

MOST = WORKERS_PER_CORE * (os.cpu_count() or 1)
THOUSAND = ",".join(str(0.30 + i * 1e-5) for i in range(1000))


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--random", "kp_x=0:50", "--samples", "1000000000"], f"at most {MAX_CASES}"),
        (
            ["--grid", f"jump_height={THOUSAND}", "--grid", f"pushoff_duration={THOUSAND}"],
            f"1000000 cases (1000 x 1000): a sweep runs at most {MAX_CASES}",
        ),
        (
            ["--grid", "mu=0.5,0.6,0.7", "--random", "kp_x=0:50", "--samples", "50000"],
            f"150000 cases (3 x 50000): a sweep runs at most {MAX_CASES}",
        ),
        (["--grid", "mu=0.5,0.8", "--workers", str(MOST + 1)], f"expected at most {MOST}"),
    ],
    ids=["samples", "grid", "grid-times-samples", "workers"],
)
def test_a_sweep_too_large_is_refused_before_it_starts(tmp_path, capsys, args, needle):
    out = tmp_path / "never"
    start = time.monotonic()
    try:
        code = main(["sweep", *args, "--out", str(out), "--quiet"])
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and needle in err, err
    assert time.monotonic() - start < 10 and not out.exists()


def test_the_api_refuses_it_too():
    with pytest.raises(sim.SweepError, match=f"at most {MAX_CASES}"):
        SweepSpec.build(random={"kp_x": (0, 50)}, samples=MAX_CASES + 1)


def test_no_more_workers_than_cases(tmp_path):
    """Two workers asked for one case: one process is forked (sweep.json says how many)."""
    out = tmp_path / "s"
    frame = sim.sweep(grid={"t_max": [0.3]}, workers=min(2, MOST), out=out)
    assert len(frame) == 1
    assert json.loads((out / "sweep.json").read_text())["workers"] == 1


def silent_listener(says: bytes = b""):
    """A TCP port that accepts connections and says ``says`` (nothing by default), then waits."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(16)
    held = []

    def accept():
        while True:
            try:
                conn, _ = server.accept()
                conn.sendall(says)
            except OSError:
                return
            held.append(conn)

    threading.Thread(target=accept, daemon=True).start()
    return server, server.getsockname()[1]


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


NOT_SCHEDULERS = ("silent-tcp", "http", "bytes")


@pytest.fixture(scope="module")
def not_schedulers(tmp_path_factory):
    """One ``jumper sweep --scheduler`` per kind of listener that is not a Dask scheduler, all
    started at once (two of them wait out the 10 s handshake: side by side, not one after the
    other); each test below reads its own. Yields kind -> (process, start time, out folder)."""
    runs, servers = {}, []
    for kind in NOT_SCHEDULERS:
        if kind == "http":
            server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), _Quiet)
            threading.Thread(target=server.serve_forever, daemon=True).start()
            port = server.server_address[1]
            servers.append(server.shutdown)
        else:
            server, port = silent_listener(
                (2**62).to_bytes(8, "little") * 8 if kind == "bytes" else b""
            )
            servers.append(server.close)
        out = tmp_path_factory.mktemp(kind) / "never"
        proc = subprocess.Popen(
            [sys.executable, "-m", "sim.cli", "sweep", "--grid", "mu=0.8", "--quiet"]
            + ["--scheduler", f"tcp://127.0.0.1:{port}", "--out", str(out)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        runs[kind] = (proc, time.monotonic(), out)
    try:
        yield runs
    finally:
        for proc, _, _ in runs.values():
            if proc.poll() is None:
                proc.kill()
                proc.communicate()
        for stop in servers:
            stop()


@pytest.mark.dask
@pytest.mark.parametrize("kind", NOT_SCHEDULERS)
def test_a_scheduler_address_that_is_not_a_scheduler_times_out(not_schedulers, kind):
    """Issue 31, item 6: Dask's handshake waited without a timeout (an HTTP server: still
    running at 590 s; a listener that never answers: 120 s). And a minor one: a listener whose
    first bytes Dask's connect reads as a frame length of exabytes was called "unreachable
    (Unable to allocate 4.00 EiB ...)"; it is not a Dask scheduler."""
    proc, start, out = not_schedulers[kind]
    _, stderr = proc.communicate(timeout=90)
    assert time.monotonic() - start < 60
    assert proc.returncode == 2, stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in stderr, stderr
    assert "no Dask handshake within 10 s" in lines[0] or "not a Dask scheduler" in lines[0]
    if kind == "bytes":
        assert "not a Dask scheduler" in lines[0] and "allocate" not in lines[0], lines[0]
    assert not out.exists()


def test_local_workers_die_with_a_sigkilled_sweep(tmp_path):
    """Issue 31, item 8: after SIGKILL of ``jumper sweep`` its local workers (re-parented,
    ~560 MB each) ran on 78 s later. Now none is alive within 5 s (``ps`` by psutil)."""
    import psutil

    grid = ["--grid", "jump_height=0.3,0.31,0.32,0.33,0.34,0.35", "--grid", "dt=1e-4"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "sim.cli", "sweep", *grid, "--workers", "2", "--quiet"]
        + ["--out", str(tmp_path / "s")],
        stderr=subprocess.PIPE,
    )
    workers = []
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and len(workers) < 2:
            workers = psutil.Process(proc.pid).children()
            time.sleep(0.05)
        assert len(workers) == 2, "the sweep forked no workers"
        time.sleep(1.0)  # the workers are running cases
        assert proc.poll() is None, "the sweep ended before the kill"
        proc.kill()
        proc.wait(timeout=30)
        deadline = time.monotonic() + 5
        alive = workers
        while alive and time.monotonic() < deadline:
            alive = [w for w in alive if _alive(w)]
            time.sleep(0.05)
        assert not alive, f"workers still running 5 s after SIGKILL: {[w.pid for w in alive]}"
    finally:  # orphans are no longer our children: killed by the pids recorded
        for worker in [*workers, *psutil.Process().children(recursive=True)]:
            with contextlib.suppress(psutil.Error):
                worker.kill()
        if proc.poll() is None:
            proc.kill()
        proc.stderr.close()


def _alive(process) -> bool:
    import psutil

    try:
        return process.is_running() and process.status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


TWO = ["--grid", "mu=0.5,0.6", "--grid", "contact=physical"]


def _row(case: str, mu: str) -> str:
    return ",".join([case, mu, "physical", "landed", "landed", *[""] * len(SUMMARY_COLUMNS)])


@pytest.mark.parametrize(
    "rows, needle",
    [
        ([("0", "0.5"), ("1", "0.6"), ("1", "0.6")], "line 4: case 1 again (first on line 3)"),
        ([("0", "0.5"), ("-1", "0.6")], "line 3: case '-1', expected a case index 0..1"),
        ([("0", "0.5"), ("2", "0.6")], "line 3: case '2', expected a case index 0..1"),
        ([("01", "0.6")], "line 2: case '01', expected a case index 0..1"),
        ([("0", "0.5"), ("1",), ("1", "0.6")], "line 3: 1 cells for"),
    ],
    ids=["duplicated", "minus-one", "out-of-range", "leading-zero", "short-row"],
)
def test_a_tampered_sweep_csv_is_refused_on_resume(tmp_path, capsys, rows, needle):
    """A duplicated row or a case -1 was taken on --resume ("3 cases: 3 landed" of 2; -1 read
    as the last case); now one line naming the row, exit 2, before anything runs or is written."""
    out = tmp_path / "s"
    out.mkdir()
    spec = SweepSpec.build({"mu": [0.5, 0.6], "contact": ["physical"]})
    columns = ",".join(spec.columns)
    lines = [columns, *(_row(*r) if len(r) == 2 else r[0] for r in rows)]
    (out / "sweep.csv").write_text("\n".join(lines) + "\n")
    info = {"command": [], "sweep": spec.to_json(), "cases": 2, "complete": False}
    (out / "sweep.json").write_text(json.dumps(info))
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    try:
        code = main(["sweep", *TWO, "--out", str(out), "--resume", "--quiet", "--workers", "1"])
    except SystemExit as exc:
        code = exc.code
    captured = capsys.readouterr()
    assert code == 2 and captured.err.count("\n") == 1 and needle in captured.err, captured
    assert "sweep.csv" in captured.err and not captured.out
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


@contextlib.contextmanager
def _dask_cluster(tmp_path, env=None):
    """A Dask scheduler on a free port (its address) and a way to start workers without a
    nanny (the worker's process is the worker: a nanny would start another); all killed after."""
    dask = str(Path(sys.executable).parent / "dask")
    file = tmp_path / "scheduler.json"
    log = open(tmp_path / "dask.log", "w")
    common = ["--no-dashboard"]
    procs = []

    def start(*command, **kwargs):
        proc = subprocess.Popen(list(command), **kwargs)
        procs.append(proc)
        return proc

    def worker():
        command = [dask, "worker", "--scheduler-file", str(file), "--nthreads", "1"]
        command += ["--no-nanny", *WORKER_LOOPBACK, *common]
        return start(*command, stdout=log, stderr=subprocess.STDOUT)

    try:
        scheduler_env = {**os.environ, **(env or {})}
        command = [dask, "scheduler", "--scheduler-file", str(file), *LOOPBACK, *common]
        start(*command, stdout=log, stderr=subprocess.STDOUT, env=scheduler_env)
        deadline = time.monotonic() + 60
        while not file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        yield json.loads(file.read_text())["address"], worker, start
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
            proc.wait(timeout=30)
        log.close()


def _rows(out: Path, at_least: int, within: float = 120) -> None:
    deadline = time.monotonic() + within
    table = out / "sweep.csv"
    while time.monotonic() < deadline and not (
        table.exists() and table.read_text().count("\n") >= at_least + 1
    ):
        time.sleep(0.05)


def _sweep_command(address: str, out: Path, *grid: str) -> list[str]:
    command = [sys.executable, "-m", "sim.cli", "sweep", "--scheduler", address]
    for axis in grid:
        command += ["--grid", axis]
    return [*command, "--grid", "dt=1e-4", "--out", str(out), "--quiet"]


@pytest.mark.dask
def test_a_sweep_whose_only_dask_worker_dies_stops_in_one_line(tmp_path):
    """Its cases were queued on a cluster left without a worker and the sweep waited silently,
    for ever; now it stops once there has been no worker for the executor's timeout (10 s), the
    finished cases kept for --resume.

    The worst moment: a case finished on the worker, its result not yet fetched by the sweep, when
    the worker dies (the sweep is stopped, SIGSTOP, over that moment). Dask then waits for the lost
    result to be computed again, on no worker; the sweep blocked in ``future.result()`` for ever
    (CI, stop 36: the race hit by chance). It fetches results in the client's thread now.
    """
    from distributed import Client

    def in_memory(dask_scheduler):
        return sum(task.state == "memory" for task in dask_scheduler.tasks.values())

    with _dask_cluster(tmp_path) as (address, worker, start):
        worker = worker()
        out = tmp_path / "s"
        # physical: mu is the toe's friction there (in ideal contact it is refused, issue 27)
        grid = ("jump_height=0.3,0.31,0.32", "mu=0.5,0.6,0.7,0.8", "contact=physical")
        sweep = start(*_sweep_command(address, out, *grid), stderr=subprocess.PIPE, text=True)
        _rows(out, 1)
        assert sweep.poll() is None, "the sweep ended before the worker died"
        os.kill(sweep.pid, signal.SIGSTOP)
        try:
            with Client(address, set_as_default=False, timeout="30s") as client:
                deadline = time.monotonic() + 60
                while client.run_on_scheduler(in_memory) < 2 and time.monotonic() < deadline:
                    time.sleep(0.05)  # a second case done, its result held on the worker
                assert client.run_on_scheduler(in_memory) >= 2
            worker.kill()
            worker.wait(timeout=30)
        finally:
            os.kill(sweep.pid, signal.SIGCONT)
        killed = time.monotonic()
        _, err = sweep.communicate(timeout=90)
        assert time.monotonic() - killed < 40
        assert sweep.returncode == 2 and "Traceback" not in err, err
        lines = err.strip().splitlines()
        assert len(lines) == 1 and "no worker for 10 s" in lines[0] and "--resume" in lines[0]
        table = (out / "sweep.csv").read_text().splitlines()
        assert 2 <= len(table) < 13
        assert not json.loads((out / "sweep.json").read_text())["complete"]


@pytest.mark.dask
def test_a_case_whose_dask_worker_dies_under_it_is_an_error_row_and_the_sweep_goes_on(tmp_path):
    """A scheduler that retries no task (allowed-failures 0) fails the case whose worker was
    killed under it (KilledWorker): its row says so, and the other cases run on a new worker.
    The scheduler sends a one-thread worker up to two cases ahead (worker-saturation 1.1): both
    are lost with it."""
    env = {"DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "0"}
    with _dask_cluster(tmp_path, env) as (address, worker, start):
        first = worker()
        out = tmp_path / "s"
        command = _sweep_command(address, out, "jump_height=0.3,0.31,0.32")
        sweep = start(*command, stderr=subprocess.PIPE, text=True)
        _rows(out, 1)
        # held under the second case (one thread: the cases run one after the other) while a
        # second worker joins, then killed: the sweep is never left without a worker
        os.kill(first.pid, signal.SIGSTOP)
        worker()
        from distributed import Client

        with Client(address, set_as_default=False, timeout="30s") as client:
            client.wait_for_workers(2, timeout=120)
        first.kill()
        first.wait(timeout=30)
        _, err = sweep.communicate(timeout=120)
        assert sweep.returncode == 0 and not err.strip(), err
    rows = (out / "sweep.csv").read_text().splitlines()[1:]
    lost = [r for r in rows if ",error,KilledWorker: the Dask worker running this case" in r]
    assert len(rows) == 3 and 1 <= len(lost) <= 2, rows
    assert all(",landed," in r for r in rows if r not in lost), rows
    assert json.loads((out / "sweep.json").read_text())["complete"]


def test_dask_log_lines_are_held_while_a_sweep_runs():
    """Dask's child loggers have levels of their own (``distributed.client`` is at WARNING):
    quieting ``distributed`` alone let "Couldn't gather 1 keys, rescheduling" through as a
    second stderr line of a sweep whose worker died (a fresh clone's CI run). Each is held now,
    nested holds included, and restored after."""
    import logging

    import distributed  # noqa: F401 (its loggers configured as a sweep's are)

    from sim.executors import _quiet_dask

    client = logging.getLogger("distributed.client")
    before = client.level
    assert client.isEnabledFor(logging.WARNING)
    with _quiet_dask():
        assert not client.isEnabledFor(logging.WARNING)
        with _quiet_dask():
            assert not client.isEnabledFor(logging.ERROR)
        assert not client.isEnabledFor(logging.WARNING)  # the outer hold still holds
    assert client.level == before and client.isEnabledFor(logging.WARNING)
