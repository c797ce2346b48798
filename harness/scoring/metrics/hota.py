"""HOTA, DetA, AssA, LocA (Luiten et al. 2021) exactly as TrackEval computes them.

HOTA is evaluated at 19 localisation thresholds alpha = 0.05 ... 0.95 and averaged. One
assignment per frame, on the IoU weighted by each id pair's global alignment, serves every
alpha: the alpha loop only filters matches, so it runs on arrays of all matches at once.
The global alignment score and the per-frame assignments see the same numbers, in the same
order, as TrackEval's, so matches (and ties) come out the same.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from roadtrack.harness.scoring.evaldata import SeqEval, conflict_frames, frame_offsets_of
from roadtrack.harness.scoring.metrics.base import Final, Metric, Raw, sequential_sum
from roadtrack.harness.scoring.similarity import EPS
from roadtrack.harness.scoring.sums import framewise_totals

ALPHAS = np.arange(0.05, 0.99, 0.05)


def _alignment_weights(seq: SeqEval) -> np.ndarray:
    """Per slot, IoU / (row sum + column sum - IoU) of the frame's similarity matrix."""
    out = np.zeros_like(seq.sim)
    pairs = seq.pairs
    for f in np.flatnonzero((pairs.n_rows > 0) & (pairs.n_cols > 0)):
        sim = pairs.block(seq.sim, f)
        # Same numpy reductions as TrackEval, so the sums (and the matches) are bit-identical.
        denom = sim.sum(0)[np.newaxis, :] + sim.sum(1)[:, np.newaxis] - sim
        block = np.zeros_like(sim)
        ok = denom > 0 + EPS
        block[ok] = sim[ok] / denom[ok]
        out[pairs.offsets[f] : pairs.offsets[f + 1]] = block.ravel()
    return out


