"""Detection-level statistics of a detection set against ground truth (one sequence).

The measurement half of `harness detect validate`: how good are these detections as tracker
input, before any tracking. Definitions:

- Filtering. gt boxes are kept when their conf column is not 0 (`trunc(conf) != 0`, as the
  scorer does) and their class is in `eval_classes` (None: every class, as TRAF needs). Boxes of
  other classes, distractors included, are simply dropped: a detection on a distractor counts as
  a false positive here (unlike the tracking scorer, which forgives it). Detections are kept
  when their score is > `min_score` (None: all are kept).
- Matching. Per frame, gt and detections are matched one to one by the Hungarian method
  (`scipy.optimize.linear_sum_assignment`) maximising the summed IoU over the pairs with
  IoU >= `min_iou`; pairs below it are never matched. IoU is the scorer's
  (`roadtrack.harness.scoring.similarity`, TrackEval's arithmetic).
- recall = matched gt boxes / gt boxes kept; precision = matched detections / detections kept;
  mean IoU = mean IoU over the matched pairs; FP a frame = unmatched detections / `length`.
- Miss runs. Per gt track (id), a miss run is a maximal run of consecutive frames in which the
  track has a kept gt box and is not matched. A frame where the track has no kept gt box ends a
  run (the track is not there to be missed). Mean, median and p90 (`numpy.percentile`, linear)
  are over all runs of all tracks; the histogram gives the number of runs of each length.
- Recall by visibility: recall of the kept gt boxes whose visibility column lies in
  [0, 0.25), [0.25, 0.5), [0.5, 0.75), [0.75, 1] (values above 1 count in the last bin).

Ratios with an empty denominator are None, so the result is plain JSON.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.rules import EvalRules
from roadtrack.harness.detection.simulate import VISIBILITY_EDGES, visibility_bins
from roadtrack.harness.scoring.evaldata import scored_gt
from roadtrack.harness.scoring.similarity import pair_ious


def _ratio(num: float, den: float) -> float | None:
    return float(num) / float(den) if den else None


def match_frames(
    gt: Boxes, detections: Boxes, length: int, min_iou: float = 0.5
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-frame Hungarian matching: (gt index, detection index, IoU) of every matched pair."""
    for boxes, what in ((gt, "gt"), (detections, "detections")):
        if len(boxes) and (boxes.frame.min() < 1 or boxes.frame.max() > length):
            raise ValueError(f"{what} has frames outside 1..{length}")
    pairs, iou = pair_ious(gt.xywh, detections.xywh, gt.frame_offsets(length),
                           detections.frame_offsets(length))
    eligible = iou >= min_iou
    frames = np.unique(pairs.slot_frame[eligible])
    gt_idx, det_idx, ious = [], [], []
    for f in frames:
        block = pairs.block(iou, f)
        ok = pairs.block(eligible, f)
        rows = np.flatnonzero(ok.any(axis=1))
        cols = np.flatnonzero(ok.any(axis=0))
        sub = np.where(ok[np.ix_(rows, cols)], block[np.ix_(rows, cols)], 0.0)
        r, c = linear_sum_assignment(sub, maximize=True)
        good = ok[rows[r], cols[c]]
        r, c = rows[r[good]], cols[c[good]]
        gt_idx.append(pairs.rows[pairs.offsets[f] + r * pairs.n_cols[f] + c])
        det_idx.append(pairs.cols[pairs.offsets[f] + r * pairs.n_cols[f] + c])
        ious.append(block[r, c])
    if not gt_idx:
        return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0)
    return np.concatenate(gt_idx), np.concatenate(det_idx), np.concatenate(ious)


def miss_runs(track: np.ndarray, frame: np.ndarray, missed: np.ndarray) -> np.ndarray:
    """Lengths of the maximal runs of missed boxes, consecutive in frame, within each track."""
    order = np.lexsort((frame, track))
    t, f, m = track[order], frame[order], missed[order]
    follows = np.zeros(len(t), bool)
    follows[1:] = (t[1:] == t[:-1]) & (f[1:] == f[:-1] + 1) & m[:-1]
    starts = m & ~follows
    run = np.cumsum(starts) - 1
    return np.bincount(run[m], minlength=int(starts.sum())).astype(np.int64)


def detection_statistics(
    gt: Boxes, detections: Boxes, length: int, *, min_iou: float = 0.5,
    eval_classes: tuple[int, ...] | None = (1,), min_score: float | None = None,
) -> dict:
    """Detection-level statistics of `detections` against `gt` (see the module docstring)."""
    gt = gt.select(scored_gt(gt, EvalRules("detection", eval_classes)))
    if min_score is not None:
        detections = detections.select(detections.conf > min_score)
    gt_idx, det_idx, ious = match_frames(gt, detections, length, min_iou)
    matched = np.zeros(len(gt), bool)
    matched[gt_idx] = True
    n_gt, n_det, n_match = len(gt), len(detections), len(gt_idx)

    runs = miss_runs(gt.id, gt.frame, ~matched)
    lengths, counts = np.unique(runs, return_counts=True)

    bins = visibility_bins(gt.vis)
    n_bins = len(VISIBILITY_EDGES) - 1
    gt_by_vis = np.bincount(bins, minlength=n_bins)
    matched_by_vis = np.bincount(bins[matched], minlength=n_bins)

    def run_stat(fn) -> float | None:
        return float(fn(runs)) if len(runs) else None

    return {
        "frames": int(length),
        "num_gt": n_gt,
        "num_detections": n_det,
        "num_matches": n_match,
        "num_false_positives": n_det - n_match,
        "num_misses": n_gt - n_match,
        "num_tracks": int(len(np.unique(gt.id))),
        "recall": _ratio(n_match, n_gt),
        "precision": _ratio(n_match, n_det),
        "mean_iou": float(ious.mean()) if n_match else None,
        "fp_per_frame": _ratio(n_det - n_match, length),
        "num_miss_runs": int(len(runs)),
        "mean_miss_run": run_stat(np.mean),
        "median_miss_run": run_stat(np.median),
        "p90_miss_run": run_stat(lambda r: np.percentile(r, 90)),
        "miss_run_histogram": [[int(k), int(n)] for k, n in zip(lengths, counts, strict=True)],
        "visibility_edges": list(VISIBILITY_EDGES),
        "gt_by_visibility": [int(n) for n in gt_by_vis],
        "matched_by_visibility": [int(n) for n in matched_by_vis],
        "recall_by_visibility": [
            _ratio(m, n) for m, n in zip(matched_by_vis, gt_by_vis, strict=True)
        ],
    }
