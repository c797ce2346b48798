"""Score tracker outputs against gt: per sequence and combined, as TrackEval combines them."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.rules import EvalRules

from .evaldata import prepare
from .metrics.base import Metric, Raw
from .metrics.clear import CLEAR
from .metrics.count import Count
from .metrics.hota import HOTA
from .metrics.identity import Identity

# The columns `harness score` reports, in TrackEval's names, plus the paper's MOTA without FP.
COLUMNS = (
    "HOTA", "DetA", "AssA", "LocA", "MOTA", "MOTP", "IDF1", "IDP", "IDR", "MT", "PT", "ML",
    "FP", "FN", "IDSW", "Frag", "GT_Dets", "GT_IDs", "MOTA_noFP",
)


def default_metrics() -> list[Metric]:
    return [HOTA(), CLEAR(), Identity(), Count()]


@dataclass(frozen=True)
class SequenceInput:
    name: str
    gt: Boxes
    tracker: Boxes
    length: int


@dataclass
class Scores:
    """Reported numbers per sequence and combined; raw fields kept for further combining."""

    sequences: dict[str, dict[str, float | int]] = field(default_factory=dict)
    combined: dict[str, float | int] = field(default_factory=dict)
    raw: dict[str, dict[str, Raw]] = field(default_factory=dict)

    def to_json(self) -> dict:
        return {"sequences": self.sequences, "combined": self.combined}


def _summarize(metrics: list[Metric], raw: dict[str, Raw]) -> dict[str, float | int]:
    out: dict[str, float | int] = {}
    for metric in metrics:
        out.update(metric.summarize(raw[metric.name]))
    return out


def evaluate_sequence(seq: SequenceInput, rules: EvalRules, metrics: list[Metric]) -> dict[str, Raw]:
    prepared = prepare(seq.gt, seq.tracker, rules, seq.length, seq.name)
    return {metric.name: metric.evaluate(prepared) for metric in metrics}


def score(
    sequences: Iterable[SequenceInput], rules: EvalRules, metrics: list[Metric] | None = None
) -> Scores:
    """Score each sequence, then combine over all of them in name order (as TrackEval)."""
    metrics = metrics or default_metrics()
    result = Scores()
    for seq in sorted(sequences, key=lambda s: s.name):
        raw = evaluate_sequence(seq, rules, metrics)
        result.raw[seq.name] = raw
        result.sequences[seq.name] = _summarize(metrics, raw)
    if result.raw:
        combined = {
            m.name: m.combine([r[m.name] for r in result.raw.values()]) for m in metrics
        }
        result.combined = _summarize(metrics, combined)
    return result
