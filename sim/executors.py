"""Where a sweep's cases run: local worker processes, or a Dask distributed cluster.

Both take jobs ``(index, values, names, keep)`` and yield each one's row of :func:`run_case`
(:mod:`sim.cases`) as it finishes; a case is deterministic, so both give the same rows bit
for bit. ``jumper sweep`` and ``jumper optimize --paper-best`` run on them.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import threading
import time
import uuid
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures import as_completed as futures_completed
from concurrent.futures.process import BrokenProcessPool
from typing import TYPE_CHECKING

from .cases import SUMMARY_COLUMNS, backend_in_use, format_cell, run_case
from .exceptions import SweepError

if TYPE_CHECKING:  # imported where a Dask sweep runs
    import distributed

WORKERS_PER_CORE = 4
"""Local workers per core at most (each is a process of ~500 MB)."""


def _worker_signals() -> None:  # Ctrl-C is the sweep's; SIGTERM (from the pool) ends it silently
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not the command's inherited handler


def _start_worker(lifeline: int | None = None, parent_end: int | None = None) -> None:
    """A local worker's start: Ctrl-C ignored, and a watchdog that ends it with its parent.

    ``lifeline`` is the read end of a pipe whose only write end the sweep's process holds
    (``parent_end``, closed here: a forked worker has a copy). When that process dies, even by
    SIGKILL, the read sees end of file and the worker exits: orphaned workers (~500 MB each)
    ran on for minutes before (issue 31, item 8).
    """
    _worker_signals()
    if lifeline is None:
        return
    with contextlib.suppress(OSError):
        if parent_end is not None:  # (given with the lifeline: the pipe's two ends)
            os.close(parent_end)

    def watch():
        with contextlib.suppress(OSError):
            while os.read(lifeline, 1):
                pass
        os._exit(1)  # the sweep is gone: nothing to report to, nobody to wait for

    threading.Thread(target=watch, name="jumper-lifeline", daemon=True).start()


# -- executors -------------------------------------------------------------------------------
class LocalExecutor:
    """Local worker processes, forked from this one.

    They start with :mod:`sim` imported, and a script needs no ``if __name__ == "__main__"``
    guard; they are forked before the progress bar's thread starts (:meth:`start`).
    """

    def __init__(self, workers: int | None = None, cases: int | None = None):
        if workers is not None and (
            isinstance(workers, bool) or not isinstance(workers, int) or workers < 1
        ):
            raise SweepError(f"workers {workers!r}: expected an integer >= 1")
        cores = os.cpu_count() or 1
        most = WORKERS_PER_CORE * cores
        if workers is not None and workers > most:
            raise SweepError(
                f"workers {workers}: expected at most {most} ({WORKERS_PER_CORE} per core, "
                f"{cores} cores)"
            )
        # no more processes than cases to run: each idle one would hold ~500 MB for nothing
        self.workers = max(1, min(workers or cores, cases if cases is not None else cores))
        self.name = "local"
        self.backend = backend_in_use()
        self._pool: ProcessPoolExecutor | None = None
        self._lifeline: tuple[int, int] | None = None
        self._futures: list[Future] = []

    def start(self) -> None:
        """Fork the workers now (a no-op submitted to each), before any other thread runs."""
        method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
        lifeline: tuple[int | None, int | None] = (None, None)  # _start_worker's defaults
        if method == "fork":  # a pipe the forked workers watch (_start_worker)
            self._lifeline = os.pipe()
            lifeline = self._lifeline
        self._pool = ProcessPoolExecutor(
            self.workers,
            mp_context=multiprocessing.get_context(method),
            initializer=_start_worker,
            initargs=lifeline,
        )
        self._pool.submit(int).result()

    def submit(self, fn, *args) -> Future:
        """Run ``fn(*args)`` in a worker (a module-level function; its answer is pickled)."""
        if self._pool is None:
            self.start()
        assert self._pool is not None
        future = self._pool.submit(fn, *args)
        self._futures.append(future)
        return future

    def run(self, jobs):
        """Yield each job's row as it finishes; ``jobs``: ``(index, values, names, keep)``."""
        if self._pool is None:
            self.start()
        self._futures = [self._pool.submit(run_case, *job) for job in jobs]
        for future in futures_completed(self._futures):
            try:
                row = future.result()
            except BrokenProcessPool:  # a worker was killed (out of memory, a signal)
                raise SweepError(
                    "a local worker process died (killed, out of memory?); the finished cases "
                    "are kept: the same command with --resume runs the others"
                ) from None
            yield row

    def close(self) -> None:
        """End the workers (a case still running with them), then the pool.

        The workers first: the pool's manager thread then fails the futures still pending
        (BrokenProcessPool, which nobody reads any more) before ``shutdown`` returns. Cancelling
        them first raced with it: on an interrupted sweep the manager thread set an exception on
        a cancelled future and printed an ``InvalidStateError`` traceback.
        """
        if self._lifeline is not None:  # the workers end with it (those running a case too)
            for fd in self._lifeline:
                with contextlib.suppress(OSError):
                    os.close(fd)
            self._lifeline = None
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


