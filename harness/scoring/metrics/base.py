"""The small base class every metric family implements (TrackEval's design, vectorised).

A metric turns one preprocessed sequence into raw fields (counts and sums that add up over
sequences), combines raw fields over sequences exactly as TrackEval combines them, and derives
the reported numbers from raw fields. Every reported number traces to one `summarize`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, ClassVar

from roadtrack.harness.scoring.evaldata import SeqEval

Raw = dict[str, Any]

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

    @abstractmethod
    def evaluate(self, seq: SeqEval) -> Raw:
        """Raw fields for one sequence."""

    def combine(self, results: list[Raw]) -> Raw:
        """Raw fields over several sequences; by default every summed field is added."""
        return {f: sequential_sum([r[f] for r in results]) for f in self.summed_fields}

    @abstractmethod
    def summarize(self, raw: Raw) -> dict[str, float | int]:
        """Reported numbers, TrackEval's names; ratios in percent, counts as int."""
