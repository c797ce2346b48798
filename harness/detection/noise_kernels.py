"""The two sequential steps of `gt-noise` along each gt track, as numba kernels beside their
numpy definitions (tests check they agree).

Both walk boxes in track order (`order` sorts them by track, then frame); `follows[k]` says
that box order[k] continues the track of order[k - 1] (the same track; for the miss chain, the
next frame). The numpy versions step through the k-th box of every track at once. The kernels
are called with every argument passed, so `cache=True` compiles them once per machine.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def markov_detected(u, order, follows, p_first, p_stay, p_recover, out):  # noqa: PLR0913
    """out[i] = u[i] < p, p the chain's P(detected) given whether the previous box was."""
    previous = False
    for k in range(order.shape[0]):
        i = order[k]
        if follows[k]:
            p = p_stay[i] if previous else p_recover[i]
        else:
            p = p_first[i]
        previous = u[i] < p
        out[i] = previous


@njit(cache=True, nogil=True)
def ar1_errors(eps, order, follows, frame, rho, out):  # noqa: PLR0913
    """out[i] = rho^k out[j] + sqrt(1 - rho^2k) eps[i] per column, j the track's previous box
    k frames earlier; a track's first box takes eps[i]."""
    previous = -1
    for k in range(order.shape[0]):
        i = order[k]
        for c in range(eps.shape[1]):
            if follows[k]:
                r = rho[c] ** (frame[i] - frame[previous])
                out[i, c] = r * out[previous, c] + np.sqrt(1.0 - r * r) * eps[i, c]
            else:
                out[i, c] = eps[i, c]
        previous = i


def _positions(follows: np.ndarray) -> np.ndarray:
    """Each box's position within its run of `follows` (0 at a run's start)."""
    starts = np.flatnonzero(~follows)
    run = np.cumsum(~follows) - 1
    return np.arange(len(follows)) - starts[run]


def markov_detected_numpy(u, order, follows, p_first, p_stay, p_recover) -> np.ndarray:
    out = np.zeros(len(u), bool)
    pos = _positions(follows)
    for j in range(int(pos.max(initial=-1)) + 1):
        at = order[pos == j]
        if j == 0:
            out[at] = u[at] < p_first[at]
            continue
        before = order[np.flatnonzero(pos == j) - 1]
        p = np.where(out[before], p_stay[at], p_recover[at])
        out[at] = u[at] < p
    return out


def ar1_errors_numpy(eps, order, follows, frame, rho) -> np.ndarray:
    out = np.zeros_like(eps)
    pos = _positions(follows)
    for j in range(int(pos.max(initial=-1)) + 1):
        at = order[pos == j]
        if j == 0:
            out[at] = eps[at]
            continue
        before = order[np.flatnonzero(pos == j) - 1]
        r = rho[None, :] ** (frame[at] - frame[before])[:, None]
        out[at] = r * out[before] + np.sqrt(1.0 - r * r) * eps[at]
    return out
