"""One sequence's gt and tracker boxes, preprocessed for the metrics exactly as TrackEval does.

`prepare(...)` applies the benchmark's rules (shared/docs/conventions.md, "Preprocessing"):
1. MOT16/17/20: per frame, a Hungarian match at IoU >= 0.5 of tracker boxes against *all* gt
   boxes; tracker boxes matched to distractor gt are removed.
2. gt boxes marked 0 in the conf column (TrackEval truncates it to int) are removed, and where
   the benchmark has classes, every gt box not of an evaluated class.
3. ids are relabelled 0..n-1 in sorted order, as TrackEval does, so assignments see the same
   matrices in the same order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.rules import EvalRules
from roadtrack.harness.scoring.similarity import EPS, FramePairs, pair_ious

MATCH_IOU = 0.5


@dataclass(frozen=True)
class SeqEval:
    """What every metric reads: contiguous ids per frame and the IoU of every same-frame pair."""

    name: str
    length: int
    gt_id: np.ndarray  # (n_gt,) 0..num_gt_ids-1, frame-sorted
    gt_offsets: np.ndarray  # (length + 1,) CSR over 0-based frame index
    tracker_id: np.ndarray
    tracker_offsets: np.ndarray
    pairs: FramePairs
    sim: np.ndarray  # (n_pairs,) IoU, slot order of `pairs`
    num_gt_ids: int
    num_tracker_ids: int

    @property
    def num_gt_dets(self) -> int:
        return len(self.gt_id)

    @property
    def num_tracker_dets(self) -> int:
        return len(self.tracker_id)

    def frame_of_gt(self) -> np.ndarray:
        return np.repeat(np.arange(self.length), self.pairs.n_rows)


def frame_offsets(frames: np.ndarray, length: int) -> np.ndarray:
    """CSR offsets (length + 1,) over 0-based frame index for 1-based, sorted `frames`."""
    return np.searchsorted(frames, np.arange(1, length + 2), side="left")


def frame_offsets_of(frames: np.ndarray, length: int) -> np.ndarray:
    """CSR offsets over 0-based frame index for sorted 0-based `frames` (match lists)."""
    return np.searchsorted(frames, np.arange(length + 1), side="left")


def conflict_frames(
    pairs: FramePairs, candidate: np.ndarray, n_rows: int, n_cols: int
) -> np.ndarray:
    """Frames where some box has two or more candidate partners.

    Elsewhere the candidates are disjoint pairs, all with positive score, so every optimal
    assignment takes exactly them: the Hungarian is needed only in the frames flagged here.
    """
    frames = len(pairs.n_rows)
    row_deg = np.bincount(pairs.rows[candidate], minlength=n_rows)
    col_deg = np.bincount(pairs.cols[candidate], minlength=n_cols)
    flagged = np.zeros(frames, bool)
    flagged[np.repeat(np.arange(frames), pairs.n_rows)[row_deg > 1]] = True
    flagged[np.repeat(np.arange(frames), pairs.n_cols)[col_deg > 1]] = True
    return flagged


def preprocessing_matches(
    pairs: FramePairs, sim: np.ndarray, g_off: np.ndarray, t_off: np.ndarray,
    frames: np.ndarray | None = None,
) -> np.ndarray:
    """The gt box matched to each tracker box (index into gt), -1 where unmatched.

    TrackEval's preprocessing match: per frame, a Hungarian on the IoU with scores below
    0.5 - eps set to 0, pairs scoring > eps kept. Only frames with conflicting candidates need
    the Hungarian (`conflict_frames`). `frames` (bool per frame): match only there, for callers
    that know elsewhere no match can matter; other frames' tracker boxes read -1.
    """
    n_gt, n_tracker = int(g_off[-1]), int(t_off[-1])
    match = np.full(n_tracker, -1, np.int64)
    candidate = sim >= MATCH_IOU - EPS
    if not candidate.any():
        return match
    conflict = conflict_frames(pairs, candidate, n_gt, n_tracker)
    if frames is not None:
        conflict = conflict & frames
    slot_frame = pairs.slot_frame
    easy = candidate & ~conflict[slot_frame]  # disjoint candidates: the match itself
    if frames is not None:
        easy &= frames[slot_frame]
    match[pairs.cols[easy]] = pairs.rows[easy]
    for f in np.flatnonzero(conflict):
        scores = pairs.block(sim, f).copy()
        scores[scores < MATCH_IOU - EPS] = 0
        rows, cols = linear_sum_assignment(-scores)
        matched = scores[rows, cols] > EPS
        match[t_off[f] + cols[matched]] = g_off[f] + rows[matched]
    return match


def _distractor_matches(gt: Boxes, tracker: Boxes, rules: EvalRules, length: int) -> np.ndarray:
    """Mask of tracker boxes matched (IoU >= 0.5, per-frame Hungarian) to distractor gt."""
    remove = np.zeros(len(tracker), bool)
    is_distractor = np.isin(gt.cls, rules.distractor_classes)
    if not is_distractor.any() or len(tracker) == 0:
        return remove
    g_off = frame_offsets(gt.frame, length)
    t_off = frame_offsets(tracker.frame, length)
    pairs, sim = pair_ious(gt.xywh, tracker.xywh, g_off, t_off)
    hit = (sim >= MATCH_IOU - EPS) & is_distractor[pairs.rows]
    if not hit.any():
        return remove
    # Only frames where a distractor is a candidate can remove anything.
    frames = np.zeros(length, bool)
    frames[pairs.slot_frame[hit]] = True
    match = preprocessing_matches(pairs, sim, g_off, t_off, frames)
    matched = match >= 0
    remove[matched] = is_distractor[match[matched]]
    return remove


def _relabel(ids: np.ndarray) -> tuple[np.ndarray, int]:
    unique, inverse = np.unique(ids, return_inverse=True)
    return inverse.astype(np.int64), len(unique)


def check_unique(boxes: Boxes, what: str, name: str) -> None:
    """Refuse an id twice in one frame, naming the frame, the id and the rows it came from.

    Sorting (frame, id) pairs, rather than packing them into one int64 key, cannot overflow:
    ids come from files and may be as large as int64 allows.
    """
    if len(boxes) < 2:
        return
    frames, ids = boxes.frame, boxes.id
    order = np.lexsort((ids, frames))
    same = np.flatnonzero((np.diff(frames[order]) == 0) & (np.diff(ids[order]) == 0))
    if len(same):
        first, second = int(order[same[0]]), int(order[same[0] + 1])
        rows = sorted(int(boxes.row[i]) for i in (first, second))
        where = (f" (data rows {rows[0] + 1} and {rows[1] + 1} of its file, blank lines not "
                 "counted)" if rows[0] >= 0 else "")
        raise ValueError(f"{name}: {what} has id {ids[first]} more than once in frame "
                         f"{frames[first]}{where}")


def scored_gt(gt: Boxes, rules: EvalRules) -> np.ndarray:
    """Mask of the gt boxes the metrics count: not marked 0, of an evaluated class (step 2)."""
    keep = np.trunc(gt.conf) != 0 if rules.drop_zero_marked else np.ones(len(gt), bool)
    if rules.uses_classes:
        keep &= np.isin(gt.cls, rules.eval_classes)
    return keep


def check_frames(boxes: Boxes, what: str, name: str, length: int) -> None:
    """Refuse boxes outside frames 1..length: TrackEval refuses them too."""
    if len(boxes) and (boxes.frame.min() < 1 or boxes.frame.max() > length):
        raise ValueError(f"{name}: {what} has frames outside 1..{length}")


def seq_eval(gt: Boxes, tracker: Boxes, length: int, name: str = "", ltrb: bool = False
             ) -> SeqEval:
    """The metrics' view of preprocessed boxes: every same-frame IoU, ids relabelled.

    `ltrb`: IoU from `Boxes.ltrb` (a file's own corners, KITTI) rather than x, y, w, h.
    """
    g_off = frame_offsets(gt.frame, length)
    t_off = frame_offsets(tracker.frame, length)
    if ltrb:
        pairs, sim = pair_ious(gt.ltrb, tracker.ltrb, g_off, t_off, ltrb=True)
    else:
        pairs, sim = pair_ious(gt.xywh, tracker.xywh, g_off, t_off)
    gt_id, n_gt = _relabel(gt.id)
    tracker_id, n_tracker = _relabel(tracker.id)
    return SeqEval(name, length, gt_id, g_off, tracker_id, t_off, pairs, sim, n_gt, n_tracker)


def prepare(gt: Boxes, tracker: Boxes, rules: EvalRules, length: int, name: str = "") -> SeqEval:
    """Apply the benchmark's preprocessing and compute every same-frame IoU."""
    for boxes, what in ((gt, "ground truth"), (tracker, "tracker output")):
        check_frames(boxes, what, name, length)
        check_unique(boxes, what, name)
    if rules.distractor_classes:
        tracker = tracker.select(~_distractor_matches(gt, tracker, rules, length))
    gt = gt.select(scored_gt(gt, rules))
    return seq_eval(gt, tracker, length, name)


_check_unique = check_unique  # the name it had before the class-wise scorer shared it
