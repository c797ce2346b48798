"""Collect a run: metrics.csv and timings.csv from the files its units left.

Numbers come only from those files (outputs are read back to be scored), so an interrupted,
resumed or distributed run scores exactly as one that ran straight through.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pandas as pd

from roadtrack.datasets.textio import DataError
from roadtrack.harness.runs.config import Config
from roadtrack.harness.runs.experiments import Unit, variants
from roadtrack.harness.runs.units import file_sha256, load_sequence, read_record
from roadtrack.harness.scoring.classwise import (
    ClassSequenceInput,
    classwise_rules,
    score_classwise,
)
from roadtrack.harness.scoring.score import (
    COLUMNS,
    COMBINED,
    SequenceInput,
    read_tracker_file,
    score,
)

KEY_COLUMNS = ("experiment", "label", "dataset", "split", "variant", "motion", "params",
               "seed", "detections", "sequence")
METRIC_COLUMNS = (*KEY_COLUMNS, *COLUMNS, "FPS", "agents_per_frame", "FPS_floor")
CLASS_METRIC_COLUMNS = (*KEY_COLUMNS[:-1], "class", "sequence", *COLUMNS)
TIMING_COLUMNS = ("experiment", "dataset", "split", "variant", "motion", "seed", "sequence",
                  "frames", "detections", "agents_per_frame", "fps", "tracker_s", "predict_ms",
                  "cost_ms", "assignment_ms", "update_ms", "latency_median_ms", "latency_p95_ms",
                  "repeats", "fps_floor")


def _record(unit: Unit) -> dict[str, Any]:
    record = read_record(unit)
    if record is None or record["outputs_sha256"] != file_sha256(unit.outputs):
        raise DataError(unit.record, f"{unit.key}: record incomplete or outputs differ from "
                                     "it; rerun with --fresh")
    return record


def _timing_row(unit: Unit, record: dict[str, Any]) -> dict[str, Any]:
    return {
        "experiment": unit.experiment, "dataset": unit.dataset, "split": unit.split,
        "variant": unit.variant, "motion": unit.motion, "seed": unit.seed,
        "sequence": unit.sequence,
        "frames": record["frames"], "detections": record["detections"],
        "agents_per_frame": record["detections"] / max(record["frames"], 1),
        "fps": record["fps"], "tracker_s": record["tracker_s"],
        **{f"{s}_ms": v for s, v in record["stages_ms"].items()},
        "latency_median_ms": record["latency_ms"]["median"],
        "latency_p95_ms": record["latency_ms"]["p95"], "repeats": record["repeats"],
        "fps_floor": record["fps_floor"],
    }


def frame_rate(frames: int, seconds: float) -> float:
    """Frames over tracker seconds: how every combined FPS is formed."""
    return frames / seconds if seconds else float("inf")


def _scored(seqs: dict[str, Any], scored: list[Unit]) -> tuple[Any, Any]:
    """(the main scores, the class-wise scores or None) of one variant and seed.

    A dataset with class-wise rules (datasets/rules.py) and a class map is scored class by
    class as well (ignored regions, distractors, per-class rows, class averages); where its
    rules are `primary` (KITTI, DETRAC, a described dataset), the detection-averaged
    combination over its classes is also the main row, as `harness score` reports it."""
    first = seqs[scored[0].sequence]
    rules = classwise_rules(first)
    with_gt = [u for u in scored if seqs[u.sequence].gt is not None]
    if rules is None:
        inputs = [SequenceInput(u.sequence, seqs[u.sequence].gt, read_tracker_file(
            Path(u.outputs), first.benchmark, u.frames), u.frames) for u in with_gt]
        return (score(inputs, first.rules) if inputs else None), None
    outputs = {u.sequence: read_tracker_file(Path(u.outputs), first.benchmark, u.frames,
                                             classes=True) for u in with_gt}
    if not outputs:
        return None, None
    by_class = score_classwise([ClassSequenceInput(
        u.sequence, seqs[u.sequence].gt, outputs[u.sequence], seqs[u.sequence].ignored,
        u.frames) for u in with_gt], rules)
    if rules.primary:
        return by_class, by_class
    inputs = [SequenceInput(u.sequence, seqs[u.sequence].gt, outputs[u.sequence], u.frames)
              for u in with_gt]
    return score(inputs, first.rules), by_class


def _class_rows(base: dict[str, Any], by_class: Any) -> list[dict[str, Any]]:
    """metrics_by_class.csv rows of one variant and seed: per class, per sequence and
    COMBINED, then the two class averages (COMBINED only)."""
    rows = []
    for name, own in by_class.classes.items():
        rows += [{**base, "class": name, "sequence": seq, **values}
                 for seq, values in own.sequences.items()]
        rows.append({**base, "class": name, "sequence": COMBINED, **own.combined})
    rows += [{**base, "class": name, "sequence": COMBINED, **values}
             for name, values in by_class.class_averages.items()]
    return rows


def collect(config: Config, units: list[Unit], with_scores: bool = True
            ) -> tuple[pd.DataFrame, pd.DataFrame, dict[str, dict[str, Any]], pd.DataFrame]:
    """metrics.csv and timings.csv rows, scored from the output files on disk (without
    scores: timings only, and no metrics row), the unit records they came from (by unit
    key), read once here for whatever reports on the run, and metrics_by_class.csv rows
    (empty where no dataset has classes)."""
    records = {u.key: _record(u) for u in units}
    timings = pd.DataFrame([_timing_row(u, records[u.key]) for u in units],
                           columns=list(TIMING_COLUMNS))
    rows, class_rows = [], []
    groups: dict[tuple[str, str, int], list[Unit]] = {}  # COMBINED is per variant and seed
    for unit in units:
        groups.setdefault((unit.experiment, unit.variant, unit.seed), []).append(unit)
    for (name, variant, seed), own in groups.items():
        scored = [u for u in own if u.split == "train"] if with_scores else []
        seqs = {u.sequence: load_sequence(u.dataset, u.root, u.sequence, u.split, u.fps)
                for u in scored}
        scores, by_class = _scored(seqs, scored) if scored else (None, None)
        if scores is None:
            continue
        exp = config.experiments[name]
        grid = next(v.grid for v in variants(config, exp) if v.name == variant)
        base = {"experiment": name, "label": exp.label, "dataset": exp.dataset,
                "split": exp.split, "variant": variant, "motion": own[0].motion,
                "params": json.dumps(grid, sort_keys=True), "seed": seed,
                "detections": records[own[0].key]["detections_caption"]}
        for u in scored:
            if u.sequence in scores.sequences:
                r = records[u.key]
                rows.append({**base, "sequence": u.sequence, **scores.sequences[u.sequence],
                             "FPS": r["fps"], "agents_per_frame": r["detections"] / r["frames"],
                             "FPS_floor": r["fps_floor"]})
        frames = sum(records[u.key]["frames"] for u in scored)
        rows.append({**base, "sequence": COMBINED, **scores.combined,
                     "FPS": frame_rate(frames, sum(records[u.key]["tracker_s"] for u in scored)),
                     "agents_per_frame": sum(records[u.key]["detections"] for u in scored)
                     / max(frames, 1),
                     "FPS_floor": frame_rate(
                         frames, sum(records[u.key]["tracker_floor_s"] for u in scored))})
        if by_class is not None:
            class_rows += _class_rows(base, by_class)
    return (pd.DataFrame(rows, columns=list(METRIC_COLUMNS)), timings, records,
            pd.DataFrame(class_rows, columns=list(CLASS_METRIC_COLUMNS)))
