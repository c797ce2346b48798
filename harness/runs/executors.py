"""Where units run: in this process, in a pool of processes, or on a Dask cluster.

Each executor yields `(item, result)` as items finish, in whatever order they finish; the run
orders what it keeps by unit, so the numbers never depend on the executor.

Stopping is part of the contract, because a run is meant to be interrupted and resumed: when
the consumer stops (Ctrl-C, SIGTERM raised as `Interrupted`, an error), queued items are
cancelled and workers are stopped at once, not drained. Pool workers also die with the run's
process (SIGKILL included), so none is left writing units or holding memory. A Dask cluster
that has had no worker for `worker_timeout` seconds, or whose scheduler is gone, raises
`ExecutorLost` instead of waiting forever.
"""

from __future__ import annotations

import ctypes
import logging
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, CancelledError, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

EXECUTORS = ("serial", "process", "dask")
WORKER_TIMEOUT_ENV = "ROADTRACK_DASK_WORKER_TIMEOUT"  # seconds a Dask cluster may have no worker
WORKER_TIMEOUT = 60.0
_PR_SET_PDEATHSIG = 1  # <linux/prctl.h>
_SCHEDULER_LOST = "lost the connection to the Dask scheduler"
_POLL_S = 1.0  # how often a worker checks its parent, and a Dask run its cluster


class Interrupted(KeyboardInterrupt):
    """Ctrl-C or SIGTERM, with the signal and a line saying what is kept and how to resume.

    A KeyboardInterrupt, so code that cleans up after Ctrl-C cleans up after SIGTERM too; the
    CLI prints the line and exits 128 + the signal's number.
    """

    def __init__(self, message: str = "interrupted", signum: int = signal.SIGINT) -> None:
        super().__init__(message)
        self.signum = signum


def interrupt_within(exc: BaseException) -> KeyboardInterrupt | None:
    """The Ctrl-C (or SIGTERM) inside `exc`, if it is what `exc` wraps: a signal that lands
    while numba's dispatcher loads a cached kernel comes out as a SystemError chained to the
    KeyboardInterrupt, and is an interrupt all the same, not a crash."""
    seen: set[int] = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return None


class ExecutorLost(RuntimeError):
    """The executor can run no more units (no Dask worker, scheduler gone, a pool worker
    killed): not bad input, and resumable; the message says what is complete."""


def terminate_as_interrupt() -> None:
    """SIGTERM unwinds like Ctrl-C (workers stopped, the resume line, exit 143), once: a
    second SIGTERM kills at once, and the workers go with it (they die with their parent)."""
    def handler(signum: int, frame: Any) -> None:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        raise Interrupted("interrupted", signum)

    signal.signal(signal.SIGTERM, handler)


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
               else os.cpu_count() or 1)


def _serial(fn: Callable, items: Sequence) -> Iterator[tuple[Any, Any]]:
    for item in items:
        yield item, fn(item)


