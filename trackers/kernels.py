"""Numba kernels for the tracker's per-frame hot spots, each beside its numpy reference.

The numpy versions (`kalman.predict`, `kalman.update`, `tracker.gated_cost_numpy`,
`association.gated_pairs_numpy`, `association.pair_cosine` without numba) are the
definitions; these kernels do the same arithmetic in one pass without temporaries, and the
tests check they agree to 1e-12 (the sparse gating kernel: the same pairs as the dense kernel,
bit for bit). All are called with every argument passed (no globals, no
defaults) so that `cache=True` compiles them once per machine.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def kalman_predict(mean, cov, velocity, use_velocity, dt, std_pos, std_vel):  # noqa: PLR0913
    """In place: mean <- F mean (centre driven by `velocity` if use_velocity), cov <- F P F' + Q."""
    n = mean.shape[0]
    for i in range(n):
        h = mean[i, 3]
        for r in range(4):
            if use_velocity and r < 2:
                mean[i, r] = mean[i, r] + dt * velocity[i, r]
                mean[i, r + 4] = velocity[i, r]
            else:
                mean[i, r] = mean[i, r] + dt * mean[i, r + 4]
        for r in range(4):
            for c in range(8):
                cov[i, r, c] = cov[i, r, c] + dt * cov[i, r + 4, c]
        for r in range(8):
            for c in range(4):
                cov[i, r, c] = cov[i, r, c] + dt * cov[i, r, c + 4]
        p = std_pos * h
        v = std_vel * h
        cov[i, 0, 0] += p * p
        cov[i, 1, 1] += p * p
        cov[i, 2, 2] += 1e-4
        cov[i, 3, 3] += p * p
        cov[i, 4, 4] += v * v
        cov[i, 5, 5] += v * v
        cov[i, 6, 6] += 1e-10
        cov[i, 7, 7] += v * v


@njit(cache=True, nogil=True)
def kalman_update(mean, cov, rows, measurements, std_pos):
    """In place for tracks `rows`: the Kalman correction with `measurements` (k, 4) xyah."""
    s = np.empty((4, 4))
    low = np.empty((4, 4))
    gain_t = np.empty((4, 8))
    for k in range(rows.shape[0]):
        i = rows[k]
        p = std_pos * mean[i, 3]
        for r in range(4):
            for c in range(4):
                s[r, c] = cov[i, r, c]
        s[0, 0] += p * p
        s[1, 1] += p * p
        s[2, 2] += 1e-2
        s[3, 3] += p * p
        # Cholesky S = L L'
        for r in range(4):
            for c in range(r + 1):
                acc = s[r, c]
                for j in range(c):
                    acc -= low[r, j] * low[c, j]
                if r == c:
                    low[r, r] = np.sqrt(acc)
                else:
                    low[r, c] = acc / low[c, c]
        # S K' = (P H')' = P[:, :4]'  ->  K' (4, 8)
        for col in range(8):
            for r in range(4):  # forward: L y = b
                acc = cov[i, col, r]
                for j in range(r):
                    acc -= low[r, j] * gain_t[j, col]
                gain_t[r, col] = acc / low[r, r]
            for r in range(3, -1, -1):  # backward: L' x = y
                acc = gain_t[r, col]
                for j in range(r + 1, 4):
                    acc -= low[j, r] * gain_t[j, col]
                gain_t[r, col] = acc / low[r, r]
        innovation = np.empty(4)
        for r in range(4):
            innovation[r] = measurements[k, r] - mean[i, r]
        for r in range(8):
            acc = 0.0
            for j in range(4):
                acc += gain_t[j, r] * innovation[j]
            mean[i, r] += acc
        # P <- P - K S K' = P - K (P H')'
        pht = np.empty((8, 4))
        for r in range(8):
            for j in range(4):
                pht[r, j] = cov[i, r, j]
        for r in range(8):
            for c in range(8):
                acc = 0.0
                for j in range(4):
                    acc += gain_t[j, r] * pht[c, j]
                cov[i, r, c] -= acc


