"""Score tracker outputs against gt: per sequence and combined, as TrackEval combines them."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

from roadtrack.datasets import kitti
from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.folders import split_folder_named
from roadtrack.datasets.motfiles import read_results
from roadtrack.datasets.registry import open_folder
from roadtrack.datasets.rules import EvalRules, rules_for
from roadtrack.datasets.sequence import Sequence, check_sequence_name
from roadtrack.datasets.textio import DataError
from roadtrack.harness.scoring.evaldata import prepare
from roadtrack.harness.scoring.metrics.base import Metric, Raw
from roadtrack.harness.scoring.metrics.clear import CLEAR
from roadtrack.harness.scoring.metrics.count import Count
from roadtrack.harness.scoring.metrics.hota import HOTA
from roadtrack.harness.scoring.metrics.identity import Identity
from roadtrack.harness.scoring.scorable import check_scorable

COMBINED = "COMBINED"  # the row of all sequences, combined as TrackEval combines them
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


def summarize(metrics: list[Metric], raw: dict[str, Raw]) -> dict[str, float | int]:
    """Every metric's reported numbers from its raw fields, in one row."""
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
        result.sequences[seq.name] = summarize(metrics, raw)
    if result.raw:
        combined = {
            m.name: m.combine([r[m.name] for r in result.raw.values()]) for m in metrics
        }
        result.combined = summarize(metrics, combined)
    return result


@dataclass(frozen=True)
class FolderInputs:
    """What `harness score` found: sequences to score, and those only the server can score."""

    sequences: list[SequenceInput]
    server_only: list[str]


def _train_without_gt(folder: Path) -> DataError:
    """A train sequence must have gt to be scored: leaving it out would change COMBINED."""
    gt_file = folder / "gt" / "gt.txt"
    why = ("its split folder is named train" if split_folder_named(folder)
           else "it has a gt/ folder")
    state = "gt/ folder not found" if not gt_file.parent.exists() else "gt/gt.txt not found"
    return DataError(
        gt_file,
        f"{state}: {folder.name} is a train sequence ({why}), so it must have ground truth to "
        "be scored; restore gt/gt.txt, or leave it out with --sequences (only test sequences "
        "are scored by the server only)",
    )


def read_tracker_file(path: Path, benchmark: str, length: int, classes: bool = False) -> Boxes:
    """A tracker's output for one sequence: KITTI's own tracking format for KITTI (as TrackEval
    reads it; a comma-separated MOTChallenge file, what `harness run` writes, is read as that),
    else MOTChallenge's; `classes`: with its class column."""
    if benchmark.upper() == "KITTI" and not _comma_separated(path):
        return kitti.read_results(path, length=length)
    return read_results(path, length=length, classes=classes)


def _comma_separated(path: Path) -> bool:
    with open(path, encoding="utf-8", errors="replace") as handle:
        for line in handle:
            if line.strip():
                return "," in line
    return False


def gt_sequences(
    benchmark: str, gt_root: str | Path, tracker_dir: str | Path, sequences: list[str] | None = None
) -> tuple[dict[str, Sequence], list[str]]:
    """(the gt sequences under `gt_root` to score, by name; those only the server can score).

    The sequences are what datasets/ finds there for `benchmark` (split folders in
    MOTChallenge layout; for TRAF, DETRAC and KITTI also their raw files); a train sequence
    without gt is refused (see `folders.split_of`): only a test sequence is left to the server.
    """
    gt_root, tracker_dir = Path(gt_root), Path(tracker_dir)
    if not tracker_dir.is_dir():
        raise DataError(tracker_dir, "tracker folder not found: expected <SEQ>.txt files in it")
    if not gt_root.is_dir():
        raise DataError(gt_root, "gt root not found: expected the split folder of <SEQ>/gt/gt.txt")
    found = open_folder(benchmark, gt_root, option="--gt-root")
    names = found.names if not sequences else [check_sequence_name(n) for n in sequences]
    unknown = [n for n in names if n not in found.sources]
    if unknown:
        listing = ", ".join(found.names)
        raise DataError(gt_root, f"no sequence {', '.join(unknown)}; found {listing}")
    gts, server_only = {}, []
    for name in names:
        seq = found.load(name)
        if seq.gt is None and seq.split == "train":
            raise _train_without_gt(seq.path)
        if seq.gt is None:
            server_only.append(name)
        else:
            gts[name] = seq
    return gts, server_only


def tracker_file(tracker_dir: str | Path, name: str) -> Path:
    path = Path(tracker_dir) / f"{name}.txt"
    if not path.is_file():
        raise DataError(path, f"no tracker output for sequence {name}")
    return path


def load_folder_inputs(
    benchmark: str, gt_root: str | Path, tracker_dir: str | Path, sequences: list[str] | None = None
) -> FolderInputs:
    """Pair each gt sequence with `<tracker_dir>/<SEQ>.txt`, checking frames against its length.

    The sequences are `gt_sequences`'; gt of which the benchmark's rules keep no box at all is
    refused (see `scorable`).
    """
    gts, server_only = gt_sequences(benchmark, gt_root, tracker_dir, sequences)
    rules = rules_for(benchmark)
    check_scorable(rules, [seq.gt for seq in gts.values()], gt_root)
    inputs = []
    for name, seq in gts.items():
        tracker = read_tracker_file(tracker_file(tracker_dir, name), benchmark, seq.info.length)
        inputs.append(SequenceInput(name, seq.gt, tracker, seq.info.length))
    return FolderInputs(inputs, server_only)
