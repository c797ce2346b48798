"""Detection and embedding stage timing: frames (or crops) per second per batch size and device.

Frames are read once, outside the timing; each batch size gets a warm-up call, then the median
of `repeats` timed passes over every frame (conventions.md, "Timing": stages timed on their own).
"""

from __future__ import annotations

import statistics
import time
from typing import Any

import numpy as np

from roadtrack.datasets.sequence import Sequence
from roadtrack.harness.detection.base import Detector, Embedder


def _frames(seqs: list[Sequence], limit: int) -> list[np.ndarray]:
    import cv2

    images = []
    for seq in seqs:
        for path in seq.images:
            if len(images) >= limit:
                return images
            images.append(cv2.imread(str(path), cv2.IMREAD_COLOR))
    return images


def _device(component: Any) -> str:
    return str(getattr(component, "device", None) or "cpu")


def bench_detector(detector: Detector, seqs: list[Sequence], batch_sizes: list[int],
                   repeats: int = 3, max_frames: int = 16) -> list[dict]:
    images = _frames(seqs, max_frames)
    if not images:
        raise ValueError("no frames to time the detector on (the sequences have no img1/)")
    out = []
    for batch in batch_sizes:
        batches = [images[i:i + batch] for i in range(0, len(images), batch)]
        detector.detect_images(batches[0])  # warm-up
        times = []
        for _ in range(repeats):
            start = time.perf_counter()
            for chunk in batches:
                detector.detect_images(chunk)
            times.append(time.perf_counter() - start)
        seconds = statistics.median(times)
        out.append({"stage": "detection", "component": detector.name, "batch_size": batch,
                    "device": _device(detector), "frames": len(images),
                    "frame_size": list(images[0].shape[1::-1]), "fps": len(images) / seconds})
    return out


def bench_sequences(detector: Detector, seqs: list[Sequence], repeats: int = 3) -> list[dict]:
    """A detector that reads no images (gt-noise, public): whole sequences a pass, the median
    of `repeats` passes after a warm-up one (numba compiles, files reach the OS cache).
    Issue 12's goal: simulating the seven MOT17 sequences takes under 2 s on one core."""
    def one_pass() -> float:
        start = time.perf_counter()
        for seq in seqs:
            detector.detect_sequence(seq)
        return time.perf_counter() - start

    one_pass()
    seconds = statistics.median(one_pass() for _ in range(repeats))
    frames = sum(int(seq.info.length) for seq in seqs)
    return [{"stage": "detection", "component": getattr(detector, "describe",
                                                        lambda: detector.name)(),
             "batch_size": None, "device": "cpu", "sequences": len(seqs), "frames": frames,
             "seconds": seconds, "fps": frames / seconds}]


def bench_embedder(embedder: Embedder, seqs: list[Sequence], repeats: int = 3,
                   max_frames: int = 8) -> list[dict]:
    """Crops per second, on the gt boxes of frames that have images."""
    import cv2

    work = []
    for seq in seqs:
        if seq.gt is None:
            continue
        offsets = seq.gt.frame_offsets(seq.info.length)
        for path in seq.images[:max_frames]:
            f = int(path.stem)
            if f <= seq.info.length:
                work.append((cv2.imread(str(path), cv2.IMREAD_COLOR),
                             seq.gt.xywh[offsets[f]:offsets[f + 1]]))
    if not work:
        raise ValueError("no frames with gt boxes to time the embedder on")
    embedder.embed(*work[0])  # warm-up
    crops = sum(len(b) for _, b in work)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        for image, boxes in work:
            embedder.embed(image, boxes)
        times.append(time.perf_counter() - start)
    return [{"stage": "embedding", "component": embedder.name, "device": _device(embedder),
             "batch_size": getattr(embedder, "batch_size", None), "crops": crops,
             "crops_per_s": crops / statistics.median(times)}]