class DaskExecutor:
    """The cases on a running Dask distributed cluster (its scheduler's address).

    Raises:
        SweepError: the scheduler cannot be reached within ``timeout`` seconds.
    """

    def __init__(self, address: str, timeout: float = 10.0):
        self._quiet = None  # held from the first run to close() (_QuietDask)
        try:
            from distributed import Client
            from distributed.comm.addressing import parse_address, parse_host_port
        except ImportError as exc:  # pragma: no cover - a dependency of the package
            raise SweepError(f"--scheduler needs dask distributed ({exc})") from None
        if not isinstance(address, str) or not address.strip():
            raise SweepError(f"scheduler {address!r}: expected an address (tcp://host:8786)")
        try:
            scheme, location = parse_address(address)
            if scheme not in ("tcp", "tls", "ws", "wss"):
                raise ValueError(f"scheme {scheme!r}")
            host, port = parse_host_port(location)
            if not host or port is None or not 0 < int(port) < 65536:
                raise ValueError("no host and port")
        except (ValueError, TypeError) as exc:
            raise SweepError(
                f"scheduler {address!r}: not an address ({exc}; expected tcp://host:8786)"
            ) from None
        self.address = address
        self.timeout = timeout
        self.name = f"dask {address}"
        with _quiet_dask():
            _handshake(address, timeout)  # Client's own handshake has no timeout: it hung
        try:
            with _quiet_dask():
                self.client = Client(address, timeout=f"{timeout}s", set_as_default=False)
        except Exception as exc:  # OSError, TimeoutError, ValueError on a malformed address
            detail = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise SweepError(f"scheduler {address}: unreachable ({detail})") from None
        self._futures: list[distributed.Future] = []
        try:
            self.client.wait_for_workers(1, timeout=timeout)
        except Exception:  # TimeoutError: a scheduler without workers would wait forever
            self.close()
            raise SweepError(
                f"scheduler {address}: no worker joined within {timeout:g} s "
                "(start some: dask worker ADDRESS --nthreads 1)"
            ) from None
        self.workers = len(self.client.scheduler_info(n_workers=-1).get("workers", {}))
        backends = set(self.client.run(backend_in_use).values())
        if len(backends) != 1:
            self.close()
            raise SweepError(
                f"scheduler {address}: its workers run different backends ({sorted(backends)}): "
                "their rows would differ (install jumper alike on every worker)"
            )
        self.backend = backends.pop()
        self._futures = []

    def run(self, jobs):
        """Yield each job's row as it finishes (a lost worker's case is an error row).

        Raises:
            SweepError: the cluster has had no worker for :attr:`timeout` seconds with cases
                still to run (its only worker died: the scheduler would hold them forever).
        """
        from distributed import as_completed

        if self._quiet is None:  # until close(): the client's thread logs between two rows too
            self._quiet = _quiet_dask().__enter__()
        token = uuid.uuid4().hex[:12]  # keys unique to this sweep on a shared scheduler
        self._futures = [
            self.client.submit(run_case, *job, key=f"jumper-case-{job[0]}-{token}") for job in jobs
        ]
        index = {f.key: job for f, job in zip(self._futures, jobs, strict=True)}
        # with results: fetched in the client's thread, so a result lost with its worker (killed
        # between the case's end and the fetch: Dask then waits for it to be run again, on no
        # worker) leaves this loop polling, not blocked in future.result() for ever
        finished = as_completed(self._futures, loop=self.client.loop, with_results=True)
        alone_since = None  # when the cluster was first seen without a worker
        checked = time.monotonic()
        while not finished.is_empty():
            batch = finished.next_batch(block=False)
            for future, result in batch:
                yield self._row(future, result, index)
            if batch:
                alone_since = None
                continue
            time.sleep(DASK_POLL)
            if time.monotonic() - checked < WORKER_CHECK:
                continue
            checked = time.monotonic()
            if self._has_workers():
                alone_since = None
            elif alone_since is None:
                alone_since = checked
            elif checked - alone_since >= self.timeout:
                left = finished.count()
                raise SweepError(
                    f"scheduler {self.address}: no worker for {self.timeout:g} s with {left} "
                    "cases to run (its last worker died or left); the finished cases are kept: "
                    "start workers, then the same command with --resume runs the others"
                )

    def _has_workers(self) -> bool:
        try:
            with _quiet_dask():
                return bool(self.client.nthreads())
        except Exception:  # the scheduler is gone too: no worker either
            return False

    @staticmethod
    def _row(future, result, index) -> list[str]:
        """The case's row, from :func:`run_case`'s list or Dask's failure.

        A failed task gives ``(type, exception, traceback)`` (the worker died under the case:
        KilledWorker), a cancelled one an exception.
        """
        if isinstance(result, list):
            return result
        failure = result[0] if isinstance(result, tuple) else type(result)
        i, values, names, _ = index[future.key]
        cells = [str(i), *(format_cell(values[n]) for n in names)]
        # the type only: the message holds the sweep's own task key
        reason = f"{failure.__name__}: the Dask worker running this case was lost"
        return [*cells, "error", reason, *([""] * len(SUMMARY_COLUMNS))]

    def start(self) -> None:
        """Nothing to start: the cluster runs already."""

    def close(self) -> None:
        """Cancel the cases still queued and disconnect (the cluster keeps running)."""
        with _quiet_dask():
            with contextlib.suppress(Exception):
                self.client.cancel(self._futures)
            with contextlib.suppress(Exception):
                self.client.close()
        if self._quiet is not None:
            self._quiet.__exit__(None, None, None)
            self._quiet = None


