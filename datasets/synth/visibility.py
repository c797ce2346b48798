"""Per-box visibility: the fraction of an agent's full image box that is seen.

MOT16's convention: what hides a box is both other objects in front of it and the image
border. Front view: boxes are painted far to near into a per-pixel label buffer (integer
pixel edges), so a box's visible pixels are those still carrying its label; the union of
its occluders is counted exactly, not approximated. Divided by the area of the whole,
unclipped box. Top view: agents never overlap seen from above, only the border cuts boxes.
"""

from __future__ import annotations

import numpy as np


def clip_boxes(xywh: np.ndarray, width: int, height: int) -> np.ndarray:
    """Boxes cut to the image (NaN rows stay NaN)."""
    x0 = np.clip(xywh[:, 0], 0, width)
    y0 = np.clip(xywh[:, 1], 0, height)
    x1 = np.clip(xywh[:, 0] + xywh[:, 2], 0, width)
    y1 = np.clip(xywh[:, 1] + xywh[:, 3], 0, height)
    return np.column_stack([x0, y0, x1 - x0, y1 - y0])


def truncation(xywh: np.ndarray, width: int, height: int) -> np.ndarray:
    """Fraction of each box's area inside the image."""
    clipped = clip_boxes(xywh, width, height)
    area = np.maximum(xywh[:, 2] * xywh[:, 3], 1e-12)
    return clipped[:, 2] * clipped[:, 3] / area


def pixel_edges(xywh: np.ndarray) -> np.ndarray:
    """Integer (x0, y0, x1, y1) of each box, at least one pixel each way."""
    x0 = np.floor(xywh[:, 0] + 0.5)
    y0 = np.floor(xywh[:, 1] + 0.5)
    x1 = np.maximum(np.floor(xywh[:, 0] + xywh[:, 2] + 0.5), x0 + 1)
    y1 = np.maximum(np.floor(xywh[:, 1] + xywh[:, 3] + 0.5), y0 + 1)
    return np.column_stack([x0, y0, x1, y1]).astype(np.int64)


def paint_order(depth: np.ndarray) -> np.ndarray:
    """Far to near (stable, so equal depths keep their order)."""
    return np.argsort(-depth, kind="stable")


def frame_visibility(xywh: np.ndarray, depth: np.ndarray, width: int, height: int,
                     buffer: np.ndarray | None = None) -> np.ndarray:
    """Visible fraction of each box of one frame, nearer boxes (smaller depth) in front."""
    n = len(xywh)
    if n == 0:
        return np.zeros(0)
    dtype = np.uint16 if n < np.iinfo(np.uint16).max else np.int32
    if buffer is None or buffer.shape != (height, width) or buffer.dtype != dtype:
        buffer = np.zeros((height, width), dtype)
    buffer.fill(0)
    edges = pixel_edges(xywh)
    full = (edges[:, 2] - edges[:, 0]) * (edges[:, 3] - edges[:, 1])
    clipped = edges.copy()
    clipped[:, [0, 2]] = np.clip(clipped[:, [0, 2]], 0, width)
    clipped[:, [1, 3]] = np.clip(clipped[:, [1, 3]], 0, height)
    # Only boxes that reach the image are painted; one slice assignment each, far to near.
    for k in paint_order(depth):
        x0, y0, x1, y1 = clipped[k]
        if x1 > x0 and y1 > y0:
            buffer[y0:y1, x0:x1] = k + 1
    labels = buffer.ravel()
    visible = np.bincount(labels[labels != 0], minlength=n + 1)[1:]  # far faster than all
    return visible / full


def visibility(frames: np.ndarray, xywh: np.ndarray, depth: np.ndarray, width: int,
               height: int, occlusion: bool) -> np.ndarray:
    """Visibility of every box of a sequence (rows sorted by frame)."""
    if not occlusion:
        return truncation(xywh, width, height)
    out = np.zeros(len(frames))
    buffer = np.zeros((height, width), np.uint16)
    bounds = np.flatnonzero(np.r_[True, frames[1:] != frames[:-1], True])
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        out[a:b] = frame_visibility(xywh[a:b], depth[a:b], width, height, buffer)
    return out