@njit(cache=True, nogil=True)
def gated_iou_cost(predicted, boxes, centres_x, centres_y, heights, gate, infeasible, out):
    """out[i, j] = 1 - IoU(predicted i, box j), or `infeasible` outside the gating circle."""
    for i in range(predicted.shape[0]):
        ax1 = predicted[i, 0]
        ay1 = predicted[i, 1]
        ax2 = ax1 + predicted[i, 2]
        ay2 = ay1 + predicted[i, 3]
        area_a = predicted[i, 2] * predicted[i, 3]
        radius = gate * heights[i]
        for j in range(boxes.shape[0]):
            dx = centres_x[i] - (boxes[j, 0] + boxes[j, 2] / 2)
            dy = centres_y[i] - (boxes[j, 1] + boxes[j, 3] / 2)
            if dx * dx + dy * dy > radius * radius:
                out[i, j] = infeasible
                continue
            iw = min(ax2, boxes[j, 0] + boxes[j, 2]) - max(ax1, boxes[j, 0])
            ih = min(ay2, boxes[j, 1] + boxes[j, 3]) - max(ay1, boxes[j, 1])
            inter = max(iw, 0.0) * max(ih, 0.0)
            union = area_a + boxes[j, 2] * boxes[j, 3] - inter
            out[i, j] = 1.0 - inter / max(union, 1e-12)


# -- sparse gating ------------------------------------------------------------------------------
# A uniform grid over the detection centres, in numba: no k-d tree is callable from numba, and
# the grid gives every track its candidates in one compiled pass (no Python list per track, as
# cKDTree.query_ball_point returns), with the IoU of each candidate computed on the spot. The
# numpy reference (`association.gated_pairs_numpy`) uses scipy's cKDTree instead.

_GRID_CELLS_PER_BOX = 4  # the grid has at most this many cells per detection (memory O(m))


@njit(cache=True, nogil=True)
def _grid_cell_size(heights, gate, dcx, dcy, finite, m_finite):
    """Cell side: the median gating radius, grown until the grid has <= 4 m + 16 cells.
    Returns (cell, x0, y0, nx, ny); cell = 0 when no grid can be formed (scan everything)."""
    x0, x1, y0, y1 = np.inf, -np.inf, np.inf, -np.inf
    for j in range(dcx.shape[0]):
        if finite[j]:
            x0, x1 = min(x0, dcx[j]), max(x1, dcx[j])
            y0, y1 = min(y0, dcy[j]), max(y1, dcy[j])
    radii = np.empty(heights.shape[0])
    k = 0
    for i in range(heights.shape[0]):
        r = abs(gate * heights[i])
        if np.isfinite(r) and r > 0:
            radii[k] = r
            k += 1
    if m_finite == 0 or k == 0:
        return 0.0, 0.0, 0.0, 0, 0
    cell = np.median(radii[:k])
    limit = float(_GRID_CELLS_PER_BOX * m_finite + 16)
    while True:
        fx = (x1 - x0) / cell + 1.0
        fy = (y1 - y0) / cell + 1.0
        if np.isfinite(fx) and np.isfinite(fy) and fx * fy <= limit:
            break
        cell *= 2.0
        if not np.isfinite(cell):
            return 0.0, 0.0, 0.0, 0, 0
    return cell, x0, y0, int(fx), int(fy)


@njit(cache=True, nogil=True)
def _pair_iou_cost(predicted, boxes, i, j):
    """1 - IoU of predicted box i and box j: the arithmetic of `gated_iou_cost`."""
    ax1 = predicted[i, 0]
    ay1 = predicted[i, 1]
    ax2 = ax1 + predicted[i, 2]
    ay2 = ay1 + predicted[i, 3]
    area_a = predicted[i, 2] * predicted[i, 3]
    iw = min(ax2, boxes[j, 0] + boxes[j, 2]) - max(ax1, boxes[j, 0])
    ih = min(ay2, boxes[j, 1] + boxes[j, 3]) - max(ay1, boxes[j, 1])
    inter = max(iw, 0.0) * max(ih, 0.0)
    union = area_a + boxes[j, 2] * boxes[j, 3] - inter
    return 1.0 - inter / max(union, 1e-12)


@njit(cache=True, nogil=True)
def _grown(cols, size):
    out = np.empty(max(2 * cols.shape[0], size), np.int64)
    out[:cols.shape[0]] = cols
    return out


