"""Where a campaign's cases run: a local process pool, or Dask distributed.

Both take the same list of chunks (consecutive cases) and run the same function on each
(run_case.run_cases), so a row depends only on its case, never on the executor: same values,
same seeds, same numbers.
  local  concurrent.futures.ProcessPoolExecutor with `workers` processes (default: the cores).
         A worker that dies (killed, out of memory) breaks the pool: the rows completed so far
         are kept and the campaign stops, to be finished with --resume. The driver also checks
         the workers every WATCH_PERIOD_S: a worker killed while it held the pool's call queue
         can leave the pool waiting for ever. A worker ends when the driver does (killed
         too): the kernel's parent-death signal and a thread watching the parent.
  dask   distributed.Client on a LocalCluster of `workers` single-threaded worker processes,
         or on a running scheduler (`address`). A worker that dies is replaced by its nanny and
         its tasks rerun elsewhere; a chunk that kills workers repeatedly (distributed's
         allowed-failures) is left for --resume.
"""

from __future__ import annotations

import ctypes
import math
import os
import signal
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Iterator

from tether_base.errors import ScenarioError
from tether_sim.campaign.run_case import run_cases

__all__ = ["make_executor", "chunked", "default_chunk_size", "LocalExecutor", "DaskExecutor",
           "WorkerLost"]


WATCH_PERIOD_S = 1.0  # how often the local pool's workers are checked for a death
PARENT_WATCH_S = 1.0  # how often a worker checks that its driver is alive
_PR_SET_PDEATHSIG = 1  # linux/prctl.h


class WorkerLost(RuntimeError):
    """A worker died; the chunks it held did not complete (rerun with --resume)."""


def default_chunk_size(n_cases: int, workers: int) -> int:
    """About eight chunks per worker (balance at the end), at most 50 cases (a lost chunk is
    cheap to redo; rows reach the table within seconds)."""
    return max(1, min(50, math.ceil(n_cases / (8 * max(workers, 1)))))


def chunked(cases: list, size: int) -> list[list]:
    return [cases[i:i + size] for i in range(0, len(cases), size)]


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def _end_with_driver(driver_pid: int) -> None:
    """In a pool worker: end when the driver ends, however it ends. The kernel sends SIGKILL
    when the parent dies (prctl PR_SET_PDEATHSIG, Linux); a thread checks the parent too,
    where prctl is missing. SIGINT is the driver's to handle: it ends the workers itself."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    except (OSError, AttributeError):  # not Linux: the thread below alone
        pass
    if os.getppid() != driver_pid:  # the driver died before prctl took effect
        os._exit(1)

    def watch() -> None:
        while os.getppid() == driver_pid:
            time.sleep(PARENT_WATCH_S)
        os._exit(1)

    threading.Thread(target=watch, name="driver-watch", daemon=True).start()


class LocalExecutor:
    kind = "local"

    def __init__(self, workers: int | None = None):
        self.workers = workers or _cores()
        self._pool = ProcessPoolExecutor(max_workers=self.workers, initializer=_end_with_driver,
                                         initargs=(os.getpid(),))
        self._broken = False

    def run(self, spec, chunks: list[list], logs_dir: str | None) -> Iterator[list[dict]]:
        """Rows of each chunk as it completes; WorkerLost if the pool broke or a worker died."""
        pending = {self._pool.submit(run_cases, spec, chunk, logs_dir) for chunk in chunks}
        lost = 0
        while pending:
            finished, pending = wait(pending, timeout=WATCH_PERIOD_S, return_when=FIRST_COMPLETED)
            for fut in finished:
                try:
                    yield fut.result()
                except BrokenProcessPool:
                    lost += 1
            # the pool does not always notice a death: a worker killed while it held the call
            # queue's lock leaves the others blocked and the pool waiting for ever
            if lost or (not finished and self._a_worker_died()):
                for fut in pending:  # keep what completed; the rest is lost
                    if fut.done() and not fut.cancelled() and fut.exception() is None:
                        yield fut.result()
                    else:
                        lost += 1
                self._broken = True
                raise WorkerLost(f"a worker process died: {lost} chunk(s) of cases did not "
                                 "complete (the completed ones are in the table)")

    def _a_worker_died(self) -> bool:
        return any(p.exitcode is not None for p in list((self._pool._processes or {}).values()))

    def pids(self) -> list[int]:
        return [p.pid for p in list((self._pool._processes or {}).values())]

    def close(self, abort: bool = False) -> None:
        """Wait for the workers to end; abort (a signal, an error): end them at once."""
        if abort or self._broken or self._a_worker_died():
            # the survivors may be blocked on the queue a dead worker held: end them (they are
            # this process's own children) rather than wait for them
            procs = list((self._pool._processes or {}).values())
            for proc in procs:
                if proc.exitcode is None:
                    proc.kill()
            for proc in procs:
                proc.join(timeout=5.0)
            self._pool.shutdown(wait=False, cancel_futures=True)
            return
        self._pool.shutdown(wait=True, cancel_futures=True)


class DaskExecutor:
    kind = "dask"

    def __init__(self, workers: int | None = None, address: str | None = None):
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise ScenarioError("executor dask needs distributed: pip install "
                                "'tethersim[campaign]'") from None
        self.cluster = None
        if address:
            try:
                self.client = Client(address, timeout="30s")
            except (OSError, TimeoutError) as exc:  # nothing was written: a bad address
                raise ScenarioError(f"executor dask: no scheduler answered at {address} "
                                    f"({type(exc).__name__}: {exc})") from None
        else:
            import logging

            self.cluster = LocalCluster(n_workers=workers or _cores(), threads_per_worker=1,
                                        processes=True, dashboard_address=None,
                                        silence_logs=logging.ERROR)
            try:
                self.client = Client(self.cluster)
            except BaseException:
                self.cluster.close()
                raise
        self.workers = len(self.client.scheduler_info(n_workers=-1)["workers"])

    def run(self, spec, chunks: list[list], logs_dir: str | None) -> Iterator[list[dict]]:
        from distributed import as_completed

        spec_future = self.client.scatter(spec, broadcast=True, hash=False)
        futures = [self.client.submit(run_cases, spec_future, chunk, logs_dir, pure=False,
                                      key=f"campaign-{spec.name}-{chunk[0].case_id}-{i}")
                   for i, chunk in enumerate(chunks)]
        lost = []
        for fut in as_completed(futures):
            try:
                yield fut.result()
            except Exception as exc:  # noqa: BLE001 - KilledWorker and the like
                lost.append(f"{type(exc).__name__}: {exc}")
        if lost:
            raise WorkerLost(f"{len(lost)} chunk(s) of cases did not complete ({lost[0]})")

    def close(self, abort: bool = False) -> None:
        try:
            self.client.close()
        finally:
            if self.cluster is not None:
                self.cluster.close()


def make_executor(kind: str, workers: int | None = None, address: str | None = None):
    if kind == "local":
        if address:
            raise ScenarioError("--address names a Dask scheduler: use it with --executor dask")
        return LocalExecutor(workers)
    if kind == "dask":
        return DaskExecutor(workers, address)
    raise ScenarioError(f"executor {kind!r}: must be local or dask")
