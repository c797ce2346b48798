"""Box and id counts (TrackEval's Count)."""

from __future__ import annotations

from roadtrack.harness.scoring.evaldata import SeqEval
from roadtrack.harness.scoring.metrics.base import Metric, Raw


class Count(Metric):
    name = "Count"
    summed_fields = ("GT_Dets", "GT_IDs", "Dets", "IDs")

    def evaluate(self, seq: SeqEval) -> Raw:
        return {
            "GT_Dets": seq.num_gt_dets,
            "GT_IDs": seq.num_gt_ids,
            "Dets": seq.num_tracker_dets,
            "IDs": seq.num_tracker_ids,
        }

    def summarize(self, raw: Raw) -> dict[str, float | int]:
        return {f: int(raw[f]) for f in self.summed_fields}
