"""k-nearest-neighbour lists through scipy's cKDTree: near-linear neighbour queries.

Every interaction (car following, lateral clearance, social forces) looks at a fixed number
of nearest agents within a radius, so one step costs O(n log n), never O(n^2).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


class Index:
    """A KD-tree over 2-D points, built once per step and queried several times."""

    def __init__(self, points: np.ndarray) -> None:
        self.n = len(points)
        self.tree = cKDTree(points) if self.n else None

    def pairs(self, radius: float) -> np.ndarray:
        """(m, 2) every pair of points closer than `radius`, i < j, in a stable order."""
        if self.tree is None:
            return np.zeros((0, 2), np.int64)
        pairs = np.asarray(self.tree.query_pairs(radius, output_type="ndarray"), np.int64)
        pairs = pairs.reshape(-1, 2)
        return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]

    def query(self, queries: np.ndarray, k: int, radius: float) -> np.ndarray:
        """(len(queries), k) rows of the nearest points within `radius`; -1 where none."""
        if self.tree is None or len(queries) == 0:
            return np.full((len(queries), k), -1, np.int64)
        k_eff = min(k, self.n)
        _, idx = self.tree.query(queries, k=k_eff, distance_upper_bound=radius)
        idx = np.asarray(idx, np.int64).reshape(len(queries), k_eff)
        idx[idx >= self.n] = -1
        if k_eff < k:
            idx = np.hstack([idx, np.full((len(queries), k - k_eff), -1, np.int64)])
        return idx


def gather(values: np.ndarray, idx: np.ndarray, fill: float = 0.0) -> np.ndarray:
    """values[idx] with `fill` where idx is -1."""
    values = np.asarray(values)
    if len(values) == 0:
        return np.full(idx.shape, fill)
    return np.where(idx >= 0, values[np.maximum(idx, 0)], fill)
