"""CLEAR MOT metrics (Bernardin & Stiefelhagen 2008) exactly as the devkit and TrackEval count them.

Per frame, gt and tracker boxes are matched by a Hungarian assignment on IoU >= 0.5 that first
keeps last frame's pairs (score + 1000). Only frames where some box has two candidate partners
need that assignment; elsewhere the candidates are disjoint and are the match. The rest (IDSW,
Frag, MT/PT/ML) is counted from the matches with array operations, following TrackEval's rules:
- IDSW: a gt matched to another tracker id than at its last match (any number of frames back).
- Frag and the continuity bonus look at the previous frame that had both gt and tracker boxes
  (TrackEval skips empty frames without touching its state).
- MT: tracked in > 80 % of its frames; PT: >= 20 %; ML: the rest.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from roadtrack.harness.scoring.evaldata import SeqEval, conflict_frames, frame_offsets_of
from roadtrack.harness.scoring.metrics.base import Final, Metric, Raw
from roadtrack.harness.scoring.similarity import EPS
from roadtrack.harness.scoring.sums import framewise_totals


def _previous_active(active: np.ndarray) -> np.ndarray:
    """For each frame, the index of the last earlier frame with both gt and tracker boxes, or -1."""
    idx = np.where(active, np.arange(len(active)), -1)
    last = np.maximum.accumulate(idx)
    prev = np.empty_like(last)
    prev[0] = -1
    prev[1:] = last[:-1]
    return prev


def clear_matches(seq: SeqEval, threshold: float = 0.5) -> np.ndarray:
    """Tracker box matched to each gt box (index into tracker boxes), -1 where unmatched."""
    pairs = seq.pairs
    match = np.full(seq.num_gt_dets, -1, np.int64)
    candidate = seq.sim >= threshold - EPS
    conflict = conflict_frames(pairs, candidate, seq.num_gt_dets, seq.num_tracker_dets)
    slot_frame = pairs.slot_frame
    easy = candidate & ~conflict[slot_frame]
    match[pairs.rows[easy]] = pairs.cols[easy]

    active = (pairs.n_rows > 0) & (pairs.n_cols > 0)
    prev_active = _previous_active(active)
    g_off, t_off = seq.gt_offsets, seq.tracker_offsets
    prev_tracker_of = np.full(seq.num_gt_ids, -1, np.int64)
    for f in np.flatnonzero(conflict):
        p = prev_active[f]
        if p >= 0:
            prev_gt = np.arange(g_off[p], g_off[p + 1])
            prev_gt = prev_gt[match[prev_gt] >= 0]
            prev_tracker_of[seq.gt_id[prev_gt]] = seq.tracker_id[match[prev_gt]]
        gt_ids = seq.gt_id[g_off[f] : g_off[f + 1]]
        tracker_ids = seq.tracker_id[t_off[f] : t_off[f + 1]]
        similarity = pairs.block(seq.sim, f)
        score = 1000.0 * (tracker_ids[np.newaxis, :] == prev_tracker_of[gt_ids][:, np.newaxis])
        score = score + similarity
        score[similarity < threshold - EPS] = 0
        rows, cols = linear_sum_assignment(-score)
        ok = score[rows, cols] > EPS
        match[g_off[f] + rows[ok]] = t_off[f] + cols[ok]
        if p >= 0:
            prev_tracker_of[seq.gt_id[prev_gt]] = -1
    return match


class CLEAR(Metric):
    name = "CLEAR"
    summed_fields = ("TP", "FN", "FP", "IDSW", "MT", "PT", "ML", "Frag", "MOTP_sum")
    integer_fields = ("TP", "FN", "FP", "IDSW", "MT", "PT", "ML", "Frag")
    # TrackEval's MOTA, MOTP, MODA, CLR_Re, CLR_Pr, and the paper's MOTA without FP.
    float_fields = ("MOTA", "MOTP", "MODA", "MOTA_noFP", "Recall", "Precision")
    reported_counts = ("MT", "PT", "ML", "FP", "FN", "IDSW", "Frag", "TP")

    def __init__(self, threshold: float = 0.5) -> None:
        self.threshold = threshold

    def evaluate(self, seq: SeqEval) -> Raw:
        raw: Raw = {f: 0 for f in self.summed_fields}
        if seq.num_tracker_dets == 0 or seq.num_gt_dets == 0:
            # TrackEval returns early here without deriving MOTA etc.: they read 0.
            raw.update(FN=seq.num_gt_dets, FP=seq.num_tracker_dets, ML=seq.num_gt_ids, empty=True)
            return raw
        match = clear_matches(seq, self.threshold)
        matched = np.flatnonzero(match >= 0)  # gt box indices, frame order
        frame_of_gt = seq.frame_of_gt()
        gt = seq.gt_id[matched]
        tracker = seq.tracker_id[match[matched]]
        frames = frame_of_gt[matched]

        by_gt = np.argsort(gt, kind="stable")  # each gt's matches in frame order
        gt_s, tr_s, fr_s = gt[by_gt], tracker[by_gt], frames[by_gt]
        same_gt = gt_s[1:] == gt_s[:-1]
        idsw = int(np.sum(same_gt & (tr_s[1:] != tr_s[:-1])))

        active = (seq.pairs.n_rows > 0) & (seq.pairs.n_cols > 0)
        rank = np.cumsum(active) - 1  # position among frames with both gt and tracker boxes
        rk = rank[fr_s]
        continues = np.zeros(len(gt_s), bool)
        continues[1:] = same_gt & (rk[1:] == rk[:-1] + 1)
        runs = np.bincount(gt_s[~continues], minlength=seq.num_gt_ids)
        frag = int(np.sum(runs[runs > 0] - 1))

        ratio = np.bincount(gt, minlength=seq.num_gt_ids) / np.bincount(
            seq.gt_id, minlength=seq.num_gt_ids
        )
        mt = int(np.sum(ratio > 0.8))
        pt = int(np.sum(ratio >= 0.2)) - mt

        sims = seq.sim[self._slots(seq, matched, match[matched])]
        motp_sum = float(framewise_totals(sims, frame_offsets_of(frames, seq.length))[0])
        tp = len(matched)
        return {
            "TP": tp, "FN": seq.num_gt_dets - tp, "FP": seq.num_tracker_dets - tp,
            "IDSW": idsw, "MT": mt, "PT": pt, "ML": seq.num_gt_ids - mt - pt, "Frag": frag,
            "MOTP_sum": motp_sum,
        }

    @staticmethod
    def _slots(seq: SeqEval, gt_idx: np.ndarray, tracker_idx: np.ndarray) -> np.ndarray:
        """Flat similarity slot of each (gt box, tracker box) pair of the same frame."""
        frame = seq.frame_of_gt()[gt_idx]
        local_row = gt_idx - seq.gt_offsets[frame]
        local_col = tracker_idx - seq.tracker_offsets[frame]
        return seq.pairs.offsets[frame] + local_row * seq.pairs.n_cols[frame] + local_col

    def final(self, raw: Raw) -> Final:
        tp, fn, fp, idsw = raw["TP"], raw["FN"], raw["FP"], raw["IDSW"]
        gt = max(1.0, tp + fn)
        out: Final = {f: int(raw[f]) for f in self.integer_fields}
        if raw.get("empty", False):  # TrackEval returns before deriving these: they read 0
            out.update(dict.fromkeys(self.float_fields, 0.0))
            return out
        out.update({
            "MOTA": (tp - fp - idsw) / gt,
            "MOTP": raw["MOTP_sum"] / max(1.0, tp),
            "MODA": (tp - fp) / gt,
            "MOTA_noFP": (tp - idsw) / gt,
            "Recall": tp / gt,
            "Precision": tp / max(1.0, tp + fp),
        })
        return out

    def report(self, final: Final) -> dict[str, float | int]:
        out: dict[str, float | int] = {f: 100 * float(final[f]) for f in self.float_fields}
        out.update({f: int(final[f]) for f in self.reported_counts})
        return out
