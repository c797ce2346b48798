"""One batched Kalman filter for all tracks: DeepSORT's 8-D constant-velocity filter.

State per track: (cx, cy, a, h, vcx, vcy, va, vh), with a = w / h, in pixels and pixels per
frame. Noise scales with the box height, as in DeepSORT (Wojke et al. 2017). Arrays hold every
track at once: mean (n, 8), covariance (n, 8, 8); no per-track Python objects.

The one change DeepSORT does not have: `predict` accepts the motion model's velocity for the
centre. The centre moves with it and the filter's centre velocity becomes it; everything else
(the covariance growth, the update) is the standard filter, so swapping the motion model
changes nothing but the predicted velocity (the ablation of the paper's Table IV). With the
filter's own velocity (`constvel`) this *is* DeepSORT's filter, which a test checks against
filterpy to 1e-9.
"""

from __future__ import annotations

import numpy as np

STD_WEIGHT_POSITION = 1.0 / 20
STD_WEIGHT_VELOCITY = 1.0 / 160
NDIM = 4


def motion_matrix(dt: float = 1.0) -> np.ndarray:
    f = np.eye(2 * NDIM)
    f[np.arange(NDIM), NDIM + np.arange(NDIM)] = dt
    return f


UPDATE_MATRIX = np.eye(NDIM, 2 * NDIM)


def xywh_to_xyah(xywh: np.ndarray) -> np.ndarray:
    out = np.empty_like(xywh, dtype=np.float64)
    out[:, 0] = xywh[:, 0] + xywh[:, 2] / 2
    out[:, 1] = xywh[:, 1] + xywh[:, 3] / 2
    out[:, 2] = xywh[:, 2] / xywh[:, 3]
    out[:, 3] = xywh[:, 3]
    return out


def xyah_to_xywh(xyah: np.ndarray) -> np.ndarray:
    out = np.empty((len(xyah), 4))
    w = xyah[:, 2] * xyah[:, 3]
    out[:, 0] = xyah[:, 0] - w / 2
    out[:, 1] = xyah[:, 1] - xyah[:, 3] / 2
    out[:, 2] = w
    out[:, 3] = xyah[:, 3]
    return out


def _diag(std: np.ndarray) -> np.ndarray:
    """(n, k) standard deviations -> (n, k, k) diagonal covariances."""
    n, k = std.shape
    out = np.zeros((n, k, k))
    out[:, np.arange(k), np.arange(k)] = std * std
    return out


def initiate(measurements: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """New tracks from (m, 4) xyah measurements: zero velocity, DeepSORT's initial spread."""
    m = len(measurements)
    mean = np.zeros((m, 2 * NDIM))
    mean[:, :NDIM] = measurements
    h = measurements[:, 3]
    p, v = STD_WEIGHT_POSITION * h, STD_WEIGHT_VELOCITY * h
    std = np.column_stack([2 * p, 2 * p, np.full(m, 1e-2), 2 * p,
                           10 * v, 10 * v, np.full(m, 1e-5), 10 * v])
    return mean, _diag(std)


def process_noise(mean: np.ndarray) -> np.ndarray:
    h = mean[:, 3]
    p, v = STD_WEIGHT_POSITION * h, STD_WEIGHT_VELOCITY * h
    n = len(mean)
    return _diag(np.column_stack([p, p, np.full(n, 1e-2), p, v, v, np.full(n, 1e-5), v]))


def predict(
    mean: np.ndarray, cov: np.ndarray, velocity: np.ndarray | None = None, dt: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """Propagate all tracks by dt; `velocity` (n, 2), if given, drives the centre."""
    f = motion_matrix(dt)
    q = process_noise(mean)  # from the height before the step, as DeepSORT
    new_mean = mean @ f.T
    if velocity is not None:
        new_mean[:, 0:2] = mean[:, 0:2] + dt * velocity
        new_mean[:, 4:6] = velocity
    new_cov = f @ cov @ f.T + q
    return new_mean, new_cov


def project(mean: np.ndarray, cov: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Measurement-space mean (n, 4) and innovation covariance (n, 4, 4)."""
    h = mean[:, 3]
    p = STD_WEIGHT_POSITION * h
    r = _diag(np.column_stack([p, p, np.full(len(mean), 1e-1), p]))
    return mean[:, :NDIM], cov[:, :NDIM, :NDIM] + r


def update(
    mean: np.ndarray, cov: np.ndarray, measurements: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Correct tracks with their matched (n, 4) xyah measurements."""
    projected_mean, s = project(mean, cov)
    pht = cov[:, :, :NDIM]  # P H^T, (n, 8, 4)
    # K = P H^T S^-1, from S K^T = (P H^T)^T (S is symmetric positive definite)
    gain = np.linalg.solve(s, np.transpose(pht, (0, 2, 1))).transpose(0, 2, 1)
    innovation = measurements - projected_mean
    new_mean = mean + np.einsum("nij,nj->ni", gain, innovation)
    new_cov = cov - gain @ s @ np.transpose(gain, (0, 2, 1))
    return new_mean, new_cov
