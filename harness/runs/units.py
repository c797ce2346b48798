"""One unit of a run: track one sequence with one variant, write its outputs and record.

The function a worker runs, whichever executor sends it: everything comes in the `Unit`,
everything goes out through files (the outputs, then the JSON record, written last, whose
presence marks the unit complete) and the returned record.
"""

from __future__ import annotations

import hashlib
import json
import warnings
from functools import lru_cache
from pathlib import Path
from typing import Any

from roadtrack.datasets.atomic import write_text_atomic
from roadtrack.datasets.motfiles import write_results
from roadtrack.datasets.registry import get_dataset
from roadtrack.datasets.sequence import Sequence
from roadtrack.harness.detection.base import Detector, Embedder
from roadtrack.harness.detection.cache import StageCache
from roadtrack.harness.detection.stage import (
    StageResult,
    caption,
    detector_for,
    load_detections,
    make_embedder,
)
from roadtrack.harness.runs.experiments import Unit
from roadtrack.harness.runs.track import Timing, make_tracker, time_passes


@lru_cache(maxsize=16)
def load_sequence(dataset: str, root: str, name: str, split: str, fps: float | None) -> Sequence:
    return get_dataset(dataset).load(root, name, split, fps=fps)


def _quiet_load(unit: Unit) -> Sequence:
    """In a worker: the run already showed this sequence's data notices when it planned."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_sequence(unit.dataset, unit.root, unit.sequence, unit.split, unit.fps)


@lru_cache(maxsize=8)
def _detector(spec: str, seed: int, weights: str | None) -> Detector:
    return detector_for(spec, seed, weights)  # once per process: models load once


@lru_cache(maxsize=4)
def _embedder(name: str) -> Embedder:
    return make_embedder(name)


def file_sha256(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def is_complete(unit: Unit) -> bool:
    """The record exists and the outputs it describes are the ones on disk."""
    record = Path(unit.record)
    if not record.is_file() or not Path(unit.outputs).is_file():
        return False
    try:
        data = json.loads(record.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return data.get("outputs_sha256") == file_sha256(unit.outputs)


def detect_unit(unit: Unit) -> str:
    """Fill the stage cache for a unit's detections (the run's first phase, one per input)."""
    _detections(unit, None)
    return unit.key


def _detections(unit: Unit, min_score: float | None
                ) -> tuple[Sequence, Detector, Any, Any, StageResult]:
    """The unit's sequence and its detections (and features), through the stage cache."""
    seq = _quiet_load(unit)
    cache = StageCache(unit.cache_dir) if unit.cache_dir else None
    detector = _detector(unit.detections, unit.seed, unit.weights)
    dets, features, stage = load_detections(
        seq, detector, min_score, cache, _embedder(unit.embedder) if unit.embedder else None)
    return seq, detector, dets, features, stage


def _record(unit: Unit, timing: Timing, n_dets: int, detector: Detector,
            stage: StageResult) -> dict[str, Any]:
    """Write the median pass's outputs, then the record (last: it marks the unit complete)."""
    write_results(unit.outputs, timing.median.outputs)
    record = {
        "unit": unit.key, "experiment": unit.experiment, "variant": unit.variant,
        "motion": unit.motion, "dataset": unit.dataset, "split": unit.split,
        "sequence": unit.sequence, "detections": n_dets,
        "detections_caption": caption(detector), "detection_params": stage.key["source"],
        "outputs": str(Path(unit.outputs).relative_to(Path(unit.record).parents[1])),
        "outputs_sha256": file_sha256(unit.outputs),
        **timing.summary(),
    }
    write_text_atomic(unit.record, json.dumps(record, indent=1, default=str) + "\n")
    return record


def run_group(group: tuple[Unit, ...]) -> list[dict[str, Any]]:
    """Track one sequence with every variant of its experiment that is due (`time_passes`).

    The variants share the detections (read once) and the same stretch of machine time, so
    the ratios between them (what `regress` judges) hold. Each unit's outputs, then its
    record, are written when its passes are done.
    """
    unit = group[0]
    if any((u.experiment, u.sequence) != (unit.experiment, unit.sequence) for u in group):
        raise ValueError("a group is the units of one experiment on one sequence")
    seq, detector, dets, features, stage = _detections(unit, unit.min_score)
    trackers = [make_tracker(u.motion, u.motion_params, u.tracker_params) for u in group]
    timings = time_passes(trackers, unit.sequence, dets, seq.info.length, features,
                          unit.repeats, [u.key for u in group])
    return [_record(u, t, len(dets), detector, stage)
            for u, t in zip(group, timings, strict=True)]


def groups_of(units: list[Unit]) -> list[tuple[Unit, ...]]:
    """Units by (experiment, sequence), in their first unit's order."""
    out: dict[tuple[str, str], list[Unit]] = {}
    for u in units:
        out.setdefault((u.experiment, u.sequence), []).append(u)
    return [tuple(g) for g in out.values()]
