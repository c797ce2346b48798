"""`harness run` and `harness bench`: one motion model on one dataset, end to end.

dataset -> detections -> tracker(motion) -> MOTChallenge outputs -> scorer -> table with FPS.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.registry import get_dataset
from roadtrack.datasets.sequence import Sequence
from roadtrack.trackers.motion import get_motion_model
from roadtrack.trackers.tracker import STAGES, RoadTrack, TrackerConfig

from .detection.base import DETECTORS, Detector, Embedder
from .detection.cache import StageCache
from .detection.stage import StageResult, detect, embed, make_detector, make_embedder, parse_spec
from .runner import RunResult, run_sequence
from .scoring import Scores, SequenceInput, score
from .submission import write_outputs, write_submission

GT_NOISE = "gt-noise"


def default_detections(seq: Sequence) -> str:
    """Public detections where the dataset has them, else simulated from gt (TRAF)."""
    return "public" if seq.det_files() else GT_NOISE


def detector_for(spec: str, seed: int = 0, weights: str | None = None) -> Detector:
    """The source `spec` names, seeded where it takes a seed."""
    name, _ = parse_spec(spec)
    accepts = inspect.signature(DETECTORS[name]).parameters
    return make_detector(spec, weights=weights, **({"seed": seed} if "seed" in accepts else {}))


def caption(detector: Detector) -> str:
    """How a table names its detections, e.g. 'gt-noise maskrcnn-like seed 0'."""
    describe = getattr(detector, "describe", None)
    return describe() if describe else detector.name


def load_detections(seq: Sequence, detector: Detector, min_score: float | None,
                    cache: StageCache | None = None, embedder: Embedder | None = None
                    ) -> tuple[Boxes, np.ndarray | None, StageResult]:
    """Detections (and appearance features) of one sequence, through the stage cache."""
    result = detect(seq, detector, cache)
    boxes = result.detections
    features = embed(seq, result, embedder, cache)[0] if embedder is not None else None
    if min_score is not None:
        keep = boxes.conf >= min_score
        boxes = boxes.select(keep)
        features = None if features is None else features[keep]
    return boxes, features, result


@dataclass
class RunReport:
    motion: str
    dataset: str
    scores: Scores
    results: list[RunResult] = field(default_factory=list)
    server_only: list[str] = field(default_factory=list)
    outputs_dir: Path | None = None
    detections: str = ""  # caption: which detections every number used
    detection_params: dict = field(default_factory=dict)  # the source's full fingerprint

    def fps(self) -> dict[str, float]:
        out = {r.name: r.fps for r in self.results}
        frames = sum(r.frames for r in self.results)
        total = sum(float(r.frame_ns.sum()) for r in self.results)
        out["combined"] = frames / (total / 1e9) if total else float("inf")
        return out


def make_tracker(motion: str, motion_params: dict[str, Any] | None = None,
                 tracker_params: dict[str, Any] | None = None) -> RoadTrack:
    for key, value in {**(motion_params or {}), **(tracker_params or {})}.items():
        if isinstance(value, list):
            raise ValueError(f"{key}: {value} is a parameter grid; grids expand in "
                             "harness run --config (one variant per point)")
    try:
        config = TrackerConfig(**(tracker_params or {}))
    except TypeError as exc:
        raise ValueError(f"tracker parameters: {exc}") from None
    return RoadTrack(get_motion_model(motion, **(motion_params or {})), config)


def run_dataset(
    dataset: str, root: Path, motion: str, *, sequences: list[str] | None = None,
    split: str = "train", detections: str | None = None, min_score: float | None = None,
    motion_params: dict[str, Any] | None = None, tracker_params: dict[str, Any] | None = None,
    out: Path | None = None, fps: float | None = None, seed: int = 0,
    cache: StageCache | None = None, weights: str | None = None, embedder: str | None = None,
) -> RunReport:
    ds = get_dataset(dataset)
    names = sequences or ds.sequences(root, split)
    tracker = make_tracker(motion, motion_params, tracker_params)
    report = RunReport(motion, ds.name, Scores())
    inputs, outputs, test_outputs = [], {}, {}
    rules = None
    detectors: dict[str, Detector] = {}  # one per spec: the default may differ by sequence
    features_from = make_embedder(embedder) if embedder else None
    for name in names:
        seq = ds.load(root, name, split, fps=fps)
        rules = seq.rules
        if seq.gt is None and not seq.det_files():
            report.server_only.append(name)  # nothing to track, nothing to score
            continue
        spec = detections or default_detections(seq)
        if spec not in detectors:
            detectors[spec] = detector_for(spec, seed, weights)
        dets, features, stage = load_detections(seq, detectors[spec], min_score, cache,
                                                features_from)
        report.detections = caption(detectors[spec])
        report.detection_params = stage.key["source"]
        result = run_sequence(tracker, name, dets, seq.info.length, features)
        report.results.append(result)
        if seq.server_only:
            report.server_only.append(name)
            test_outputs[name] = result.outputs
        else:
            outputs[name] = result.outputs
            inputs.append(SequenceInput(name, seq.gt, result.outputs, seq.info.length))
    bench = ds.name.upper()
    if out is not None:
        if outputs:
            report.outputs_dir = write_outputs(outputs, out, bench, split, f"roadtrack-{motion}")
        if test_outputs:
            write_submission(test_outputs, out, bench, "test", f"roadtrack-{motion}")
    if inputs:
        report.scores = score(inputs, rules)
    report.scores.server_only = report.server_only
    return report


def bench_dataset(
    dataset: str, root: Path, motions: list[str], *, sequences: list[str] | None = None,
    detections: str | None = None, min_score: float | None = None, repeats: int = 3,
    tracker_params: dict[str, Any] | None = None,
) -> list[dict]:
    """Tracker-only timing per motion model: warm-up, then `repeats` runs, median FPS."""
    ds = get_dataset(dataset)
    names = sequences or ds.sequences(root, "train")
    loaded = []
    for name in names:
        seq = ds.load(root, name, "train")
        if seq.gt is None and not seq.det_files():
            continue
        source = detector_for(detections or default_detections(seq))
        loaded.append((seq, load_detections(seq, source, min_score)[0]))
    out = []
    for motion in motions:
        tracker = make_tracker(motion, None, tracker_params)
        for seq, dets in loaded[:1]:
            run_sequence(tracker, seq.name, dets, seq.info.length)  # warm-up (numba, caches)
        runs = []
        for _ in range(repeats):
            results = [run_sequence(tracker, s.name, d, s.info.length) for s, d in loaded]
            frame_ns = np.concatenate([r.frame_ns for r in results])
            stages = {st: np.concatenate([r.stage_ns[st] for r in results]) for st in STAGES}
            runs.append((len(frame_ns) / (frame_ns.sum() / 1e9), frame_ns, stages))
        fps, frame_ns, stages = sorted(runs, key=lambda r: r[0])[len(runs) // 2]
        agents = sum(len(d) for _, d in loaded) / max(len(frame_ns), 1)
        out.append({
            "motion": motion, "dataset": ds.name, "frames": int(len(frame_ns)),
            "agents_per_frame": float(agents), "fps": float(fps),
            "fps_runs": [float(r[0]) for r in runs],
            "latency_ms": {"median": float(np.median(frame_ns) / 1e6),
                           "p95": float(np.percentile(frame_ns, 95) / 1e6)},
            "stages_ms": {st: float(v.mean() / 1e6) for st, v in stages.items()},
        })
    base = next((r for r in out if r["motion"] == "constvel"), None)
    if base:
        for r in out:
            r["fps_ratio_to_constvel"] = r["fps"] / base["fps"]
    return out
