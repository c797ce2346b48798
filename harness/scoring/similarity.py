"""Box IoU and the per-frame pair layout the scorer works on.

Every (gt box, tracker box) pair that shares a frame gets one slot in a flat array, frame by
frame, row-major within a frame: a frame's slots reshaped to (n_gt, n_tracker) are exactly the
similarity matrix TrackEval builds for it, so the per-frame assignments see identical input.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

try:
    from numba import njit
except ImportError:  # pragma: no cover - numba is a dependency; the fallback is the reference
    njit = None

EPS = np.finfo("float").eps


@dataclass(frozen=True)
class FramePairs:
    """All same-frame pairs of two frame-sorted box sets, as flat index arrays."""

    offsets: np.ndarray  # (frames + 1,) start of each frame's slots
    rows: np.ndarray  # (n_pairs,) index into the first set
    cols: np.ndarray  # (n_pairs,) index into the second set
    n_rows: np.ndarray  # (frames,) boxes of the first set in each frame
    n_cols: np.ndarray  # (frames,) boxes of the second set in each frame

    @cached_property
    def slot_frame(self) -> np.ndarray:
        """0-based frame index of every slot."""
        return np.repeat(np.arange(len(self.n_rows)), np.diff(self.offsets))

    def block(self, values: np.ndarray, frame: int) -> np.ndarray:
        """The (n_rows, n_cols) matrix of `values` (one per slot) for 0-based frame index."""
        a, b = self.offsets[frame], self.offsets[frame + 1]
        return values[a:b].reshape(self.n_rows[frame], self.n_cols[frame])


def frame_pairs(row_offsets: np.ndarray, col_offsets: np.ndarray) -> FramePairs:
    """Enumerate same-frame pairs from two CSR frame offset arrays of equal length (numpy)."""
    n_rows = np.diff(row_offsets)
    n_cols = np.diff(col_offsets)
    counts = n_rows * n_cols
    offsets = np.concatenate([[0], np.cumsum(counts)])
    frame = np.repeat(np.arange(len(counts)), counts)
    local = np.arange(offsets[-1]) - offsets[frame]
    width = n_cols[frame]
    rows = row_offsets[frame] + local // np.maximum(width, 1)
    cols = col_offsets[frame] + local % np.maximum(width, 1)
    return FramePairs(offsets, rows, cols, n_rows, n_cols)


def _corners(boxes: np.ndarray, ltrb: bool) -> tuple[np.ndarray, ...]:
    x0, y0 = boxes[:, 0], boxes[:, 1]
    if ltrb:
        return x0, y0, boxes[:, 2], boxes[:, 3]
    return x0, y0, x0 + boxes[:, 2], y0 + boxes[:, 3]


def box_iou_pairs(a_xywh: np.ndarray, b_xywh: np.ndarray, ltrb: bool = False) -> np.ndarray:
    """IoU of paired boxes a[k], b[k], with TrackEval's exact arithmetic.

    TrackEval (`_BaseDataset._calculate_box_ious`) converts to corners first and computes areas
    from the corners, x1 - x0 with x1 = x0 + w, which is not always w in floating point; so do we,
    operation for operation, so that ties in the assignment break the same way. `ltrb`: the
    boxes are corners as a file gave them (KITTI), used as they are, as TrackEval does.
    """
    ax0, ay0, ax1, ay1 = _corners(a_xywh, ltrb)
    bx0, by0, bx1, by1 = _corners(b_xywh, ltrb)
    inter = np.maximum(np.minimum(ax1, bx1) - np.maximum(ax0, bx0), 0) * np.maximum(
        np.minimum(ay1, by1) - np.maximum(ay0, by0), 0
    )
    area_a = (ax1 - ax0) * (ay1 - ay0)
    area_b = (bx1 - bx0) * (by1 - by0)
    union = area_a + area_b - inter
    inter = np.where((area_a <= EPS) | (area_b <= EPS) | (union <= EPS), 0.0, inter)
    union = np.where(union <= EPS, 1.0, union)
    return inter / union


def _pair_iou_kernel(
    a_xywh: np.ndarray, b_xywh: np.ndarray, a_off: np.ndarray, b_off: np.ndarray,
    offsets: np.ndarray, rows: np.ndarray, cols: np.ndarray, sim: np.ndarray, ltrb: bool,
) -> None:
    """Fill rows, cols and IoU of every same-frame pair, with `box_iou_pairs`' arithmetic.
    `ltrb`: the boxes are corners already (x1, y1 are read, not computed)."""
    eps = 2.220446049250313e-16
    for f in range(a_off.shape[0] - 1):
        k = offsets[f]
        for i in range(a_off[f], a_off[f + 1]):
            ax0 = a_xywh[i, 0]
            ay0 = a_xywh[i, 1]
            ax1 = a_xywh[i, 2] if ltrb else ax0 + a_xywh[i, 2]
            ay1 = a_xywh[i, 3] if ltrb else ay0 + a_xywh[i, 3]
            area_a = (ax1 - ax0) * (ay1 - ay0)
            for j in range(b_off[f], b_off[f + 1]):
                bx0 = b_xywh[j, 0]
                by0 = b_xywh[j, 1]
                bx1 = b_xywh[j, 2] if ltrb else bx0 + b_xywh[j, 2]
                by1 = b_xywh[j, 3] if ltrb else by0 + b_xywh[j, 3]
                iw = min(ax1, bx1) - max(ax0, bx0)
                ih = min(ay1, by1) - max(ay0, by0)
                inter = max(iw, 0.0) * max(ih, 0.0)
                area_b = (bx1 - bx0) * (by1 - by0)
                union = area_a + area_b - inter
                if area_a <= eps or area_b <= eps or union <= eps:
                    inter = 0.0
                if union <= eps:
                    union = 1.0
                rows[k] = i
                cols[k] = j
                sim[k] = inter / union
                k += 1


_pair_iou = njit(cache=True, nogil=True)(_pair_iou_kernel) if njit else None


def pair_ious(
    a_xywh: np.ndarray, b_xywh: np.ndarray, a_off: np.ndarray, b_off: np.ndarray,
    use_numba: bool = True, ltrb: bool = False,
) -> tuple[FramePairs, np.ndarray]:
    """Same-frame pairs of two frame-sorted box sets and their IoU, in one pass.

    The numba kernel avoids the dozen pair-sized temporaries of the numpy version (the scorer's
    hot spot on crowded sequences); both give bit-identical IoU, which the tests check. `ltrb`:
    both sets are corners (`Boxes.ltrb`), not x, y, w, h.
    """
    a_off = np.ascontiguousarray(a_off, dtype=np.int64)
    b_off = np.ascontiguousarray(b_off, dtype=np.int64)
    if not use_numba or _pair_iou is None:
        pairs = frame_pairs(a_off, b_off)
        return pairs, box_iou_pairs(a_xywh[pairs.rows], b_xywh[pairs.cols], ltrb)
    n_rows, n_cols = np.diff(a_off), np.diff(b_off)
    offsets = np.concatenate([[0], np.cumsum(n_rows * n_cols)]).astype(np.int64)
    total = int(offsets[-1])
    rows = np.empty(total, np.int64)
    cols = np.empty(total, np.int64)
    sim = np.empty(total)
    _pair_iou(
        np.ascontiguousarray(a_xywh, dtype=np.float64),
        np.ascontiguousarray(b_xywh, dtype=np.float64),
        a_off, b_off, offsets, rows, cols, sim, bool(ltrb),
    )
    return FramePairs(offsets, rows, cols, n_rows, n_cols), sim
