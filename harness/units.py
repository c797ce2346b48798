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

import numpy as np

from roadtrack.datasets.atomic import write_text_atomic
from roadtrack.datasets.motfiles import write_results
from roadtrack.datasets.registry import get_dataset
from roadtrack.datasets.sequence import Sequence
from roadtrack.trackers.tracker import STAGES

from .detection.base import Detector, Embedder
from .detection.cache import StageCache
from .detection.stage import make_embedder
from .experiment import caption, detector_for, load_detections, make_tracker
from .plan import Unit
from .runner import RunResult, run_sequence

WARMUP_FRAMES = 30  # untimed frames first: numba's cached kernels load, caches fill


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
    seq = _quiet_load(unit)
    cache = StageCache(unit.cache_dir) if unit.cache_dir else None
    load_detections(seq, _detector(unit.detections, unit.seed, unit.weights), None, cache,
                    _embedder(unit.embedder) if unit.embedder else None)
    return unit.key


def _timed_runs(unit: Unit, tracker: Any, dets: Any, features: Any, length: int
                ) -> list[RunResult]:
    warm = dets.select(dets.frame <= WARMUP_FRAMES)
    run_sequence(tracker, unit.sequence, warm, min(length, WARMUP_FRAMES),
                 None if features is None else features[dets.frame <= WARMUP_FRAMES])
    runs = [run_sequence(tracker, unit.sequence, dets, length, features)
            for _ in range(unit.repeats)]
    first = runs[0].outputs
    for other in runs[1:]:  # the tracker is deterministic: any difference is a bug
        if not (np.array_equal(first.id, other.outputs.id)
                and np.array_equal(first.xywh, other.outputs.xywh)):
            raise RuntimeError(f"{unit.key}: repeated runs gave different outputs")
    return runs


def run_unit(unit: Unit) -> dict[str, Any]:
    """Detect (through the cache), track with warm-up and repeats, write outputs and record."""
    seq = _quiet_load(unit)
    cache = StageCache(unit.cache_dir) if unit.cache_dir else None
    detector = _detector(unit.detections, unit.seed, unit.weights)
    dets, features, stage = load_detections(
        seq, detector, unit.min_score, cache, _embedder(unit.embedder) if unit.embedder else None)
    tracker = make_tracker(unit.motion, unit.motion_params, unit.tracker_params)
    runs = _timed_runs(unit, tracker, dets, features, seq.info.length)
    median = sorted(runs, key=lambda r: r.fps)[len(runs) // 2]
    write_results(unit.outputs, median.outputs)
    frame_ns = median.frame_ns
    record = {
        "unit": unit.key, "experiment": unit.experiment, "variant": unit.variant,
        "motion": unit.motion, "dataset": unit.dataset, "split": unit.split,
        "sequence": unit.sequence, "frames": int(median.frames), "detections": len(dets),
        "detections_caption": caption(detector), "detection_params": stage.key["source"],
        "outputs": str(Path(unit.outputs).relative_to(Path(unit.record).parents[1])),
        "outputs_sha256": file_sha256(unit.outputs),
        "fps": float(median.fps), "fps_runs": [float(r.fps) for r in runs],
        "tracker_s": float(frame_ns.sum()) / 1e9, "repeats": unit.repeats,
        "latency_ms": {"median": float(np.median(frame_ns)) / 1e6,
                       "p95": float(np.percentile(frame_ns, 95)) / 1e6},
        "stages_ms": {s: float(median.stage_ns[s].mean()) / 1e6 for s in STAGES},
    }
    write_text_atomic(unit.record, json.dumps(record, indent=1, default=str) + "\n")
    return record
