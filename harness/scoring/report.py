"""Score tables for people (terminal), spreadsheets (CSV) and tools (JSON)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import pandas as pd

from roadtrack.datasets.atomic import write_text_atomic
from roadtrack.harness.scoring.score import COLUMNS, COMBINED, Scores

if TYPE_CHECKING:
    from roadtrack.harness.scoring.classwise import ClasswiseScores

COUNT_COLUMNS = {"MT", "PT", "ML", "FP", "FN", "IDSW", "Frag", "GT_Dets", "GT_IDs"}


EXTRA_COLUMNS = ("FPS",)  # added by `harness run`


def score_frame(scores: Scores, columns: tuple[str, ...] = COLUMNS + EXTRA_COLUMNS
                ) -> pd.DataFrame:
    """One row per sequence plus the combined row; columns in `harness score`'s order."""
    rows = dict(scores.sequences)
    if scores.combined:
        rows[COMBINED] = scores.combined
    frame = pd.DataFrame.from_dict(rows, orient="index")
    frame = frame[[c for c in columns if c in frame.columns]] if len(frame) else frame
    frame.index.name = "sequence"
    return frame


def metric_dict(row: dict) -> dict[str, float | int]:
    """One row of scores (and FPS) as `harness score --json` writes it: counts whole."""
    return {c: int(row[c]) if c in COUNT_COLUMNS else float(row[c])
            for c in (*COLUMNS, *EXTRA_COLUMNS) if c in row}


def format_table(scores: Scores) -> str:
    """Ratios in percent to one decimal (as the MOTChallenge site prints them), counts whole."""
    frame = score_frame(scores)
    text = "no sequence with public ground truth to score" if frame.empty else frame.to_string(
        formatters={
            c: (lambda v: f"{int(v)}") if c in COUNT_COLUMNS | {"FPS"} else (lambda v: f"{v:.1f}")
            for c in frame.columns
        }
    )
    if scores.server_only:
        text += "\nserver only (no public gt, submit to the benchmark): " + ", ".join(
            scores.server_only
        )
    return text


def write_json(scores: Scores, path: str | Path, extra: dict | None = None) -> None:
    payload = scores.to_json() | (extra or {})
    write_text_atomic(path, json.dumps(payload, indent=2, sort_keys=False) + "\n")


def write_csv(scores: Scores, path: str | Path) -> None:
    write_text_atomic(path, score_frame(scores).to_csv(float_format="%.6f"))


def format_classwise(scores: ClasswiseScores) -> str:
    """Every class (detection-averaged, TrackEval's cls_comb_det_av, per sequence), then each
    class, then the two class averages."""
    parts = ["all classes (detection-averaged):", format_table(scores)]
    for name, own in scores.classes.items():
        parts += ["", f"class {name}:", format_table(own)]
    averages = Scores(sequences=dict(scores.class_averages))
    parts += ["", "class averages (TrackEval's cls_comb_cls_av: mean of the classes' values; "
              "cls_comb_det_av: their boxes pooled):", format_table(averages)]
    return "\n".join(parts)


def classwise_frame(scores: ClasswiseScores) -> pd.DataFrame:
    """One table: a `class` column ("all", each class, the averages) before the sequence."""
    frames = [score_frame(scores).assign(**{"class": "all"})]
    frames += [score_frame(own).assign(**{"class": name}) for name, own in scores.classes.items()]
    averages = score_frame(Scores(sequences=dict(scores.class_averages)))
    frames.append(averages.assign(**{"class": list(averages.index)}).rename(
        index=lambda _: COMBINED))
    frame = pd.concat(frames).reset_index().set_index(["class", "sequence"])
    return frame


def write_classwise_csv(scores: ClasswiseScores, path: str | Path) -> None:
    write_text_atomic(path, classwise_frame(scores).to_csv(float_format="%.6f"))
