"""Each track's recent positions, kept by track id in a motion model's carry.

Models that look at the past (`constvel-fit`, `learned`) hand this back as their carry: it
goes in with the frame's tracks and comes back with their positions appended, oldest first,
the last `length` frames at most. A track absent from a frame is dropped (it starts afresh if
it comes back): what the tracker hands over is every live track, each frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit


@dataclass(frozen=True)
class TrackHistory:
    """ids (m,) ascending; positions (m, length, 2) px, the newest last; valid (m, length)."""

    ids: np.ndarray
    positions: np.ndarray
    valid: np.ndarray

    @staticmethod
    def empty(length: int) -> TrackHistory:
        return TrackHistory(np.zeros(0, np.int64), np.zeros((0, length, 2)),
                            np.zeros((0, length), bool))

    @property
    def length(self) -> int:
        return self.positions.shape[1]

    def of(self, ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(positions (n, length, 2), valid (n, length)) of the given tracks, in their order;
        tracks not in the history have no valid entry."""
        ids = np.asarray(ids, np.int64)
        at = np.searchsorted(self.ids, ids)
        at = np.minimum(at, max(len(self.ids) - 1, 0))
        known = (len(self.ids) > 0) & (self.ids[at] == ids) if len(self.ids) else \
            np.zeros(len(ids), bool)
        positions = np.zeros((len(ids), self.length, 2))
        valid = np.zeros((len(ids), self.length), bool)
        positions[known] = self.positions[at[known]]
        valid[known] = self.valid[at[known]]
        return positions, valid

    def appended(self, ids: np.ndarray, positions: np.ndarray) -> TrackHistory:
        """The history of exactly these tracks, with `positions` (n, 2) as the newest entry."""
        return self.extended(ids, positions)[0]

    def extended(self, ids: np.ndarray, positions: np.ndarray, use_numba: bool = True
                 ) -> tuple[TrackHistory, np.ndarray, np.ndarray]:
        """`appended`, and the new history's positions and valid flags in the order of `ids`
        (what `of(ids)` of it would give, without looking them up again). `use_numba`: one
        kernel pass (the numpy below is its definition; at tracking frame rates the numpy
        calls' overhead was a third of the `learned` model's frame)."""
        ids = np.asarray(ids, np.int64)
        if use_numba:
            new_ids, new_pos, new_valid, past, valid = _extend_kernel(
                self.ids, self.positions, self.valid, ids,
                np.ascontiguousarray(positions, np.float64).reshape(len(ids), 2))
            return TrackHistory(new_ids, new_pos, new_valid), past, valid
        past, valid = self.of(ids)
        past = np.concatenate([past[:, 1:], np.asarray(positions, np.float64)[:, None]], axis=1)
        valid = np.concatenate([valid[:, 1:], np.ones((len(ids), 1), bool)], axis=1)
        order = np.argsort(ids, kind="stable")
        return TrackHistory(ids[order], past[order], valid[order]), past, valid


def history_of(carry: TrackHistory | None, length: int) -> TrackHistory:
    """The carry, or an empty history of that length (a carry of another length is an error:
    a model's parameters changed under a tracker that kept its carry)."""
    if carry is None:
        return TrackHistory.empty(length)
    if not isinstance(carry, TrackHistory) or carry.length != length:
        raise ValueError(f"carry: expected a TrackHistory of length {length}, got {carry!r}")
    return carry


def fitted_velocity(positions: np.ndarray, valid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares slope (px/frame) of each track's valid positions against frame number,
    and how many points it rests on. Why least squares: the two-step difference carries the
    full noise of two boxes; the slope over n frames has its variance divided by about n^3/12.
    Tracks with fewer than 2 valid points get 0 (and count < 2)."""
    n, length = valid.shape
    t = np.broadcast_to(np.arange(length, dtype=np.float64), (n, length))
    w = valid.astype(np.float64)
    count = w.sum(axis=1)
    safe = np.maximum(count, 1.0)
    t_mean = (w * t).sum(axis=1) / safe
    p_mean = (w[..., None] * positions).sum(axis=1) / safe[:, None]
    dt = (t - t_mean[:, None]) * w
    sxx = (dt * dt).sum(axis=1)
    sxy = (dt[..., None] * (positions - p_mean[:, None, :])).sum(axis=1)
    slope = np.where((sxx > 0)[:, None], sxy / np.where(sxx > 0, sxx, 1.0)[:, None], 0.0)
    return slope, count


@njit(cache=True, nogil=True)
def _extend_kernel(old_ids, old_pos, old_valid, ids, positions):  # noqa: PLR0913
    """`TrackHistory.extended`'s numpy path in one pass: look each id up in the sorted old
    ids, shift its row by one frame, append the new position; then the rows sorted by id."""
    n = ids.shape[0]
    m = old_ids.shape[0]
    length = old_pos.shape[1]
    past = np.zeros((n, length, 2))
    valid = np.zeros((n, length), np.bool_)
    for i in range(n):
        at = np.searchsorted(old_ids, ids[i])
        if at < m and old_ids[at] == ids[i]:
            for j in range(length - 1):
                past[i, j, 0] = old_pos[at, j + 1, 0]
                past[i, j, 1] = old_pos[at, j + 1, 1]
                valid[i, j] = old_valid[at, j + 1]
        past[i, length - 1, 0] = positions[i, 0]
        past[i, length - 1, 1] = positions[i, 1]
        valid[i, length - 1] = True
    order = np.argsort(ids, kind="mergesort")
    return ids[order], past[order], valid[order], past, valid
