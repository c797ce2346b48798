"""Check a dataset on disk before a long run: what is there, and every problem with it.

A bad file is a problem of its sequence, listed with the others; it never stops the check of
the remaining sequences. Data warnings (inferred meta data, repaired duplicates, missing frames)
are collected as problems too.
"""

from __future__ import annotations

import warnings
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from .boxes import Boxes
from .notices import DataWarning
from .registry import Dataset, get_dataset
from .rules import EvalRules
from .sequence import Sequence, check_sequence_name
from .textio import DataError


@dataclass
class SequenceReport:
    """What one sequence holds. Box and id counts are of the gt the benchmark scores."""

    dataset: str
    split: str
    name: str
    frames: int | None = None
    width: int | None = None
    height: int | None = None
    fps: float | None = None
    gt_boxes: int | None = None  # scored boxes (conf != 0, eval classes)
    gt_ids: int | None = None
    gt_rows: int | None = None  # every gt line, distractors and ignored boxes included
    density_mean: float | None = None  # scored gt boxes per frame
    density_max: int | None = None
    detections: dict[str, int] = field(default_factory=dict)  # det file -> boxes
    images: int = 0  # frames present in img1/ (0: none)
    # Datasets with classes and ignored regions (DETRAC, KITTI); None (and left out of the
    # JSON and the table) for the others.
    classes: dict[str, int] | None = None  # class name -> gt boxes (every gt row)
    ignored_regions: int | None = None  # ignored-region boxes over all frames (DETRAC's
    # regions hold in every frame, so each counts once a frame, as the scorer sees them)
    problems: list[str] = field(default_factory=list)  # what makes it unusable as it is
    notices: list[str] = field(default_factory=list)  # guesses and repairs made (DataWarnings)

    @property
    def ok(self) -> bool:
        """No problem; notices are handled deterministically and do not count."""
        return not self.problems


def scored_gt(gt: Boxes, rules: EvalRules) -> Boxes:
    """The gt boxes a benchmark scores: conf != 0 (if it marks ignores), eval classes only."""
    keep = np.ones(len(gt), bool)
    if rules.drop_zero_marked:
        keep &= gt.conf != 0
    if rules.uses_classes:
        keep &= np.isin(gt.cls, rules.eval_classes)
    return gt.select(keep)


NO_DETECTIONS = "no detections (det/*.txt)"


def _describe_sequence(report: SequenceReport, seq: Sequence, images: int = 0) -> None:
    """Fill `report` from `seq`; `images` counts the frames of a raw-file sequence that has
    them somewhere else (DETRAC, KITTI)."""
    info = seq.info
    report.frames, report.width, report.height, report.fps = (
        info.length,
        info.width,
        info.height,
        info.fps,
    )
    if info.name != seq.name:
        report.problems.append(f"seqinfo.ini names it {info.name!r}, its folder is {seq.name!r}")
    if seq.gt is not None:
        scored = scored_gt(seq.gt, seq.rules)
        per_frame = np.bincount(scored.frame, minlength=info.length + 1)[1:]
        report.gt_rows, report.gt_boxes = len(seq.gt), len(scored)
        report.gt_ids = int(len(np.unique(scored.id)))
        report.density_mean = float(per_frame.mean())
        report.density_max = int(per_frame.max(initial=0))
        if len(scored) == 0:
            report.problems.append("gt has no box that the benchmark scores")
        if seq.classes is not None:
            ids, counts = np.unique(seq.gt.cls, return_counts=True)
            report.classes = {
                _class_name(seq, int(i)): int(n) for i, n in zip(ids, counts, strict=True)
            }
    elif seq.split == "train":
        gt_file = "gt/gt.txt" if seq.folder is not None else seq.path.name
        report.problems.append(f"no {gt_file} on a train split: cannot be scored here")
    if seq.ignored is not None:
        report.ignored_regions = len(seq.ignored)

    if seq.folder is not None:
        det_files = seq.det_files()
        if not det_files:
            report.problems.append(NO_DETECTIONS)
        for name in det_files:
            try:
                report.detections[name] = len(seq.detections(name))
            except DataError as exc:
                report.problems.append(str(exc))
        report.images = len(seq.images)
    else:
        report.images = images
    if 0 < report.images < info.length:
        report.problems.append(f"{info.im_dir}/ has {report.images} of {info.length} frames")


