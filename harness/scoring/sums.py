"""Sequential per-frame sums, in the order TrackEval adds them.

TrackEval accumulates `total += sum(frame_values)` frame by frame with plain float additions.
Reproducing that order makes our MOTP and LocA bit-identical to TrackEval's rather than
merely close. A numba kernel does it without a Python loop; the pure-Python fallback is the
reference the tests compare the kernel against.
"""

from __future__ import annotations

import numpy as np

try:
    from numba import njit
except ImportError:  # pragma: no cover - numba is a dependency, the fallback is for tests
    njit = None


def framewise_total_python(values: np.ndarray, offsets: np.ndarray) -> float:
    """Reference: ((0 + v0 + v1 + ...) of frame 0) + (... of frame 1) + ..., left to right."""
    vals = values.tolist()
    total = 0.0
    for a, b in zip(offsets[:-1].tolist(), offsets[1:].tolist(), strict=True):
        frame_sum = 0.0
        for v in vals[a:b]:
            frame_sum += v
        total += frame_sum
    return total


def _framewise_totals_kernel(values: np.ndarray, offsets: np.ndarray, out: np.ndarray) -> None:
    """values (k, n): one row per series; out (k,) receives each row's framewise total."""
    for k in range(values.shape[0]):
        total = 0.0
        for f in range(offsets.shape[0] - 1):
            frame_sum = 0.0
            for i in range(offsets[f], offsets[f + 1]):
                frame_sum += values[k, i]
            total += frame_sum
        out[k] = total


_kernel = njit(cache=True, nogil=True)(_framewise_totals_kernel) if njit else None


def framewise_totals(values: np.ndarray, offsets: np.ndarray, use_numba: bool = True) -> np.ndarray:
    """Framewise totals of each row of `values` (k, n) over frame `offsets` (frames + 1,)."""
    values = np.ascontiguousarray(np.atleast_2d(values), dtype=np.float64)
    offsets = np.ascontiguousarray(offsets, dtype=np.int64)
    out = np.zeros(values.shape[0])
    if use_numba and _kernel is not None:
        _kernel(values, offsets, out)
    else:
        for k in range(values.shape[0]):
            out[k] = framewise_total_python(values[k], offsets)
    return out