def hota_matches(seq: SeqEval) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(gt box, tracker box, slot) of every HOTA match, in frame then gt order."""
    pairs = seq.pairs
    n_g, n_t = seq.num_gt_ids, seq.num_tracker_ids
    g_of_slot = seq.gt_id[pairs.rows]
    t_of_slot = seq.tracker_id[pairs.cols]
    weights = _alignment_weights(seq)
    potential = np.bincount(g_of_slot * n_t + t_of_slot, weights=weights, minlength=n_g * n_t)
    potential = potential.reshape(n_g, n_t)
    gt_count = np.bincount(seq.gt_id, minlength=n_g).astype(float)[:, np.newaxis]
    tracker_count = np.bincount(seq.tracker_id, minlength=n_t).astype(float)[np.newaxis, :]
    alignment = potential / (gt_count + tracker_count - potential)

    score = alignment[g_of_slot, t_of_slot] * seq.sim
    candidate = score > 0
    conflict = conflict_frames(pairs, candidate, seq.num_gt_dets, seq.num_tracker_dets)
    slot_frame = pairs.slot_frame
    chosen = candidate & ~conflict[slot_frame]
    for f in np.flatnonzero(conflict):
        a = pairs.offsets[f]
        block = pairs.block(score, f)
        rows, cols = linear_sum_assignment(-block)
        chosen[a + rows * pairs.n_cols[f] + cols] = True
    slots = np.flatnonzero(chosen)
    return pairs.rows[slots], pairs.cols[slots], slots


class HOTA(Metric):
    name = "HOTA"
    summed_fields = ("HOTA_TP", "HOTA_FN", "HOTA_FP")
    integer_fields = summed_fields  # per-alpha arrays, summed over classes
    # Per-alpha arrays (reported as their mean), then TrackEval's scalar float fields.
    array_fields = ("HOTA", "DetA", "AssA", "LocA", "DetRe", "DetPr", "AssRe", "AssPr")
    float_fields = (*array_fields, "HOTA(0)", "LocA(0)")

    def evaluate(self, seq: SeqEval) -> Raw:
        k = len(ALPHAS)
        if seq.num_tracker_dets == 0 or seq.num_gt_dets == 0:
            return {
                "HOTA_TP": np.zeros(k), "HOTA_FN": np.full(k, float(seq.num_gt_dets)),
                "HOTA_FP": np.full(k, float(seq.num_tracker_dets)), "AssA": np.zeros(k),
                "AssRe": np.zeros(k), "AssPr": np.zeros(k), "LocA": np.ones(k), "empty": True,
            }
        g_box, t_box, slots = hota_matches(seq)
        sim = seq.sim[slots]
        # (k, m): match m counts at threshold alpha_k
        keep = sim[np.newaxis, :] >= ALPHAS[:, np.newaxis] - EPS
        tp = keep.sum(axis=1).astype(float)
        frames = seq.frame_of_gt()[g_box]
        loc_sum = framewise_totals(np.where(keep, sim, 0.0), frame_offsets_of(frames, seq.length))

        n_g, n_t = seq.num_gt_ids, seq.num_tracker_ids
        gt_count = np.bincount(seq.gt_id, minlength=n_g).astype(float)[:, np.newaxis]
        tracker_count = np.bincount(seq.tracker_id, minlength=n_t).astype(float)[np.newaxis, :]
        cell = seq.gt_id[g_box] * n_t + seq.tracker_id[t_box]
        ass_a, ass_re, ass_pr = np.zeros(k), np.zeros(k), np.zeros(k)
        for a in range(k):
            counts = np.bincount(cell[keep[a]], minlength=n_g * n_t).reshape(n_g, n_t)
            counts = counts.astype(float)
            denom = max(1.0, tp[a])
            ass_a[a] = np.sum(counts * (counts / np.maximum(1, gt_count + tracker_count - counts)))
            ass_re[a] = np.sum(counts * (counts / np.maximum(1, gt_count)))
            ass_pr[a] = np.sum(counts * (counts / np.maximum(1, tracker_count)))
            ass_a[a] /= denom
            ass_re[a] /= denom
            ass_pr[a] /= denom
        return {
            "HOTA_TP": tp,
            "HOTA_FN": seq.num_gt_dets - tp,
            "HOTA_FP": seq.num_tracker_dets - tp,
            "AssA": ass_a, "AssRe": ass_re, "AssPr": ass_pr,
            "LocA": np.maximum(1e-10, loc_sum) / np.maximum(1e-10, tp),
        }

    def combine(self, results: list[Raw]) -> Raw:
        out = super().combine(results)
        weight = np.maximum(1.0, out["HOTA_TP"])
        for field in ("AssA", "AssRe", "AssPr"):
            out[field] = sequential_sum([r[field] * r["HOTA_TP"] for r in results]) / weight
        loc = sequential_sum([r["LocA"] * r["HOTA_TP"] for r in results])
        out["LocA"] = np.maximum(1e-10, loc) / np.maximum(1e-10, out["HOTA_TP"])
        return out

    def final(self, raw: Raw) -> Final:
        tp, fn, fp = raw["HOTA_TP"], raw["HOTA_FN"], raw["HOTA_FP"]
        det_re = tp / np.maximum(1, tp + fn)
        det_pr = tp / np.maximum(1, tp + fp)
        det_a = tp / np.maximum(1, tp + fn + fp)
        hota = np.sqrt(det_a * raw["AssA"])
        if raw.get("empty", False):  # TrackEval returns before deriving these
            det_re = det_pr = det_a = hota = np.zeros_like(tp)
        return {
            "HOTA_TP": tp, "HOTA_FN": fn, "HOTA_FP": fp,
            "HOTA": hota, "DetA": det_a, "AssA": raw["AssA"], "LocA": raw["LocA"],
            "DetRe": det_re, "DetPr": det_pr, "AssRe": raw["AssRe"], "AssPr": raw["AssPr"],
            "HOTA(0)": hota[0], "LocA(0)": raw["LocA"][0],
        }

    def report(self, final: Final) -> dict[str, float | int]:
        out = {f: 100 * float(np.mean(final[f])) for f in self.array_fields}
        out.update({f: 100 * float(final[f]) for f in ("HOTA(0)", "LocA(0)")})
        return out
