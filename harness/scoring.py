"""Score tracker outputs against gt: per sequence and combined, as TrackEval combines them."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.mot import load_sequence
from roadtrack.datasets.motfiles import read_results
from roadtrack.datasets.rules import EvalRules
from roadtrack.datasets.sequence import Sequence
from roadtrack.datasets.textio import DataError
from roadtrack.datasets.traf import load_raw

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

    server_only: list[str] = field(default_factory=list)

    def to_json(self) -> dict:
        out = {"sequences": self.sequences, "combined": self.combined}
        if self.server_only:
            out["server_only"] = self.server_only
        return out


def _summarize(metrics: list[Metric], raw: dict[str, Raw]) -> dict[str, float | int]:
    out: dict[str, float | int] = {}
    for metric in metrics:
        out.update(metric.summarize(raw[metric.name]))
    return out


def evaluate_sequence(
    seq: SequenceInput, rules: EvalRules, metrics: list[Metric]
) -> dict[str, Raw]:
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


@dataclass(frozen=True)
class FolderInputs:
    """What `harness score` found: sequences to score, and those only the server can score."""

    sequences: list[SequenceInput]
    server_only: list[str]


def _gt_sources(benchmark: str, gt_root: Path) -> dict[str, Path]:
    """Sequence folders under a split folder, or TRAF's raw `<SEQ>_gt.txt` files."""
    if not gt_root.is_dir():
        raise DataError(gt_root, "gt root not found: expected the split folder of <SEQ>/gt/gt.txt")
    found = {
        p.name: p for p in sorted(gt_root.iterdir()) if p.is_dir() and not p.name.startswith(".")
    }
    if not found and benchmark.upper() == "TRAF":
        found = {p.name[: -len("_gt.txt")]: p for p in sorted(gt_root.glob("*_gt.txt"))}
    if not found:
        raise DataError(gt_root, "no sequences found: expected <SEQ>/gt/gt.txt folders")
    return found


def _load_gt(benchmark: str, path: Path) -> Sequence:
    if path.is_file():
        return load_raw(path)[0]
    split = "train" if (path / "gt" / "gt.txt").is_file() else "test"
    return load_sequence(path, benchmark, split)


def load_folder_inputs(
    benchmark: str, gt_root: str | Path, tracker_dir: str | Path, sequences: list[str] | None = None
) -> FolderInputs:
    """Pair each gt sequence with `<tracker_dir>/<SEQ>.txt`, checking frames against its length."""
    gt_root, tracker_dir = Path(gt_root), Path(tracker_dir)
    if not tracker_dir.is_dir():
        raise DataError(tracker_dir, "tracker folder not found: expected <SEQ>.txt files in it")
    available = _gt_sources(benchmark, gt_root)
    names = list(available) if not sequences else sequences
    unknown = [n for n in names if n not in available]
    if unknown:
        raise DataError(gt_root, f"no sequence {', '.join(unknown)}; found {', '.join(available)}")
    inputs, server_only = [], []
    for name in names:
        seq = _load_gt(benchmark, available[name])
        if seq.gt is None:
            server_only.append(name)
            continue
        result_file = tracker_dir / f"{name}.txt"
        if not result_file.is_file():
            raise DataError(result_file, f"no tracker output for sequence {name}")
        tracker = read_results(result_file, length=seq.info.length)
        inputs.append(SequenceInput(name, seq.gt, tracker, seq.info.length))
    return FolderInputs(inputs, server_only)
