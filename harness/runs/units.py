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
from roadtrack.harness.runs.classes import agent_map, dataset_classes, write_outputs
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


# What collect() and the reports read from a record: one missing means the unit is not done.
RECORD_KEYS = ("unit", "frames", "detections", "detections_caption", "detection_params",
               "outputs", "outputs_sha256", "inputs", "fps", "fps_runs", "fps_floor",
               "tracker_s", "tracker_floor_s", "repeats", "latency_ms", "stages_ms")


def read_record(unit: Unit) -> dict[str, Any] | None:
    """The unit's record if it is whole: a JSON object with every key; None otherwise."""
    try:
        data = json.loads(Path(unit.record).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or any(k not in data for k in RECORD_KEYS):
        return None
    return data


def is_complete(unit: Unit) -> bool:
    """The record is whole, was made from the inputs on disk now (their fingerprint), and the
    outputs it describes are the ones on disk. Anything else runs again."""
    if not Path(unit.outputs).is_file():
        return False
    data = read_record(unit)
    return (data is not None and data["inputs"] == unit.inputs
            and data["outputs_sha256"] == file_sha256(unit.outputs))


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


def _record(unit: Unit, timing: Timing, n_dets: int, seq: Sequence, detector: Detector,
            stage: StageResult) -> dict[str, Any]:
    """Write the median pass's outputs, then the record (last: it marks the unit complete)."""
    write_outputs(unit.outputs, dataset_classes(timing.median.outputs, seq, detector), seq)
    record = {
        "unit": unit.key, "experiment": unit.experiment, "variant": unit.variant,
        "motion": unit.motion, "dataset": unit.dataset, "split": unit.split,
        "seed": unit.seed, "sequence": unit.sequence, "detections": n_dets,
        "detections_caption": caption(detector), "detection_params": stage.key["source"],
        "outputs": str(Path(unit.outputs).relative_to(Path(unit.record).parents[1])),
        "outputs_sha256": file_sha256(unit.outputs), "inputs": unit.inputs,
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
    if any((u.experiment, u.seed, u.sequence) != (unit.experiment, unit.seed, unit.sequence)
           for u in group):
        raise ValueError("a group is the units of one experiment, seed and sequence")
    seq, detector, dets, features, stage = _detections(unit, unit.min_score)
    trackers = [make_tracker(u.motion, u.motion_params, u.tracker_params) for u in group]
    records: list[dict[str, Any]] = []

    def save(i: int, timing: Timing) -> None:  # each unit's files as soon as it is done
        records.append(_record(group[i], timing, len(dets), seq, detector, stage))

    time_passes(trackers, unit.sequence, dets, seq.info.length, features, unit.repeats,
                [u.key for u in group], on_done=save, agent_of=agent_map(seq, detector))
    return records


# Variants of one sequence timed together, at most: the round-robin keeps their ratios within
# a group, and a grid of hundreds of variants still saves (and resumes) a group at a time.
GROUP_LIMIT = 8


def groups_of(units: list[Unit], limit: int = GROUP_LIMIT) -> list[tuple[Unit, ...]]:
    """Units by (experiment, seed, sequence), the ones that share detections, in their first
    unit's order, `limit` at most a group."""
    out: dict[tuple[str, int, str], list[Unit]] = {}
    for u in units:
        out.setdefault((u.experiment, u.seed, u.sequence), []).append(u)
    return [tuple(g[i:i + limit]) for g in out.values() for i in range(0, len(g), limit)]
