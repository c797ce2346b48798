"""One thread a process for timed work (conventions.md, "Timing"), set in one place."""

from __future__ import annotations

import os

THREAD_VARIABLES = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS",
                    "NUMBA_NUM_THREADS")


def set_thread_variables() -> None:
    """For this process (if its libraries are not loaded yet) and every process it starts;
    a value the user set is kept."""
    for name in THREAD_VARIABLES:
        os.environ.setdefault(name, "1")


def pin_threads() -> None:
    """Before a timed pass: the variables, and a hard limit of one thread on the BLAS and
    OpenMP pools this process has already loaded (numpy may have been imported before any
    variable could act, as in a test process or a Dask worker)."""
    set_thread_variables()
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)
