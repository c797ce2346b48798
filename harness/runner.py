"""Run a tracker over sequences: detections in, MOTChallenge outputs and timings out.

FPS is tracker-only (conventions.md, "Timing"): frames divided by the time spent in the
tracker's four stages, measured inside `RoadTrack.update` with `perf_counter_ns`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from roadtrack.datasets.boxes import Boxes
from roadtrack.trackers.agents import agent_types
from roadtrack.trackers.tracker import STAGES, RoadTrack


@dataclass(frozen=True)
class RunResult:
    name: str
    outputs: Boxes
    frames: int
    stage_ns: dict[str, np.ndarray]  # per stage, per frame
    detections_per_frame: float

    @property
    def frame_ns(self) -> np.ndarray:
        return sum(self.stage_ns[s] for s in STAGES)

    @property
    def fps(self) -> float:
        total = float(self.frame_ns.sum())
        return self.frames / (total / 1e9) if total > 0 else float("inf")


def run_sequence(tracker: RoadTrack, name: str, detections: Boxes, length: int,
                 features: np.ndarray | None = None) -> RunResult:
    """Track frames 1..length; the tracker is reset first. `features` (n, d), aligned with the
    detections, feed the appearance term; frames whose features are missing (NaN) go without."""
    tracker.reset()
    offsets = detections.frame_offsets(length)
    types = agent_types(detections.cls, detections.xywh)
    frames, ids, boxes = [], [], []
    for f in range(1, length + 1):
        a, b = offsets[f], offsets[f + 1]
        frame_features = None
        if features is not None and b > a and not np.isnan(features[a:b]).any():
            frame_features = features[a:b]
        out_ids, out_boxes = tracker.update(detections.xywh[a:b], detections.conf[a:b],
                                            types[a:b], frame_features)
        frames.append(np.full(len(out_ids), f))
        ids.append(out_ids)
        boxes.append(out_boxes)
    outputs = Boxes.sorted_by_frame(
        frame=np.concatenate(frames).astype(np.int64), id=np.concatenate(ids).astype(np.int64),
        xywh=np.vstack(boxes) if boxes else np.zeros((0, 4)),
        conf=np.ones(sum(len(i) for i in ids)),
    )
    stage_ns = {s: np.asarray(tracker.timings[s], np.int64) for s in STAGES}
    return RunResult(name, outputs, length, stage_ns, len(detections) / max(length, 1))
