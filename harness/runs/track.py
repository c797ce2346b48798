"""Track a sequence, and time trackers on it: the one place either happens.

`track_sequence` is the only function that runs a tracker over a sequence; `time_passes` is
the only timing method (conventions.md, "Timing"): one thread, an untimed warm-up pass per
tracker, then `repeats` rounds in which every tracker makes one timed pass, round-robin, so a
slow spell of the machine falls on all of them alike. FPS is tracker-only: frames divided by
the time spent in the tracker's four stages, measured inside `RoadTrack.update` with
`perf_counter_ns`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from roadtrack.datasets.boxes import Boxes
from roadtrack.harness.runs.threads import pin_threads
from roadtrack.trackers.agents import AgentType, agent_types
from roadtrack.trackers.motion import get_motion_model
from roadtrack.trackers.tracker import STAGES, RoadTrack, TrackerConfig


@dataclass(frozen=True)
class TrackResult:
    """One pass over a sequence: its outputs and per-frame stage times."""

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


def make_tracker(motion: str, motion_params: dict[str, Any] | None = None,
                 tracker_params: dict[str, Any] | None = None) -> RoadTrack:
    """RoadTrack with the named motion model; parameters already resolved (no grids)."""
    for key, value in {**(motion_params or {}), **(tracker_params or {})}.items():
        if isinstance(value, list):
            raise ValueError(f"{key}: {value} is a parameter grid; grids expand into variants "
                             "when a config is planned")
    try:
        config = TrackerConfig(**(tracker_params or {}))
    except TypeError as exc:
        raise ValueError(f"tracker parameters: {exc}") from None
    return RoadTrack(get_motion_model(motion, **(motion_params or {})), config)


def track_sequence(tracker: RoadTrack, name: str, detections: Boxes, length: int,
                   features: np.ndarray | None = None,
                   agent_of: dict[int, AgentType] | None = None) -> TrackResult:
    """Track frames 1..length; the tracker is reset first. `features` (n, d), aligned with the
    detections, feed the appearance term; frames whose features are missing (NaN) go without.
    `agent_of` maps the detections' class ids to agent types (the dataset's class map, where
    the detections carry its classes; None: COCO ids, a torchvision detector's); a detection
    without a class gets the box-shape rule. Outputs carry each track's class in `cls`."""
    tracker.reset()
    offsets = detections.frame_offsets(length)
    types = agent_types(detections.cls, detections.xywh, mapping=agent_of)
    frames, ids, boxes, classes = [], [], [], []
    for f in range(1, length + 1):
        a, b = offsets[f], offsets[f + 1]
        frame_features = None
        if features is not None and b > a and not np.isnan(features[a:b]).any():
            frame_features = features[a:b]
        out_ids, out_boxes = tracker.update(detections.xywh[a:b], detections.conf[a:b],
                                            types[a:b], frame_features, detections.cls[a:b])
        frames.append(np.full(len(out_ids), f))
        ids.append(out_ids)
        boxes.append(out_boxes)
        classes.append(tracker.output_classes)
    outputs = Boxes.sorted_by_frame(
        frame=np.concatenate(frames).astype(np.int64), id=np.concatenate(ids).astype(np.int64),
        xywh=np.vstack(boxes) if boxes else np.zeros((0, 4)),
        conf=np.ones(sum(len(i) for i in ids)),
        cls=np.concatenate(classes).astype(np.int64) if classes else np.zeros(0, np.int64),
    )
    stage_ns = {s: np.asarray(tracker.timings[s], np.int64) for s in STAGES}
    return TrackResult(name, outputs, length, stage_ns, len(detections) / max(length, 1))


@dataclass(frozen=True)
class Timing:
    """A tracker's timed passes over one sequence, summarised one way for every command."""

    passes: tuple[TrackResult, ...]

    @property
    def median(self) -> TrackResult:
        """The median pass by FPS: its outputs, FPS and stage times are the ones reported."""
        return sorted(self.passes, key=lambda r: r.fps)[len(self.passes) // 2]

    @property
    def floor_ns(self) -> np.ndarray:
        """Each frame's fastest pass. Noise only ever adds time, so this is the cleanest
        estimate of the code's own cost: what `harness regress` compares."""
        return np.min(np.stack([r.frame_ns for r in self.passes]), axis=0)

    def summary(self) -> dict[str, Any]:
        """The numbers a unit record, timings.csv and the benchmarks report."""
        median = self.median
        frame_ns, floor_ns = median.frame_ns, self.floor_ns
        return {
            "frames": int(median.frames),
            "fps": float(median.fps), "fps_runs": [float(r.fps) for r in self.passes],
            "fps_floor": float(median.frames / (floor_ns.sum() / 1e9)) if floor_ns.sum()
            else float("inf"),
            "tracker_s": float(frame_ns.sum()) / 1e9,
            "tracker_floor_s": float(floor_ns.sum()) / 1e9,
            "repeats": len(self.passes),
            "latency_ms": {"median": float(np.median(frame_ns)) / 1e6,
                           "p95": float(np.percentile(frame_ns, 95)) / 1e6},
            "stages_ms": {s: float(median.stage_ns[s].mean()) / 1e6 for s in STAGES},
        }


def _same_outputs(a: Boxes, b: Boxes) -> bool:
    return (np.array_equal(a.frame, b.frame) and np.array_equal(a.id, b.id)
            and np.array_equal(a.xywh, b.xywh))


def time_passes(trackers: list[RoadTrack], name: str, detections: Boxes, length: int,
                features: np.ndarray | None = None, repeats: int = 1,
                labels: list[str] | None = None,
                on_done: Callable[[int, Timing], None] | None = None,
                warmup: bool = True,
                agent_of: dict[int, AgentType] | None = None) -> list[Timing]:
    """Time every tracker on the same detections: a warm-up pass each (numba's cached kernels
    load, caches fill), then `repeats` round-robin rounds. Passes of one tracker must give
    identical outputs: the tracker is deterministic, so a difference is a bug. `on_done(i,
    timing)` is called as soon as tracker i's last pass is done (its unit can be saved then,
    so an interrupt loses as little as the round-robin allows). `warmup=False` skips the
    warm-up: for callers that want the outputs, not the times (`harness tune`'s trials).
    `agent_of`: as in `track_sequence`."""
    if repeats < 1:
        raise ValueError(f"repeats must be at least 1, got {repeats}")
    pin_threads()
    for tracker in trackers if warmup else ():
        track_sequence(tracker, name, detections, length, features, agent_of)  # warm-up
    passes: list[list[TrackResult]] = [[] for _ in trackers]
    timings: list[Timing] = []
    for round_ in range(repeats):
        for i, (tracker, own) in enumerate(zip(trackers, passes, strict=True)):
            own.append(track_sequence(tracker, name, detections, length, features, agent_of))
            if round_ == repeats - 1:
                if not all(_same_outputs(own[0].outputs, other.outputs) for other in own[1:]):
                    label = labels[i] if labels else f"{name}, tracker {i}"
                    raise RuntimeError(f"{label}: repeated passes gave different outputs")
                timings.append(Timing(tuple(own)))
                if on_done is not None:
                    on_done(i, timings[-1])
    return timings
