"""Box and id counts (TrackEval's Count)."""

from __future__ import annotations

from roadtrack.harness.scoring.evaldata import SeqEval
from roadtrack.harness.scoring.metrics.base import Final, Metric, Raw


class Count(Metric):
    name = "Count"
    summed_fields = ("GT_Dets", "GT_IDs", "Dets", "IDs")
    integer_fields = summed_fields  # summed over classes, class-averaged or not (TrackEval)

    def evaluate(self, seq: SeqEval) -> Raw:
        return {
            "GT_Dets": seq.num_gt_dets,
            "GT_IDs": seq.num_gt_ids,
            "Dets": seq.num_tracker_dets,
            "IDs": seq.num_tracker_ids,
        }

    def final(self, raw: Raw) -> Final:
        return {f: int(raw[f]) for f in self.integer_fields}

    def report(self, final: Final) -> dict[str, float | int]:
        return {f: int(final[f]) for f in self.integer_fields}
