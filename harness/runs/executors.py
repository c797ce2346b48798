"""Where units run: in this process, in a pool of processes, or on a Dask cluster.

Each executor yields `(item, result)` as items finish, in whatever order they finish; the run
orders what it keeps by unit, so the numbers never depend on the executor.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_EXCEPTION, ProcessPoolExecutor, wait
from typing import Any

EXECUTORS = ("serial", "process", "dask")


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
               else os.cpu_count() or 1)


def _serial(fn: Callable, items: Sequence) -> Iterator[tuple[Any, Any]]:
    for item in items:
        yield item, fn(item)


def _process(fn: Callable, items: Sequence, workers: int) -> Iterator[tuple[Any, Any]]:
    # spawn, not fork: a forked child inherits torch's and numba's threads half-initialised.
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=min(workers, len(items)), mp_context=context) as pool:
        pending = {pool.submit(fn, item): item for item in items}
        while pending:
            done, _ = wait(pending, return_when=FIRST_EXCEPTION)
            for future in done:
                item = pending.pop(future)
                if future.exception() is not None:
                    for other in pending:
                        other.cancel()
                    raise future.exception()
                yield item, future.result()


def _dask(fn: Callable, items: Sequence, workers: int, scheduler: str | None
          ) -> Iterator[tuple[Any, Any]]:
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise ValueError("--executor dask needs dask.distributed: pip install "
                         "'roadtrack[dask]'") from None
    cluster = None
    if scheduler is None:  # a cluster on this machine: one single-threaded process a worker
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
    client = Client(scheduler or cluster)
    try:
        futures = client.map(fn, list(items), pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        for future in as_completed(futures):
            yield items[index[future.key]], future.result()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def execute(fn: Callable, items: Sequence, executor: str = "process", workers: int | None = None,
            scheduler: str | None = None) -> Iterator[tuple[Any, Any]]:
    """Run `fn` on every item; `fn` must be a module-level function (it is pickled)."""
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
    return _dask(fn, items, workers, scheduler)