@njit(cache=True, nogil=True)
def gated_iou_pairs(predicted, boxes, centres_x, centres_y, heights, gate):  # noqa: PLR0912
    """The feasible entries of `gated_iou_cost`, track by track: (rows, cols, cost), sorted.

    Pair (i, j) is feasible exactly when `gated_iou_cost` leaves it below `infeasible` (the
    same test on the same numbers); cols are ascending within a track; cost is 1 - IoU with
    the same arithmetic. Tracks and detections whose centre or radius is not finite are tested
    against everything, as the dense kernel does.
    """
    n = predicted.shape[0]
    m = boxes.shape[0]
    dcx = np.empty(m)
    dcy = np.empty(m)
    finite = np.empty(m, np.bool_)
    m_finite = 0
    for j in range(m):
        dcx[j] = boxes[j, 0] + boxes[j, 2] / 2
        dcy[j] = boxes[j, 1] + boxes[j, 3] / 2
        finite[j] = np.isfinite(dcx[j]) and np.isfinite(dcy[j])
        if finite[j]:
            m_finite += 1
    odd = np.flatnonzero(~finite)
    cell, x0, y0, nx, ny = _grid_cell_size(heights, gate, dcx, dcy, finite, m_finite)
    # counting sort of the detections by cell (stable: ascending j within a cell)
    start = np.zeros(nx * ny + 1, np.int64)
    cell_of = np.full(m, -1, np.int64)
    if cell > 0:
        for j in range(m):
            if finite[j]:
                cx = min(int((dcx[j] - x0) / cell), nx - 1)
                cy = min(int((dcy[j] - y0) / cell), ny - 1)
                cell_of[j] = cy * nx + cx
                start[cell_of[j] + 1] += 1
        for c in range(nx * ny):
            start[c + 1] += start[c]
    fill = start[:-1].copy()
    members = np.empty(m_finite, np.int64)
    for j in range(m):
        if cell_of[j] >= 0:
            members[fill[cell_of[j]]] = j
            fill[cell_of[j]] += 1

    indptr = np.zeros(n + 1, np.int64)
    cols = np.empty(max(16, 4 * n), np.int64)
    k = 0
    for i in range(n):
        radius = gate * heights[i]
        r2 = radius * radius
        px, py = centres_x[i], centres_y[i]
        if k + m > cols.shape[0]:
            cols = _grown(cols, k + m)
        begin = k
        if cell > 0 and np.isfinite(px) and np.isfinite(py) and np.isfinite(r2):
            # a hair wider than the exact test below, which decides
            reach = abs(radius) * (1 + 1e-9) + 1e-9 * (abs(px) + abs(py))
            # cells as the detections' cells are computed, clamped the same way
            ix_lo = int(min(max((px - reach - x0) / cell, 0.0), nx - 1.0))
            ix_hi = int(min(max((px + reach - x0) / cell, 0.0), nx - 1.0))
            iy_lo = int(min(max((py - reach - y0) / cell, 0.0), ny - 1.0))
            iy_hi = int(min(max((py + reach - y0) / cell, 0.0), ny - 1.0))
            for cy in range(iy_lo, iy_hi + 1):
                for c in range(cy * nx + ix_lo, cy * nx + ix_hi + 1):
                    for q in range(start[c], start[c + 1]):
                        j = members[q]
                        dx = px - dcx[j]
                        dy = py - dcy[j]
                        if not dx * dx + dy * dy > r2:
                            cols[k] = j
                            k += 1
            scan = odd
        else:
            scan = np.arange(m)
        for j in scan:
            dx = px - dcx[j]
            dy = py - dcy[j]
            if not dx * dx + dy * dy > r2:
                cols[k] = j
                k += 1
        for a in range(begin + 1, k):  # insertion sort by j: a few candidates per track
            x = cols[a]
            b = a - 1
            while b >= begin and cols[b] > x:
                cols[b + 1] = cols[b]
                b -= 1
            cols[b + 1] = x
        indptr[i + 1] = k
    cols = cols[:k].copy()
    rows = np.empty(k, np.int64)
    cost = np.empty(k)
    for i in range(n):
        for q in range(indptr[i], indptr[i + 1]):
            rows[q] = i
            cost[q] = _pair_iou_cost(predicted, boxes, i, cols[q])
    return rows, cols, cost


@njit(cache=True, nogil=True)
def pair_dots(a, b, rows, cols, out):
    """out[q] = a[rows[q]] . b[cols[q]], summed in index order (the same value for a pair
    whichever other pairs are asked for: dense and sparse paths agree bit for bit)."""
    for q in range(rows.shape[0]):
        acc = 0.0
        for d in range(a.shape[1]):
            acc += a[rows[q], d] * b[cols[q], d]
        out[q] = acc
