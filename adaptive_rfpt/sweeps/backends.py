"""Where the points run: in this process, on local processes, or on a Dask cluster.

Each backend's :meth:`run` takes :class:`~adaptive_rfpt.sweeps.worker.PointTask`
objects and yields ``(task, outcome)`` pairs as points finish, in any order.
A point that fails, diverges, or whose worker dies becomes an outcome; it never
stops the others. Ctrl-C (``KeyboardInterrupt``) stops the workers and
propagates.

- :class:`SerialBackend`: one point after another in this process.
- :class:`ProcessBackend`: a ``concurrent.futures.ProcessPoolExecutor`` (spawned
  processes, so it behaves alike on every platform; scripts that call
  :func:`~adaptive_rfpt.sweeps.run_sweep` need the usual
  ``if __name__ == "__main__":`` guard). It keeps at most ``workers`` points in
  flight; when a worker process dies, the points that were running are run
  again one at a time, and one that kills its worker alone is recorded as failed.
  Each worker watches its parent and exits when the sweep's process is gone
  (killed by SIGKILL, say), so no orphan keeps computing.
- :class:`DaskBackend`: a ``distributed.Client`` on a scheduler address, or on a
  ``LocalCluster`` it starts (one single-threaded worker process per core) when
  no address is given. The workers need ``adaptive_rfpt`` installed.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from collections import deque
from collections.abc import Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from ..errors import InputError
from .worker import PointTask, failed_outcome, run_point

#: Names of the executors.
EXECUTORS = ("local", "dask")
#: How often a worker checks that its parent is alive [s].
PARENT_POLL = 0.5


class SweepError(InputError):
    """A sweep cannot run as asked (a used folder, no Dask scheduler at the address, ...)."""


def default_workers() -> int:
    """Worker processes of the local executor: one per core."""
    return os.cpu_count() or 1


def make_backend(executor: str = "local", *, workers: int | None = None,
                 scheduler: str | None = None):
    """The backend for ``executor`` (``local`` or ``dask``)."""
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise SweepError(f"workers must be a whole number >= 1, got {workers!r}")
    if executor == "local":
        if scheduler is not None:
            raise SweepError("a scheduler address needs executor='dask'")
        n = workers if workers is not None else default_workers()
        return SerialBackend() if n == 1 else ProcessBackend(n)
    if executor == "dask":
        return DaskBackend(scheduler, workers)
    raise SweepError(f"unknown executor {executor!r}: choose one of {', '.join(EXECUTORS)}")


class SerialBackend:
    """Runs the points one after another in this process."""

    name = "serial"
    workers = 1

    def describe(self) -> str:
        return "1 worker (this process)"

    def run(self, tasks: Iterable[PointTask]) -> Iterator[tuple[PointTask, dict[str, Any]]]:
        for task in tasks:
            yield task, run_point(task)


class ProcessBackend:
    """Runs the points on ``workers`` local processes."""

    name = "local"

    def __init__(self, workers: int, function=run_point):
        self.workers = workers
        self.function = function  # a module-level function of a PointTask

    def describe(self) -> str:
        return f"{self.workers} local worker processes"

    def _pool(self, size: int) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(max_workers=size,
                                   mp_context=multiprocessing.get_context("spawn"),
                                   initializer=worker_init, initargs=(os.getpid(),))

    def run(self, tasks: Iterable[PointTask]) -> Iterator[tuple[PointTask, dict[str, Any]]]:
        pending = deque(tasks)
        if not pending:
            return
        size = min(self.workers, len(pending))
        suspects: set[str] = set()  # points that were running when a worker died
        in_flight: dict[Any, PointTask] = {}
        pool = self._pool(size)
        clean = False
        try:
            while pending or in_flight:
                while pending and len(in_flight) < size:
                    # A suspect runs alone, so that a second crash is its own.
                    if pending[0].key in suspects and in_flight:
                        break
                    task = pending.popleft()
                    in_flight[pool.submit(self.function, task)] = task
                    if task.key in suspects:
                        break
                done, _ = wait(list(in_flight), return_when=FIRST_COMPLETED)
                broken = False
                for future in done:
                    task = in_flight[future]
                    try:
                        outcome = future.result()
                    except BrokenProcessPool:
                        broken = True
                        continue
                    except Exception as exc:  # noqa: BLE001 - e.g. the task did not pickle
                        outcome = failed_outcome(f"{type(exc).__name__}: {exc}")
                    del in_flight[future]
                    yield task, outcome
                if broken:
                    crashed = list(in_flight.values())
                    in_flight.clear()
                    pool.shutdown(wait=True, cancel_futures=True)
                    for task in reversed(crashed):
                        if len(crashed) == 1 and task.key in suspects:
                            yield task, failed_outcome(
                                "the worker process died while running this point "
                                "(a crash in native code, or out of memory)")
                        else:
                            suspects.add(task.key)
                            pending.appendleft(task)
                    pool = self._pool(size)
            clean = True
        finally:
            if not clean:
                _terminate(pool)
            pool.shutdown(wait=True, cancel_futures=True)


def worker_init(parent: int) -> None:
    """Set up a worker process: Ctrl-C is left to the sweep's process (which stops
    the workers), and a watchdog ends the worker when ``parent`` is gone."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True,
                     name="adaptive-rfpt-parent-watchdog").start()


