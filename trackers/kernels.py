"""Numba kernels for the tracker's per-frame hot spots, each beside its numpy reference.

The numpy versions (`kalman.predict`, `kalman.update`, `tracker.gated_cost_numpy`) are the
definitions; these kernels do the same arithmetic in one pass without temporaries, and the
tests check they agree to 1e-12. All are called with every argument passed (no globals, no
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
