"""Detections simulated from ground truth, for datasets that ship none (TRAF has no detections
and no images). A simple seeded rule, interim until the detection stage's `gt-noise` source:

- each gt box is missed with probability `miss_rate` (twice that for boxes under 20 px high);
- kept boxes get Gaussian jitter of `jitter` x their width/height on every coordinate;
- `fp_rate` x (number of gt boxes) false positives: copies of random gt boxes shifted by one
  to two box sizes, scores drawn low;
- scores: true detections 0.5-1, false ones 0.1-0.6.
Seeded by (seed, sequence name): the same inputs give the same detections, bit for bit.
"""

from __future__ import annotations

import zlib

import numpy as np

from roadtrack.datasets.boxes import Boxes

DEFAULTS = {"miss_rate": 0.1, "jitter": 0.05, "fp_rate": 0.02}


def detections_from_gt(gt: Boxes, name: str, seed: int = 0, miss_rate: float = 0.1,
                       jitter: float = 0.05, fp_rate: float = 0.02) -> Boxes:
    rng = np.random.default_rng([seed, zlib.crc32(name.encode())])
    gt = gt.select(np.trunc(gt.conf) != 0)
    n = len(gt)
    small = gt.xywh[:, 3] < 20
    kept = rng.random(n) >= np.where(small, 2 * miss_rate, miss_rate)
    xywh = gt.xywh[kept].copy()
    size = np.column_stack([xywh[:, 2], xywh[:, 3], xywh[:, 2], xywh[:, 3]])
    xywh += rng.normal(0.0, jitter, xywh.shape) * size
    xywh[:, 2:] = np.maximum(xywh[:, 2:], 1.0)
    scores = rng.uniform(0.5, 1.0, len(xywh))
    n_fp = int(round(fp_rate * n))
    src = gt.xywh[rng.integers(0, max(n, 1), n_fp)] if n else np.zeros((0, 4))
    shift = rng.uniform(1.0, 2.0, (n_fp, 2)) * rng.choice([-1.0, 1.0], (n_fp, 2)) * src[:, 2:4]
    fp = src.copy()
    fp[:, :2] += shift
    frames = np.concatenate([gt.frame[kept], gt.frame[rng.integers(0, max(n, 1), n_fp)]]
                            if n else [np.zeros(0, np.int64)])
    return Boxes.sorted_by_frame(
        frame=frames.astype(np.int64), id=np.full(len(frames), -1, np.int64),
        xywh=np.vstack([xywh, fp]), conf=np.concatenate([scores, rng.uniform(0.1, 0.6, n_fp)]),
        cls=np.concatenate([gt.cls[kept], np.full(n_fp, -1, np.int64)]),
    )