def _class_name(seq: Sequence, class_id: int) -> str:
    try:
        return seq.classes.name_of(class_id)
    except ValueError:
        return str(class_id)


def verify_sequence(
    dataset: Dataset, root: str | Path, name: str, split: str = "train", fps: float | None = None
) -> SequenceReport:
    report = SequenceReport(dataset.name, split, name)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DataWarning)
        try:
            seq = dataset.load(root, name, split, fps=fps)
            images = len(seq.images) if seq.folder is None else 0
            _describe_sequence(report, seq, images)
            report.problems += dataset.check(seq)  # the dataset's own rules (described ones)
        except DataError as exc:
            report.problems.append(str(exc))
    prefix = f"{name}: "  # warnings name their sequence; the report already does
    report.notices = [
        str(w.message).removeprefix(prefix) for w in caught if issubclass(w.category, DataWarning)
    ]
    if not dataset.needs_detections and NO_DETECTIONS in report.problems:
        report.problems.remove(NO_DETECTIONS)
        report.notices.append(f"{NO_DETECTIONS}: runs use simulated ones (gt-noise)")
    for w in caught:  # anything that is not about the data goes on as it came
        if not issubclass(w.category, DataWarning):
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return report


def verify(
    root: str | Path,
    dataset: str | Dataset,
    split: str = "train",
    sequences: list[str] | None = None,
    fps: float | None = None,
) -> list[SequenceReport]:
    """Report every sequence of `dataset` under `root` (or the named ones), problems included.

    A missing dataset folder raises DataError (nothing to verify); anything wrong inside one
    sequence is recorded in its report. `fps` overrides the frame rate (TRAF files have none).
    """
    ds = get_dataset(dataset, root) if isinstance(dataset, str) else dataset
    for name in sequences or ():
        check_sequence_name(name)  # a path is a bad argument, not a problem of one sequence
    names = list(sequences) if sequences is not None else ds.sequences(root, split)
    reports = [verify_sequence(ds, root, name, split, fps) for name in names]
    if reports:  # problems of them all together (a described dataset's scored classes)
        reports[0].problems += ds.check_all(root, split, names)
    return reports


OPTIONAL_FIELDS = ("classes", "ignored_regions")  # only for datasets that have them


def reports_to_dicts(reports: list[SequenceReport]) -> list[dict]:
    dicts = [asdict(r) for r in reports]
    for d in dicts:
        for key in OPTIONAL_FIELDS:
            if d[key] is None:
                del d[key]
    return dicts


def _cell(value: object, fmt: str = "{}") -> str:
    return "-" if value is None else fmt.format(value)


def format_reports(reports: list[SequenceReport]) -> str:
    """An aligned table, one row a sequence, then every problem and notice, one a line."""
    if not reports:
        return "no sequences"
    rows = [
        {
            "sequence": r.name,
            "split": r.split,
            "frames": _cell(r.frames),
            "size": "-" if r.width is None else f"{r.width}x{r.height}",
            "fps": _cell(r.fps, "{:g}"),
            "gt boxes": _cell(r.gt_boxes),
            "gt ids": _cell(r.gt_ids),
            "boxes/frame": "-"
            if r.density_mean is None
            else f"{r.density_mean:.1f} (max {r.density_max})",
            "detections": " ".join(f"{k}:{v}" for k, v in r.detections.items()) or "-",
            "images": str(r.images) if r.images else "none",
            "problems": str(len(r.problems)),
            "notices": str(len(r.notices)),
        }
        for r in reports
    ]
    if any(r.classes is not None for r in reports):
        for row, r in zip(rows, reports, strict=True):
            row["classes"] = " ".join(f"{k}:{v}" for k, v in (r.classes or {}).items()) or "-"
    if any(r.ignored_regions is not None for r in reports):
        for row, r in zip(rows, reports, strict=True):
            row["ignored"] = _cell(r.ignored_regions)
    table = pd.DataFrame(rows)
    last = ["problems", "notices"]  # the new columns go before these
    text = table[[c for c in table.columns if c not in last] + last].to_string(index=False)
    for title, kind in (("Problems", "problems"), ("Notices (handled as described)", "notices")):
        lines = [f"  {r.name}: {p}" for r in reports for p in getattr(r, kind)]
        if lines:
            text += f"\n\n{title}:\n" + "\n".join(lines)
    return text + "\n"
