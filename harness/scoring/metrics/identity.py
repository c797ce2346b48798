"""Identity metrics IDF1, IDP, IDR (Ristani et al. 2016), as TrackEval computes them.

TrackEval solves a (G+T) x (G+T) assignment of id-level FN/FP costs. Its optimum maximises the
number of id-consistent matches IDTP, so we solve the equivalent, smaller G x T assignment on
the potential-match counts directly: IDTP, and with it IDFN and IDFP, come out identical.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from roadtrack.harness.scoring.evaldata import SeqEval
from roadtrack.harness.scoring.metrics.base import Final, Metric, Raw


class Identity(Metric):
    name = "Identity"
    summed_fields = ("IDTP", "IDFN", "IDFP")
    integer_fields = ("IDTP", "IDFN", "IDFP")
    float_fields = ("IDF1", "IDP", "IDR")

    def __init__(self, threshold: float = 0.5) -> None:
        self.threshold = threshold

    def evaluate(self, seq: SeqEval) -> Raw:
        if seq.num_tracker_dets == 0 or seq.num_gt_dets == 0:
            return {"IDTP": 0, "IDFN": seq.num_gt_dets, "IDFP": seq.num_tracker_dets}
        hit = seq.sim >= self.threshold
        g = seq.gt_id[seq.pairs.rows[hit]]
        t = seq.tracker_id[seq.pairs.cols[hit]]
        counts = np.bincount(
            g * seq.num_tracker_ids + t, minlength=seq.num_gt_ids * seq.num_tracker_ids
        ).reshape(seq.num_gt_ids, seq.num_tracker_ids)
        rows, cols = linear_sum_assignment(-counts)
        idtp = int(counts[rows, cols].sum())
        return {
            "IDTP": idtp,
            "IDFN": seq.num_gt_dets - idtp,
            "IDFP": seq.num_tracker_dets - idtp,
        }

    def final(self, raw: Raw) -> Final:
        tp, fn, fp = raw["IDTP"], raw["IDFN"], raw["IDFP"]
        return {
            "IDF1": tp / max(1.0, tp + 0.5 * fp + 0.5 * fn),
            "IDP": tp / max(1.0, tp + fp),
            "IDR": tp / max(1.0, tp + fn),
            "IDTP": int(tp), "IDFN": int(fn), "IDFP": int(fp),
        }

    def report(self, final: Final) -> dict[str, float | int]:
        out: dict[str, float | int] = {f: 100 * float(final[f]) for f in self.float_fields}
        out.update({f: int(final[f]) for f in self.integer_fields})
        return out
