"""The small base class every metric family implements (TrackEval's design, vectorised).

A metric turns one preprocessed sequence into raw fields (counts and sums that add up over
sequences), combines raw fields over sequences exactly as TrackEval combines them, derives
TrackEval's final fields (unscaled ratios) from raw fields, and reports those in percent. Every
reported number traces to one `report` of one `final`.

Classes combine two ways, as TrackEval's `combine_classes_*`: detection-averaged, which is the
sequence combination applied over classes, and class-averaged, which averages the classes'
final ratios (integer fields summed). Both must see TrackEval's fields in TrackEval's order.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, ClassVar

import numpy as np

from roadtrack.harness.scoring.evaldata import SeqEval

Raw = dict[str, Any]
Final = dict[str, Any]  # TrackEval's final fields: ratios in [0, 1] (arrays for HOTA), counts


def sequential_sum(values: list[Any]) -> Any:
    """Left-to-right plain additions, as TrackEval's `sum` over numpy values does.

    (Python 3.12's builtin `sum` compensates rounding for floats, which would differ.)
    """
    total: Any = 0
    for v in values:
        total = total + v
    return total


class Metric(ABC):
    name: ClassVar[str]
    summed_fields: ClassVar[tuple[str, ...]] = ()
    # Final fields as TrackEval's combine_classes_class_averaged treats them: integer fields
    # are summed over classes, float fields (scalars or per-alpha arrays) averaged.
    integer_fields: ClassVar[tuple[str, ...]] = ()
    float_fields: ClassVar[tuple[str, ...]] = ()

    @abstractmethod
    def evaluate(self, seq: SeqEval) -> Raw:
        """Raw fields for one sequence."""

    def combine(self, results: list[Raw]) -> Raw:
        """Raw fields over several sequences; by default every summed field is added."""
        return {f: sequential_sum([r[f] for r in results]) for f in self.summed_fields}

    def combine_classes_det_averaged(self, results: list[Raw]) -> Raw:
        """Raw fields over classes, detection-averaged: TrackEval combines classes' raw fields
        exactly as it combines sequences (for every metric family, HOTA's weighted AssA and
        LocA included), so this is `combine`."""
        return self.combine(results)

    def combine_classes_class_averaged(self, finals: list[Final]) -> Final:
        """Final fields over classes, class-averaged (TrackEval, ignore_empty_classes=False):
        integer fields summed, float fields `np.mean` over the classes' final values."""
        out: Final = {f: sequential_sum([r[f] for r in finals]) for f in self.integer_fields}
        for f in self.float_fields:
            out[f] = np.mean([r[f] for r in finals], axis=0)
        return out

    @abstractmethod
    def final(self, raw: Raw) -> Final:
        """TrackEval's final fields from raw fields: ratios unscaled, as TrackEval holds them."""

    @abstractmethod
    def report(self, final: Final) -> dict[str, float | int]:
        """Reported numbers, TrackEval's names; ratios in percent (100 * TrackEval's value),
        per-alpha arrays averaged first, counts as int."""

    def summarize(self, raw: Raw) -> dict[str, float | int]:
        """Reported numbers of raw fields (one sequence, or combined)."""
        return self.report(self.final(raw))
