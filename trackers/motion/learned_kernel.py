"""The `learned` model's features and forward pass as one numba pass over the agents.

`learned.features` and `learned.forward` (numpy) are the definition; this computes the same
numbers agent by agent without the (n, K, F) temporaries, which dominated a frame of a few
dozen tracks (0.6 ms against constvel's whole frame of 0.17 ms). The neighbour indices are
the numpy path's (`learned.neighbour_index`), so both see the same neighbours; the sums run in
another order than BLAS's, so the two agree to rounding (tests/test_learned_model.py).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def nearest_brute(p, k):
    """(n, k) the k nearest other agents of each, nearest first, ties by index (-1 where
    there are fewer): all pairs, for the small frames where a k-d tree costs more."""
    n = p.shape[0]
    out = np.full((n, k), -1, np.int64)
    d2 = np.empty(n)
    for i in range(n):
        for j in range(n):
            dx = p[j, 0] - p[i, 0]
            dy = p[j, 1] - p[i, 1]
            d2[j] = dx * dx + dy * dy
        d2[i] = np.inf
        order = np.argsort(d2, kind="mergesort")
        for s in range(min(k, n - 1)):
            out[i, s] = order[s]
    return out


@njit(cache=True, nogil=True)
def _dense(x, w, b, out, relu):  # noqa: PLR0913
    """out = x @ w + b (ReLU'd if relu), row by row of w: contiguous, so it vectorises."""
    m = w.shape[1]
    for j in range(m):
        out[j] = b[j]
    for i in range(w.shape[0]):
        xi = x[i]
        if xi != 0.0:
            for j in range(m):
                out[j] += xi * w[i, j]
    if relu:
        for j in range(m):
            out[j] = max(out[j], 0.0)


@njit(cache=True, nogil=True)
def learned_velocities(p, v, sizes, types, hist, valid, idx, history, window, radius,  # noqa: PLR0913, PLR0915
                       median_h, n_types, own_mean, own_std, nbr_mean, nbr_std, nbr_w1,
                       nbr_b1, nbr_w2, nbr_b2, head_w1, head_b1, head_w2, head_b2, head_w3,
                       head_b3):
    """(n, 2) px/frame: base + h * forward(features), as `Learned.predict`'s numpy path."""
    n = p.shape[0]
    length = hist.shape[1]
    k = idx.shape[1]
    own_size = own_mean.shape[0]
    nbr_size = nbr_mean.shape[0]
    hidden = nbr_w2.shape[1]
    h = np.empty(n)
    base = np.empty((n, 2))
    for i in range(n):
        h[i] = max(sizes[i, 1], 1e-6)
        # least-squares slope over the last `window` valid positions (history.fitted_velocity)
        start = length - window
        count = 0.0
        t_sum = 0.0
        px = 0.0
        py = 0.0
        for j in range(start, length):
            if valid[i, j]:
                count += 1.0
                t_sum += j - start
                px += hist[i, j, 0]
                py += hist[i, j, 1]
        if count >= 2.0:
            t_mean = t_sum / count
            px /= count
            py /= count
            sxx = 0.0
            sx = 0.0
            sy = 0.0
            for j in range(start, length):
                if valid[i, j]:
                    dt = (j - start) - t_mean
                    sxx += dt * dt
                    sx += dt * (hist[i, j, 0] - px)
                    sy += dt * (hist[i, j, 1] - py)
            base[i, 0] = sx / sxx if sxx > 0 else 0.0
            base[i, 1] = sy / sxx if sxx > 0 else 0.0
        else:
            base[i, 0] = v[i, 0]
            base[i, 1] = v[i, 1]
    out = np.empty((n, 2))
    own = np.empty(own_size + 2 * hidden)
    x = np.empty(nbr_size)
    a1 = np.empty(nbr_w1.shape[1])
    a2 = np.empty(hidden)
    z1 = np.empty(head_w1.shape[1])
    z2 = np.empty(head_w2.shape[1])
    z3 = np.empty(2)
    for i in range(n):
        hi = h[i]
        wi = max(sizes[i, 0], 1e-6)
        # own features, in `features`' order, then normalised
        own[0] = base[i, 0] / hi
        own[1] = base[i, 1] / hi
        own[2] = v[i, 0] / hi
        own[3] = v[i, 1] / hi
        first = length - history
        q = 4
        for j in range(history - 1):
            a, b = first + j, first + j + 1
            ok = valid[i, a] and valid[i, b]
            own[q] = (hist[i, b, 0] - hist[i, a, 0]) / hi if ok else 0.0
            own[q + 1] = (hist[i, b, 1] - hist[i, a, 1]) / hi if ok else 0.0
            q += 2
        for j in range(history - 1):
            a, b = first + j, first + j + 1
            own[q] = 1.0 if (valid[i, a] and valid[i, b]) else 0.0
            q += 1
        own[q] = np.log(hi / median_h)
        own[q + 1] = wi / hi
        q += 2
        t = min(max(types[i], 0), n_types - 1)
        for c in range(n_types):
            own[q + c] = 1.0 if c == t else 0.0
        for c in range(own_size):
            own[c] = (own[c] - own_mean[c]) / own_std[c]
        # neighbours: encoded one at a time, pooled by masked mean and max
        for c in range(hidden):
            own[own_size + c] = 0.0
            own[own_size + hidden + c] = 0.0
        used = 0
        for s in range(k):
            jn = idx[i, s]
            if jn < 0:
                continue
            rx = (p[jn, 0] - p[i, 0]) / hi
            ry = (p[jn, 1] - p[i, 1]) / hi
            dist = np.sqrt(rx * rx + ry * ry)
            if not dist < radius:
                continue
            hj = max(sizes[jn, 1], 1e-6)
            x[0] = rx
            x[1] = ry
            x[2] = (base[jn, 0] - base[i, 0]) / hi
            x[3] = (base[jn, 1] - base[i, 1]) / hi
            x[4] = np.log(hj / hi)
            x[5] = ((p[jn, 1] + hj / 2) - (p[i, 1] + hi / 2)) / hi
            x[6] = dist
            tj = min(max(types[jn], 0), n_types - 1)
            for c in range(n_types):
                x[7 + c] = 1.0 if c == tj else 0.0
            for c in range(nbr_size):
                x[c] = (x[c] - nbr_mean[c]) / nbr_std[c]
            _dense(x, nbr_w1, nbr_b1, a1, True)
            _dense(a1, nbr_w2, nbr_b2, a2, True)
            for c in range(hidden):
                own[own_size + c] += a2[c]
                own[own_size + hidden + c] = max(own[own_size + hidden + c], a2[c])
            used += 1
        if used:
            for c in range(hidden):
                own[own_size + c] /= used
        _dense(own, head_w1, head_b1, z1, True)
        _dense(z1, head_w2, head_b2, z2, True)
        _dense(z2, head_w3, head_b3, z3, False)
        out[i, 0] = base[i, 0] + hi * z3[0]
        out[i, 1] = base[i, 1] + hi * z3[1]
    return out
