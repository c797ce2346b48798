"""A tie-heavy generated benchmark for the scorer tests (not traffic: see datasets/synth).

The generator makes a crowded scene on an integer pixel grid and an imperfect tracker output
for it, which the scorer tests feed TrackEval: integer boxes and exact duplicates make
assignment ties, the hardest case for matching TrackEval exactly.
"""

from __future__ import annotations

import numpy as np

from roadtrack.datasets.boxes import Boxes
from roadtrack.harness.scoring.score import SequenceInput


def synthetic_sequence(
    seed: int, length: int = 40, n_tracks: int = 12, with_classes: bool = False, name: str = "SYN"
) -> SequenceInput:
    """Crowded gt on an integer grid (so IoU ties happen) and a tracker that errs in every way.

    The tracker copies gt boxes with jitter, drops some, swaps and re-uses ids, adds false
    positives and exact duplicates of gt boxes; some frames have no gt or no tracker boxes.
    """
    rng = np.random.default_rng(seed)
    rows = []
    for tid in range(1, n_tracks + 1):
        start = int(rng.integers(1, length))
        stop = int(rng.integers(start, length + 1))
        x, y = rng.integers(0, 120, 2).astype(float)
        w, h = rng.integers(8, 30, 2).astype(float)
        vx, vy = rng.integers(-2, 3, 2)
        for f in range(start, stop + 1):
            rows.append((f, tid, x + vx * (f - start), y + vy * (f - start), w, h))
    gt = np.array(rows, float)
    gt = gt[~np.isin(gt[:, 0], rng.choice(np.arange(1, length + 1), 3))]  # frames without gt
    n = len(gt)
    conf = np.where(rng.random(n) < 0.08, 0.0, 1.0)  # zero-marked gt ("ignore")
    cls = np.where(rng.random(n) < 0.15, rng.choice([2, 3, 7, 8, 12], n), 1) if with_classes else (
        np.full(n, -1))

    keep = rng.random(n) > 0.15
    trk = gt[keep].copy()
    trk[:, 2:4] += rng.choice([0.0, 0.0, 1.0, -1.0, 3.0, 6.0], (len(trk), 2))
    swap = rng.random(len(trk)) < 0.05
    trk[swap, 1] = rng.integers(1, n_tracks + 1, swap.sum()) + 100  # switches to new ids
    fp = gt[rng.choice(n, n // 10)].copy()
    fp[:, 2:4] += rng.integers(-15, 15, (len(fp), 2))
    fp[:, 1] = 500 + np.arange(len(fp))
    dup = gt[rng.choice(n, n // 12)].copy()  # exact copies of gt boxes: ties everywhere
    dup[:, 1] = 800 + np.arange(len(dup))
    trk = np.vstack([trk, fp, dup])
    trk = trk[~np.isin(trk[:, 0], rng.choice(np.arange(1, length + 1), 3))]  # frames without output
    # one tracker id per (frame, id): drop later repeats
    _, first = np.unique(trk[:, 0] * 10_000 + trk[:, 1], return_index=True)
    trk = trk[np.sort(first)]
    order = rng.permutation(len(trk))  # files need not be sorted
    trk = trk[order]

    gt_boxes = Boxes.sorted_by_frame(
        frame=gt[:, 0].astype(np.int64), id=gt[:, 1].astype(np.int64), xywh=gt[:, 2:6],
        conf=conf, cls=cls.astype(np.int64), vis=np.ones(n),
    )
    trk_boxes = Boxes.sorted_by_frame(
        frame=trk[:, 0].astype(np.int64), id=trk[:, 1].astype(np.int64), xywh=trk[:, 2:6],
        conf=np.ones(len(trk)),
    )
    return SequenceInput(name, gt_boxes, trk_boxes, length)