def _die_with(parent: int) -> None:
    """A pool worker's initializer: Ctrl-C is the parent's to act on (a worker that caught it
    would fail its unit and take the next one), and the worker must not outlive the parent
    (SIGKILL leaves no chance to stop it): the kernel kills it on Linux, and a thread watching
    the parent's pid does elsewhere, or if prctl is unavailable."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # The kernel's parent is the thread that started the worker: `execute`'s caller consumes
    # the iterator in one thread (a run's main thread), so that thread outlives its workers.
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):
            pass  # the watching thread below still applies
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True,
                     name="roadtrack-parent-watch").start()


def _watch_parent(parent: int) -> None:
    while os.getppid() == parent:  # checked first: the parent may be gone before prctl
        time.sleep(_POLL_S)
    os._exit(1)


def _stop_pool(pool: ProcessPoolExecutor) -> None:
    """Cancel what is queued and kill the workers: their units are lost either way (a record
    is written last, atomically), and waiting for them is what made Ctrl-C take minutes."""
    processes = list((pool._processes or {}).values())  # no public handle before 3.14
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        process.kill()
    for process in processes:
        process.join(timeout=5)


def _process(fn: Callable, items: Sequence, workers: int) -> Iterator[tuple[Any, Any]]:
    # spawn, not fork: a forked child inherits torch's and numba's threads half-initialised.
    context = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(max_workers=min(workers, len(items)), mp_context=context,
                               initializer=_die_with, initargs=(os.getpid(),))
    try:
        pending = {pool.submit(fn, item): item for item in items}
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)  # as each finishes
            for future in done:
                item = pending.pop(future)
                error = future.exception()
                if isinstance(error, BrokenProcessPool):
                    raise ExecutorLost("a worker process died (killed, or out of memory?)")
                if error is not None:  # the unit's own error: the units in flight finish
                    for other in pending:
                        other.cancel()
                    pool.shutdown(wait=True)
                    raise error
                yield item, future.result()
    except BaseException:  # Ctrl-C, SIGTERM, the consumer closing us, a lost worker
        _stop_pool(pool)
        raise
    pool.shutdown(wait=True)


def _dask(fn: Callable, items: Sequence, workers: int, scheduler: str | None,
          worker_timeout: float) -> Iterator[tuple[Any, Any]]:
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise ValueError("--executor dask needs dask.distributed: pip install "
                         "'roadtrack[dask]'") from None
    cluster = None
    if scheduler is None:  # a cluster on this machine: one single-threaded process a worker
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, preload=[__name__])
    try:
        client = Client(scheduler or cluster)
    except OSError as exc:  # no scheduler at that address (after Dask's connect timeout)
        if cluster is not None:
            cluster.close(timeout=10)
        raise ExecutorLost(f"cannot reach the Dask scheduler at {scheduler}: {exc}") from None
    futures: list[Any] = []
    try:
        futures = client.map(fn, list(items), pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        for future in _dask_finished(client, futures, worker_timeout):
            yield items[index[future.key]], future.result()
    finally:
        _close_dask(client, cluster, futures)


def dask_setup(worker: Any) -> None:
    """Dask's preload hook, run in every worker of the run's own LocalCluster (restarted ones
    too): Ctrl-C reaches the terminal's whole process group, and a worker that took it would
    print a traceback, so stopping is the run's; the tasks stopping cancels are no warnings
    either."""
    if threading.current_thread() is threading.main_thread():  # a Nanny's worker process
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    logging.getLogger("distributed.worker.state_machine").setLevel(logging.ERROR)


def _dask_finished(client: Any, futures: list[Any], worker_timeout: float) -> Iterator[Any]:
    """The futures as they finish, checking every second that the cluster can still run the
    rest: a cancelled future means the scheduler connection was lost, and no worker for
    `worker_timeout` seconds means nothing will ever finish."""
    from dask.distributed import wait as dask_wait

    pending, idle_since = set(futures), None
    while pending:
        try:
            done, pending = dask_wait(pending, timeout=_POLL_S, return_when="FIRST_COMPLETED")
        except TimeoutError:
            done = set()
        except CancelledError:  # what the client does to its futures when the scheduler goes
            raise ExecutorLost(_SCHEDULER_LOST) from None
        for future in done:
            if future.status == "cancelled":
                raise ExecutorLost(_SCHEDULER_LOST)
            yield future
        if not pending:
            return
        try:
            workers = len(client.nthreads(callback_timeout=10))
        except (OSError, TimeoutError, RuntimeError):
            raise ExecutorLost(_SCHEDULER_LOST) from None
        idle_since = None if workers else idle_since or time.monotonic()
        if idle_since is not None and time.monotonic() - idle_since >= worker_timeout:
            raise ExecutorLost(f"the Dask cluster has had no worker for {worker_timeout:g} s "
                               f"(${WORKER_TIMEOUT_ENV} sets how long)")


def _close_dask(client: Any, cluster: Any, futures: list[Any]) -> None:
    """Cancel what is left and let go of the cluster. A client whose scheduler is gone logs
    tracebacks as it closes: the run's own message says what happened, so they are muted."""
    client_log = logging.getLogger("distributed.client")
    level = client_log.level
    try:
        if client.status == "running":
            if futures:
                client.cancel([f for f in futures if not f.done()])
        else:
            client_log.setLevel(logging.CRITICAL)
        client.close(timeout=5)
    except Exception:  # closing a client whose scheduler has died
        pass
    finally:
        client_log.setLevel(level)
    if cluster is not None:
        cluster.close(timeout=10)


def worker_timeout_default() -> float:
    """$ROADTRACK_DASK_WORKER_TIMEOUT, else 60 s: how long a Dask run waits for a worker."""
    value = os.environ.get(WORKER_TIMEOUT_ENV)
    try:
        return WORKER_TIMEOUT if value is None else float(value)
    except ValueError:
        raise ValueError(f"${WORKER_TIMEOUT_ENV}={value!r} is not a number of seconds") from None


def execute(fn: Callable, items: Sequence, executor: str = "process", workers: int | None = None,
            scheduler: str | None = None, worker_timeout: float | None = None
            ) -> Iterator[tuple[Any, Any]]:
    """Run `fn` on every item; `fn` must be a module-level function (it is pickled).

    Close the iterator (or stop iterating on an exception) to stop: queued items are
    cancelled and workers stopped. `worker_timeout`: seconds a Dask cluster may have no worker
    before `ExecutorLost` (default `worker_timeout_default()`).
    """
    if executor not in EXECUTORS:
        raise ValueError(f"unknown executor {executor!r}; known: {', '.join(EXECUTORS)}")
    if scheduler is not None and executor != "dask":
        raise ValueError("--scheduler needs --executor dask")
    if not items:
        return iter(())
    workers = workers or default_workers()
    if executor == "serial" or (executor == "process" and workers == 1):
        return _serial(fn, items)
    if executor == "process":
        return _process(fn, items, workers)
    timeout = worker_timeout_default() if worker_timeout is None else worker_timeout
    return _dask(fn, items, workers, scheduler, timeout)
