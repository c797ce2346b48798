"""What a trial is scored by: prediction error from gt, or tracking scores.

Both kinds prepare their inputs once (the prediction benchmark's plan; the detections of every
sequence and seed, through the detection stage and its cache) and then score any parameters
on them, so a trial costs only the rollouts or the tracking passes.

* `prediction[:k]` (k default 10): the mean closed-loop prediction error at horizon k, in gt
  box heights (`harness bench --prediction`'s measure, harness/bench/prediction.py); lower is
  better. Motion parameters only: no tracker is involved.
* `MOTA`, `IDF1`, `HOTA`: track every sequence as a plain run does (same detections,
  min_score, tracker thresholds), score them with the harness scorer, COMBINED over the
  sequences, mean over the detection seeds; higher is better.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

TRACKING_METRICS = ("MOTA", "IDF1", "HOTA")
DEFAULT_HORIZON = 10
BASELINE = "constvel"


@dataclass(frozen=True)
class Objective:
    kind: str  # "prediction" or one of TRACKING_METRICS
    horizon: int | None = None  # prediction only

    @property
    def tracking(self) -> bool:
        return self.kind != "prediction"

    @property
    def direction(self) -> str:
        return "maximize" if self.tracking else "minimize"

    @property
    def label(self) -> str:
        """As the command line gives it: prediction:10, MOTA."""
        return f"prediction:{self.horizon}" if not self.tracking else self.kind

    @property
    def slug(self) -> str:
        """In the tune folder's name: prediction10, MOTA."""
        return f"prediction{self.horizon}" if not self.tracking else self.kind

    @property
    def key(self) -> str:
        """The score that is the objective's value."""
        return "error" if not self.tracking else self.kind

    def better(self, a: float, b: float) -> bool:
        return a > b if self.tracking else a < b


def parse_objective(text: str) -> Objective:
    """`prediction`, `prediction:K` (K >= 1), `MOTA`, `IDF1`, `HOTA` (any case)."""
    value = (text or "").strip()
    match = re.fullmatch(r"prediction(?::(.*))?", value, re.IGNORECASE)
    if match:
        if match[1] is None:
            return Objective("prediction", DEFAULT_HORIZON)
        try:
            k = int(match[1])
        except ValueError:
            k = 0
        if k < 1:
            raise ValueError(f"--objective {text}: the horizon k of prediction:k must be a "
                             f"whole number >= 1 (frames ahead), got {match[1]!r}")
        return Objective("prediction", k)
    if value.upper() in TRACKING_METRICS:
        return Objective(value.upper())
    raise ValueError(f"--objective {text!r}: expected prediction[:k] (mean prediction error at "
                     f"horizon k, default {DEFAULT_HORIZON}; lower is better) or one of "
                     f"{', '.join(TRACKING_METRICS)} (higher is better)")


class PredictionData:
    """The sequences' gt trajectories and the plan every model is scored on (built once)."""

    def __init__(self, seqs: Sequence[Any], horizon: int) -> None:
        from roadtrack.harness.bench.prediction import (
            DEFAULT_HISTORY,
            DEFAULT_STRIDE,
            plan,
            sequence_tracks,
        )

        self.names = [s.name for s in seqs]
        self.horizon = horizon
        self.tracks = [sequence_tracks(s) for s in seqs]
        self.plan = plan(self.tracks, (horizon,), DEFAULT_HISTORY, DEFAULT_STRIDE)
        if not len(self.plan.context[horizon]["gt"]):
            raise ValueError(f"{', '.join(self.names)}: no agent has a gt box {horizon} frames "
                             "after an origin (the sequences are too short for this horizon)")
        self._baseline: float | None = None

    def error(self, motion: str, motion_params: Mapping[str, Any]) -> float:
        from roadtrack.harness.bench.prediction import mean_error
        from roadtrack.trackers.motion import get_motion_model

        return mean_error(get_motion_model(motion, **motion_params), self.tracks, self.plan,
                          self.horizon)

    def baseline(self) -> float:
        if self._baseline is None:
            self._baseline = self.error(BASELINE, {})
        return self._baseline

    def scores(self, motion: str, motion_params: Mapping[str, Any],
               tracker_params: Mapping[str, Any] | None = None) -> dict[str, float | None]:
        error = self.error(motion, motion_params)
        base = self.baseline()
        return {"error": error, "ratio_to_constvel": error / base if base > 0 else None}


@dataclass
class TrackingData:
    """The sequences and their detections per seed (loaded once, through the stage cache)."""

    seqs: list[Any]
    specs: dict[str, str]  # sequence -> detection source
    seeds: int
    min_score: float | None
    cache: Any = None  # a StageCache, or None for none
    detections: dict[tuple[str, int], Any] = field(default_factory=dict)
    agent_of: dict[tuple[str, int], Any] = field(default_factory=dict)  # their class -> agent

    def __post_init__(self) -> None:
        from roadtrack.harness.detection.stage import detector_for, load_detections
        from roadtrack.harness.runs.classes import agent_map

        for seq in self.seqs:
            for seed in range(self.seeds):
                detector = detector_for(self.specs[seq.name], seed)
                boxes, _, _ = load_detections(seq, detector, self.min_score, self.cache)
                self.detections[seq.name, seed] = boxes
                self.agent_of[seq.name, seed] = agent_map(seq, detector)

    @property
    def names(self) -> list[str]:
        return [s.name for s in self.seqs]

    def scores(self, motion: str, motion_params: Mapping[str, Any],
               tracker_params: Mapping[str, Any] | None = None) -> dict[str, float | None]:
        """MOTA, IDF1, HOTA (and IDSW) COMBINED over the sequences, mean over the seeds;
        `per_seed` lists the objective metrics of each seed."""
        from roadtrack.harness.runs.track import make_tracker, time_passes
        from roadtrack.harness.scoring.score import SequenceInput, score

        tracker = make_tracker(motion, dict(motion_params), dict(tracker_params or {}))
        per_seed: list[dict[str, float]] = []
        for seed in range(self.seeds):
            inputs = []
            for seq in self.seqs:
                # the one tracking path (runs/track.py), one pass: outputs, not times
                (timing,) = time_passes([tracker], seq.name, self.detections[seq.name, seed],
                                        seq.info.length, warmup=False,
                                        agent_of=self.agent_of[seq.name, seed])
                inputs.append(SequenceInput(seq.name, seq.gt, timing.median.outputs,
                                            seq.info.length))
            combined = score(inputs, self.seqs[0].rules).combined
            per_seed.append({k: float(combined[k]) for k in (*TRACKING_METRICS, "IDSW")})
        out: dict[str, Any] = {k: sum(s[k] for s in per_seed) / len(per_seed)
                               for k in (*TRACKING_METRICS, "IDSW")}
        if self.seeds > 1:
            out["per_seed"] = per_seed
        return out
