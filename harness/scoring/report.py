"""Score tables for people (terminal), spreadsheets (CSV) and tools (JSON)."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from roadtrack.datasets.atomic import write_text_atomic
from roadtrack.harness.scoring.score import COLUMNS, COMBINED, Scores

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
