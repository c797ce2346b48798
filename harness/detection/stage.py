"""Run the detection and embedding stages of one sequence through the cache.

`--detections NAME[:ARG]` names a source: `public[:FILE]`, `gt-noise[:PRESET]`, `hog`,
`maskrcnn`, or any registered Detector. The cache key holds the dataset, sequence, split, a
fingerprint of the input (the source's `input_fingerprint(seq)`, else the frames' bytes) and
the source's fingerprint (its name, every parameter, its weights file's hash).
"""

from __future__ import annotations

import hashlib
import inspect
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.sequence import Sequence
from roadtrack.harness.detection.base import (
    DETECTORS,
    Detector,
    Embedder,
    get_detector,
    get_embedder,
    image_coverage,
    warn_partial_images,
)
from roadtrack.harness.detection.cache import StageCache, key_hash

# What the text after the colon means, per source.
SPEC_ARGUMENT = {"public": "file", "gt-noise": "preset"}


def parse_spec(spec: str) -> tuple[str, str | None]:
    name, _, arg = spec.partition(":")
    if name not in DETECTORS:
        raise ValueError(f"unknown detection source {name!r}; known: "
                         f"{', '.join(sorted(DETECTORS))} (e.g. public:det_frcnn.txt, "
                         "gt-noise:maskrcnn-like)")
    return name, arg or None


def make_detector(spec: str, weights: str | None = None, **params: Any) -> Detector:
    name, arg = parse_spec(spec)
    if arg is not None:
        if name not in SPEC_ARGUMENT:
            raise ValueError(f"detection source {name!r} takes no ':{arg}'")
        params[SPEC_ARGUMENT[name]] = arg
    if weights is not None:
        params["weights"] = weights
    return get_detector(name, **params)


def frames_fingerprint(seq: Sequence) -> str:
    digest = hashlib.sha256()
    for path in seq.images:
        digest.update(path.name.encode())
        digest.update(hashlib.sha256(path.read_bytes()).digest())
    return digest.hexdigest()


def input_fingerprint(seq: Sequence, detector: Detector) -> str:
    own = getattr(detector, "input_fingerprint", None)
    if own is not None:
        return own(seq)
    return frames_fingerprint(seq)


def detection_key(seq: Sequence, detector: Detector) -> dict[str, Any]:
    return {"dataset": seq.benchmark, "sequence": seq.name, "split": seq.split,
            "input": input_fingerprint(seq, detector), "source": detector.fingerprint()}


def _to_arrays(boxes: Boxes) -> dict[str, np.ndarray]:
    return {"frame": boxes.frame, "xywh": boxes.xywh, "conf": boxes.conf, "cls": boxes.cls}


def _from_arrays(arrays: dict[str, np.ndarray]) -> Boxes:
    n = len(arrays["frame"])
    return Boxes(arrays["frame"].astype(np.int64), np.full(n, -1, np.int64),
                 arrays["xywh"].reshape(-1, 4), arrays["conf"], arrays["cls"].astype(np.int64))


@dataclass(frozen=True)
class StageResult:
    detections: Boxes
    reused: bool
    seconds: float  # time spent computing (0 when read from the cache)
    key: dict[str, Any]


def detect(seq: Sequence, detector: Detector, cache: StageCache | None) -> StageResult:
    key = detection_key(seq, detector)
    start = time.perf_counter()
    if cache is None:
        return StageResult(detector.detect_sequence(seq), False, time.perf_counter() - start, key)
    arrays, reused = cache.get_or_compute(
        "detections", key, lambda: _to_arrays(detector.detect_sequence(seq)))
    seconds = 0.0 if reused else time.perf_counter() - start
    if reused and detector.needs_images:
        # the computing pass warned; a reused entry has the same blind frames, so say it again
        have, length = image_coverage(seq)
        if length is not None and have < length:
            warn_partial_images(seq, f"detector {detector.name!r} (cached)",
                                f"{length - have} frame(s) without detections")
    return StageResult(_from_arrays(arrays), reused, seconds, key)


def embed(seq: Sequence, detections: StageResult, embedder: Embedder,
          cache: StageCache | None) -> tuple[np.ndarray, bool]:
    """Appearance features aligned with the detections; the key chains the detection key."""
    key = {"detections": key_hash(detections.key), "embedder": embedder.fingerprint()}
    if cache is None:
        return embedder.embed_sequence(seq, detections.detections), False
    arrays, reused = cache.get_or_compute(
        "features", key,
        lambda: {"features": embedder.embed_sequence(seq, detections.detections)})
    blind = int(np.isnan(arrays["features"]).any(axis=1).sum()) if arrays["features"].size else 0
    if reused and blind:
        warn_partial_images(seq, f"embedder {embedder.name!r} (cached)",
                            f"{blind} detection(s) without features (NaN)")
    return arrays["features"], reused


def make_embedder(name: str, weights: str | None = None, **params: Any) -> Embedder:
    if weights is not None:
        params["weights"] = weights
    return get_embedder(name, **params)


GT_NOISE = "gt-noise"


def default_detections(seq: Sequence) -> str:
    """Public detections where the dataset has them, else simulated from gt (TRAF, synth)."""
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