def _watch_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(PARENT_POLL)
    os._exit(1)  # the sweep's process died: nobody will read this point


def _terminate(pool: ProcessPoolExecutor) -> None:
    """Stop the pool's worker processes now (after Ctrl-C or an error)."""
    terminate = getattr(pool, "terminate_workers", None)  # Python >= 3.14
    if terminate is not None:
        try:
            terminate()
        except Exception:  # noqa: BLE001 - the pool may be broken already
            pass
        return
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        try:
            process.terminate()
        except Exception:  # noqa: BLE001
            pass


#: Seconds a Dask scheduler has to answer: the TCP connection and its handshake.
HANDSHAKE_TIMEOUT = 10.0
#: The largest first message (the handshake) taken from a scheduler [bytes]; Dask's
#: own reader allocates whatever length the peer's first 8 bytes declare.
MAX_HANDSHAKE_BYTES = 2**20


def scheduler_address(address: str) -> tuple[str, str, int | None]:
    """``(protocol, host, port)`` of a scheduler address (``tcp://HOST:PORT`` or
    ``HOST:PORT``; the port is None for protocols other than tcp); :class:`SweepError`
    when it is not one."""
    protocol, _, rest = address.rpartition("://")
    protocol = protocol or "tcp"
    if protocol != "tcp":
        return protocol, rest, None
    host, _, port = rest.rpartition(":")
    host = host.strip("[]")
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise SweepError(f"--scheduler: {address!r} is not a scheduler address HOST:PORT "
                         "(e.g. tcp://127.0.0.1:8786)")
    return protocol, host, int(port)


def probe_scheduler(address: str, timeout: float | None = None) -> None:
    """Check that a Dask scheduler answers at a tcp address: it sends its handshake
    (an 8-byte length, then the message) within ``timeout`` seconds (default
    :data:`HANDSHAKE_TIMEOUT`), of at most :data:`MAX_HANDSHAKE_BYTES`."""
    import socket
    import struct

    protocol, host, port = scheduler_address(address)
    if port is None:
        return
    timeout = HANDSHAKE_TIMEOUT if timeout is None else timeout
    where = f"the Dask scheduler at {address}"
    try:
        with socket.create_connection((host, port), timeout=timeout) as connection:
            head = b""
            while len(head) < 8:
                chunk = connection.recv(8 - len(head))
                if not chunk:
                    raise SweepError(f"{where} closed the connection before its handshake: "
                                     "is it a Dask scheduler?")
                head += chunk
    except TimeoutError:
        raise SweepError(f"{where} sent no Dask handshake within {timeout:g} s (the limit): "
                         "is it a Dask scheduler?") from None
    except OSError as exc:
        raise SweepError(f"cannot connect to {where}: {exc.strerror or exc}") from None
    (size,) = struct.unpack("<Q", head)
    if not 0 < size <= MAX_HANDSHAKE_BYTES:
        raise SweepError(f"{where} is not a Dask scheduler: its first message declares "
                         f"{size} bytes (a handshake has at most {MAX_HANDSHAKE_BYTES})")


class DaskBackend:
    """Runs the points on a Dask distributed cluster."""

    name = "dask"

    def __init__(self, scheduler: str | None = None, workers: int | None = None):
        if scheduler is not None:
            scheduler_address(scheduler)
        self.scheduler = scheduler
        self.workers = workers

    def describe(self) -> str:
        if self.scheduler:
            return f"the Dask cluster at {self.scheduler}"
        return f"a local Dask cluster of {self.workers or default_workers()} worker processes"

    def _connect(self):
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise SweepError("the dask executor needs Dask distributed: "
                             "pip install 'adaptive_rfpt[dask]'") from None
        if self.scheduler:
            probe_scheduler(self.scheduler)
            try:
                # Timeout: Dask's distributed.comm.timeouts.connect (default 30 s).
                return Client(self.scheduler, timeout=HANDSHAKE_TIMEOUT), None
            except (OSError, TimeoutError) as exc:
                raise SweepError(f"cannot connect to the Dask scheduler at {self.scheduler}: "
                                 f"{exc}") from None
        cluster = LocalCluster(n_workers=self.workers or default_workers(),
                               threads_per_worker=1, processes=True, dashboard_address=None)
        try:
            return Client(cluster), cluster
        except BaseException:
            cluster.close()
            raise

    def run(self, tasks: Iterable[PointTask]) -> Iterator[tuple[PointTask, dict[str, Any]]]:
        tasks = list(tasks)
        if not tasks:
            return
        from distributed import as_completed

        client, cluster = self._connect()
        futures: dict[Any, PointTask] = {}
        try:
            for task in tasks:
                futures[client.submit(run_point, task, pure=False)] = task
            for future in as_completed(list(futures)):
                task = futures[future]
                try:
                    outcome = future.result()
                except Exception as exc:  # noqa: BLE001 - e.g. KilledWorker
                    outcome = failed_outcome(f"{type(exc).__name__}: {exc}")
                future.release()
                yield task, outcome
        finally:
            try:
                client.cancel(list(futures))
            except Exception:  # noqa: BLE001 - the client may be gone
                pass
            client.close()
            if cluster is not None:
                cluster.close()
