"""Table IV's shape per agent class: for which agents a motion model helps.

One block per scored class of the dataset, then the two class averages (TrackEval's
`cls_comb_cls_av`: the mean of the classes' values; `cls_comb_det_av`: every class's boxes
pooled), each block one COMBINED row per motion variant, from the run's metrics_by_class.csv.
FPS is the variant's (a tracker runs every class at once). Several seeds: mean ± standard
error, marked against the experiment's first variant, as in the paper's tables.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from roadtrack.datasets.atomic import write_text_atomic
from roadtrack.harness.report.tables import (
    FPS_TEXT,
    MOTA_TEXT,
    _first,
    _row,
    _run_order,
    _seeds_notes,
    _to_frame,
    _values,
    markdown_section,
)
from roadtrack.harness.scoring.score import COMBINED

AVERAGES = {"cls_comb_cls_av": "class average", "cls_comb_det_av": "detection average"}


@dataclass
class ClassTable:
    """The per-class table of one experiment: tidy rows and the words that say what they are."""

    experiment: str
    title: str
    caption: str
    frame: pd.DataFrame

    def markdown(self) -> str:
        return markdown_section(self.title, self.caption, self.frame)

    def csv(self) -> str:
        return self.frame.to_csv(index=False, lineterminator="\n")


def class_table(metrics: pd.DataFrame, class_metrics: pd.DataFrame,
                experiment: str) -> ClassTable | None:
    """The experiment's per-class table; None where its dataset has no classes."""
    if class_metrics.empty:
        return None
    rows = class_metrics[(class_metrics["experiment"] == experiment)
                         & (class_metrics["sequence"] == COMBINED)]
    if rows.empty:
        return None
    fps = metrics.loc[(metrics["experiment"] == experiment) & (metrics["sequence"] == COMBINED),
                      ["variant", "seed", "FPS"]]
    rows = rows.merge(fps, on=["variant", "seed"], how="left")
    variants = _run_order(rows)
    out: list[dict[str, object]] = []
    for name in rows["class"].drop_duplicates():
        own = rows[rows["class"] == name]
        present = set(own["variant"])
        out += [_row(AVERAGES.get(str(name), str(name)), v.name, "ours",
                     _values(own, 4, v, COMBINED)) for v in variants if v.variant in present]
    dataset = _first(rows, "dataset").upper()
    classes = [str(c) for c in rows["class"].drop_duplicates() if c not in AVERAGES]
    caption = " ".join([
        f"Each motion model's combined scores on {_first(rows, 'label')} ({dataset}), per "
        f"agent class ({', '.join(classes)}), scored class by class as TrackEval scores KITTI: "
        "per class, tracker boxes of that class against gt of that class; tracker boxes "
        "matched to a distractor class or to ignored gt, and unmatched ones inside an ignored "
        "region, are neither TP nor FP (docs/scoring.md). Class average: the mean of the "
        "classes' values (counts summed); detection average: all classes' boxes pooled. FPS "
        "is the whole tracker's.",
        *_seeds_notes([rows]), MOTA_TEXT, FPS_TEXT,
    ])
    return ClassTable(experiment, f"Per class: motion models on {dataset}", caption,
                      _to_frame(out))


def write_class_table(table: ClassTable, folder: Path) -> list[Path]:
    """folder/classes-<experiment>.md and .csv, each written atomically."""
    stem = Path(folder) / f"classes-{table.experiment}"
    return [write_text_atomic(stem.with_suffix(".md"), table.markdown()),
            write_text_atomic(stem.with_suffix(".csv"), table.csv())]
