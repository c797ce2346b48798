"""Class-wise scoring, identical to TrackEval's Kitti2DBox, with TrackEval's class averages.

Each scored class c is evaluated on its own (`prepare_class`, TrackEval's
`Kitti2DBox.get_preprocessed_seq_data` generalised by `ClasswiseRules`), per sequence and
combined over sequences. Classes then combine two ways, as TrackEval's `eval.py` does with
`should_classes_combine`: class-averaged (`cls_comb_cls_av`: the classes' final ratios
averaged) and detection-averaged (`cls_comb_det_av`: the classes' raw fields combined like
sequences). The top-level rows are the detection-averaged ones: per sequence the classes' raw
fields of that sequence combined, and combined equal to `cls_comb_det_av`.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.rules import CLASSWISE_RULES, ClasswiseRules, classwise_rules_for
from roadtrack.datasets.sequence import Sequence as DataSequence
from roadtrack.harness.scoring.evaldata import (
    SeqEval,
    check_frames,
    check_unique,
    frame_offsets,
    preprocessing_matches,
    seq_eval,
)
from roadtrack.harness.scoring.metrics.base import Metric, Raw
from roadtrack.harness.scoring.score import (
    Scores,
    default_metrics,
    gt_sequences,
    read_tracker_file,
    summarize,
    tracker_file,
)
from roadtrack.harness.scoring.similarity import EPS, frame_pairs, pair_ious

CLASS_AVERAGED = "cls_comb_cls_av"  # TrackEval's names for the two class combinations
DET_AVERAGED = "cls_comb_det_av"

__all__ = [
    "CLASS_AVERAGED", "DET_AVERAGED", "ClassSequenceInput", "ClasswiseScores", "classwise_rules",
    "prepare_class", "score_classwise",
]


@dataclass(frozen=True)
class ClassSequenceInput:
    """One sequence to score class by class: `ignored` regions (KITTI's DontCare) or None."""

    name: str
    gt: Boxes
    tracker: Boxes
    ignored: Boxes | None
    length: int


def _max_ioa(boxes: np.ndarray, b_off: np.ndarray, regions: np.ndarray, r_off: np.ndarray
             ) -> np.ndarray:
    """Per box, the largest intersection over the box's area with a same-frame region.

    TrackEval's `_calculate_box_ious(..., box_format='x0y0x1y1', do_ioa=True)`, operation for
    operation: a box of area <= eps has IoA 0. Boxes with no region in their frame read 0.
    """
    out = np.zeros(len(boxes))
    pairs = frame_pairs(b_off, r_off)
    if not len(pairs.rows):
        return out
    b, r = boxes[pairs.rows], regions[pairs.cols]
    inter = np.maximum(np.minimum(b[:, 2], r[:, 2]) - np.maximum(b[:, 0], r[:, 0]), 0) * (
        np.maximum(np.minimum(b[:, 3], r[:, 3]) - np.maximum(b[:, 1], r[:, 1]), 0)
    )
    area = (b[:, 2] - b[:, 0]) * (b[:, 3] - b[:, 1])
    valid = area > 0 + EPS
    ioa = np.where(valid, inter / np.where(valid, area, 1.0), 0.0)
    np.maximum.at(out, pairs.rows, ioa)
    return out


def prepare_class(
    gt: Boxes, tracker: Boxes, ignored: Boxes | None, rules: ClasswiseRules, class_name: str,
    length: int, name: str = "",
) -> SeqEval:
    """One class of one sequence, preprocessed exactly as TrackEval's Kitti2DBox does it.

    1. gt of the class and of its distractor classes; tracker boxes of the class.
    2. Per frame, the Hungarian at IoU >= 0.5 (`preprocessing_matches`): tracker boxes matched
       to distractor-class gt or to gt marked 0 in the conf column are removed.
    3. Unmatched tracker boxes at most `rules.min_height` tall, or more than `rules.ignore_ioa`
       inside one ignored region of their frame, are removed.
    4. gt of the class not marked 0 is scored; ids relabelled; IoU from the exact corners.
    Ids must be unique per frame among the class's (and its distractors') boxes.
    """
    class_id = rules.classes.id_of(class_name)
    distractors = rules.classes.distractor_ids(class_name)
    for boxes, what in ((gt, "ground truth"), (tracker, "tracker output"),
                        (ignored, "ignored regions")):
        if boxes is not None:
            check_frames(boxes, what, name, length)
    gt = gt.select(np.isin(gt.cls, (class_id, *distractors)))
    tracker = tracker.select(tracker.cls == class_id)
    check_unique(gt, f"ground truth of {class_name} (with its distractors)", name)
    check_unique(tracker, f"tracker output of {class_name}", name)

    g_off = frame_offsets(gt.frame, length)
    t_off = frame_offsets(tracker.frame, length)
    g_ltrb, t_ltrb = gt.ltrb, tracker.ltrb
    marked = np.trunc(gt.conf) == 0
    is_distractor = gt.cls != class_id
    remove = np.zeros(len(tracker), bool)
    matched = np.zeros(len(tracker), bool)
    if len(gt) and len(tracker):
        pairs, sim = pair_ious(g_ltrb, t_ltrb, g_off, t_off, ltrb=True)
        match = preprocessing_matches(pairs, sim, g_off, t_off)
        matched = match >= 0
        remove[matched] = (is_distractor | marked)[match[matched]]
    unmatched = ~matched
    if unmatched.any():
        height = t_ltrb[:, 3] - t_ltrb[:, 1]
        drop = height <= rules.min_height + EPS
        if ignored is not None and len(ignored):
            ioa = _max_ioa(t_ltrb, t_off, ignored.ltrb, frame_offsets(ignored.frame, length))
            drop |= ioa > rules.ignore_ioa + EPS
        remove |= unmatched & drop
    tracker = tracker.select(~remove)
    gt = gt.select(~is_distractor & ~marked)
    return seq_eval(gt, tracker, length, name, ltrb=True)


@dataclass
class ClasswiseScores:
    """Reported rows per class (sequences and combined), the two class averages, and the
    detection-averaged rows over classes (per sequence and combined) at the top level.

    `sequences`, `combined` and `server_only` read like `Scores`, so tables and files that
    take `Scores` take this too. `class_raw` keeps each class's combined raw fields.
    """

    classes: dict[str, Scores] = field(default_factory=dict)
    class_averages: dict[str, dict[str, float | int]] = field(default_factory=dict)
    sequences: dict[str, dict[str, float | int]] = field(default_factory=dict)
    combined: dict[str, float | int] = field(default_factory=dict)
    class_raw: dict[str, dict[str, Raw]] = field(default_factory=dict)
    server_only: list[str] = field(default_factory=list)

    def to_json(self) -> dict:
        out = {
            "sequences": self.sequences,
            "combined": self.combined,
            "classes": {c: {"sequences": s.sequences, "combined": s.combined}
                        for c, s in self.classes.items()},
            "class_averages": self.class_averages,
        }
        if self.server_only:
            out["server_only"] = self.server_only
        return out


def _combine(metrics: list[Metric], raws: list[dict[str, Raw]]) -> dict[str, Raw]:
    """Raw fields combined, over sequences or (detection-averaged) over classes alike."""
    return {m.name: m.combine([r[m.name] for r in raws]) for m in metrics}


def _class_names(rules: ClasswiseRules, classes: Sequence[str] | None) -> tuple[str, ...]:
    if classes is None:
        return tuple(rules.classes.scored)
    if isinstance(classes, str):
        classes = (classes,)
    names = rules.classes.check_classes(tuple(classes))
    if not names:
        raise ValueError(f"no class to score; scored classes: {', '.join(rules.classes.scored)}")
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ValueError(f"class {repeated[0]!r} is named twice")
    return names


def score_classwise(
    sequences: Iterable[ClassSequenceInput], rules: ClasswiseRules,
    classes: Sequence[str] | None = None, metrics: list[Metric] | None = None,
) -> ClasswiseScores:
    """Score every class on every sequence, combine as TrackEval's eval.py does.

    Sequences are combined in name order; classes in the order given (default: the class
    map's scored classes), which is the order TrackEval's class combinations add them in.
    """
    metrics = metrics or default_metrics()
    names = _class_names(rules, classes)
    seqs = sorted(sequences, key=lambda s: s.name)
    seen = [s.name for s in seqs]
    repeated = sorted({n for n in seen if seen.count(n) > 1})
    if repeated:
        raise ValueError(f"sequence {repeated[0]} is given twice")
    result = ClasswiseScores()
    if not seqs:
        return result
    for class_name in names:
        scores = Scores()
        for seq in seqs:
            prepared = prepare_class(seq.gt, seq.tracker, seq.ignored, rules, class_name,
                                     seq.length, seq.name)
            raw = {m.name: m.evaluate(prepared) for m in metrics}
            scores.raw[seq.name] = raw
            scores.sequences[seq.name] = summarize(metrics, raw)
        combined = _combine(metrics, list(scores.raw.values()))
        scores.combined = summarize(metrics, combined)
        result.classes[class_name] = scores
        result.class_raw[class_name] = combined

    for seq in seqs:
        raw = _combine(metrics, [result.classes[c].raw[seq.name] for c in names])
        result.sequences[seq.name] = summarize(metrics, raw)
    class_combined = [result.class_raw[c] for c in names]
    class_averaged: dict[str, float | int] = {}
    for m in metrics:
        finals = [m.final(raw[m.name]) for raw in class_combined]
        class_averaged.update(m.report(m.combine_classes_class_averaged(finals)))
    det_raw = {m.name: m.combine_classes_det_averaged([r[m.name] for r in class_combined])
               for m in metrics}
    det_averaged = summarize(metrics, det_raw)
    result.class_averages = {CLASS_AVERAGED: class_averaged, DET_AVERAGED: det_averaged}
    result.combined = dict(det_averaged)
    return result



def classwise_rules(seq: DataSequence) -> ClasswiseRules | None:
    """The class-wise rules a loaded sequence is scored by, None where it has none: a class
    map, and rules registered for its benchmark (datasets/rules.py: KITTI, DETRAC, SYNTH, a
    described dataset's)."""
    if seq.classes is None or seq.benchmark.upper() not in CLASSWISE_RULES:
        return None
    return CLASSWISE_RULES[seq.benchmark.upper()]


def load_classwise_inputs(
    benchmark: str, gt_root: str | Path, tracker_dir: str | Path,
    sequences: list[str] | None = None,
) -> tuple[list[ClassSequenceInput], list[str], ClasswiseRules]:
    """`harness score`'s inputs for class-wise scoring: each gt sequence (with its ignored
    regions) and `<tracker_dir>/<SEQ>.txt` read with its class column; the sequences only the
    server can score; the benchmark's class-wise rules."""
    gts, server_only = gt_sequences(benchmark, gt_root, tracker_dir, sequences)
    rules = classwise_rules_for(benchmark)
    inputs = [ClassSequenceInput(
        name, seq.gt, read_tracker_file(tracker_file(tracker_dir, name), benchmark,
                                        seq.info.length, classes=True),
        seq.ignored, seq.info.length) for name, seq in gts.items()]
    return inputs, server_only, rules