DASK_POLL = 0.05
"""Seconds between two looks at a Dask sweep's finished cases."""
WORKER_CHECK = 1.0
"""Seconds between two checks that a Dask sweep's cluster still has a worker: a case queued on
a cluster without one waits forever (its only worker died and the sweep waited silently), so
after the executor's ``timeout`` without a worker the sweep stops, its finished cases kept."""


def _handshake(address: str, timeout: float) -> None:
    """Connect to ``address`` and ask who it is, within ``timeout`` seconds in all.

    ``distributed.Client`` waits for the handshake's answer without a timeout: a listener that
    never answers, or an HTTP server (whose reply Dask reads as a frame of exabytes), kept
    ``jumper sweep --scheduler`` waiting for minutes (issue 31, item 6).

    Raises:
        SweepError: unreachable, no answer in time, or an answer that is not a scheduler's.
    """
    import asyncio
    import socket

    from distributed.comm import connect
    from distributed.comm.addressing import parse_address, parse_host_port
    from distributed.security import Security

    scheme, location = parse_address(address)
    if scheme in ("tcp", "tls"):  # refused or no route: unreachable, not "no handshake" (Dask's
        host, port = parse_host_port(location)  # connect retries a refused port to its timeout)
        try:
            socket.create_connection((host, port), timeout=timeout).close()
        except TimeoutError:
            pass  # no answer at all: the handshake below says so
        except OSError as exc:
            raise SweepError(f"scheduler {address}: unreachable ({exc})") from None

    # the TLS settings of dask's configuration, as the client would use them
    connection_args = Security().get_connection_args("client")

    async def ask():
        deadline = time.monotonic() + timeout

        def left():
            return max(deadline - time.monotonic(), 0.001)

        try:
            comm = await asyncio.wait_for(
                connect(address, timeout=timeout, **connection_args), left()
            )
        except TimeoutError:
            return "no answer"
        except OSError as exc:  # refused, no route, closed (Dask's CommClosedError is one)
            detail = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise SweepError(f"scheduler {address}: unreachable ({detail})") from None
        except Exception as exc:  # Dask's connect reads a handshake: bytes that are not Dask's
            # (an HTTP server's reply read as a frame of exabytes: MemoryError) were called
            # "unreachable (Unable to allocate 3.07 EiB ...)"
            return f"an answer that is not Dask's ({type(exc).__name__})"
        try:
            await asyncio.wait_for(comm.write({"op": "identity", "reply": True}), left())
            return await asyncio.wait_for(comm.read(), left())
        except TimeoutError:
            return "no answer"
        except Exception as exc:  # a reply that is not Dask's (MemoryError on a bogus frame)
            return f"an answer that is not Dask's ({type(exc).__name__})"
        finally:
            comm.abort()

    reply = asyncio.run(ask())
    if reply == "no answer":
        raise SweepError(
            f"scheduler {address}: no Dask handshake within {timeout:g} s "
            "(is it a Dask scheduler's address?)"
        )
    if not isinstance(reply, dict):
        what = reply if isinstance(reply, str) else "an answer that is not Dask's"
        raise SweepError(f"scheduler {address}: not a Dask scheduler ({what})")
    if reply.get("type") != "Scheduler":
        raise SweepError(
            f"scheduler {address}: not a Dask scheduler (it says it is a {reply.get('type')!r})"
        )


class _QuietDask:
    """While held, every ``distributed`` logger at CRITICAL: Dask's lines are not the sweep's.

    The sweep's output is a row per case and one line on an error. Dask's child loggers have
    levels of their own, so each is set. A sweep's run holds it from its first case to
    :meth:`DaskExecutor.close`: the client's thread logs at any time ("Couldn't gather 1 keys,
    rescheduling" when a result was lost with its worker, in a fresh clone's CI run).
    """

    def __enter__(self):
        import logging

        names = [
            "distributed",
            *(n for n in logging.root.manager.loggerDict if n.startswith("distributed.")),
        ]
        self._levels = {name: logging.getLogger(name).level for name in names}
        for name in names:
            logging.getLogger(name).setLevel(logging.CRITICAL)
        return self

    def __exit__(self, *exc) -> None:
        import logging

        for name, level in self._levels.items():
            logging.getLogger(name).setLevel(level)


def _quiet_dask() -> _QuietDask:
    """A :class:`_QuietDask`, to hold in a ``with`` (they nest)."""
    return _QuietDask()
