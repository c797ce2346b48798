"""The one timing method (runs/track.py): warm-up, round-robin passes, median and floor."""

from __future__ import annotations

import numpy as np
import pytest

from roadtrack.datasets.boxes import Boxes
from roadtrack.harness.runs import track
from roadtrack.harness.runs.track import Timing, TrackResult, make_tracker, time_passes
from roadtrack.trackers.tracker import STAGES


def _detections(frames: int = 6) -> Boxes:
    f = np.repeat(np.arange(1, frames + 1), 2)
    x = np.tile([10.0, 80.0], frames) + f
    return Boxes.sorted_by_frame(frame=f, id=np.full(len(f), -1),
                                 xywh=np.c_[x, np.full(len(f), 20.0), np.full((len(f), 2), 30.0)],
                                 conf=np.full(len(f), 0.9))


def test_passes_are_warm_up_then_round_robin(monkeypatch: pytest.MonkeyPatch) -> None:
    calls = []
    real = track.track_sequence

    def recording(tracker, *args, **kwargs):
        calls.append(tracker)
        return real(tracker, *args, **kwargs)

    monkeypatch.setattr(track, "track_sequence", recording)
    a, b = make_tracker("constvel"), make_tracker("rvo")
    timings = time_passes([a, b], "S", _detections(), 6, repeats=3)
    # one untimed warm-up each, then every round times both before the next round starts
    assert calls == [a, b, a, b, a, b, a, b]
    assert [len(t.passes) for t in timings] == [3, 3]


def test_passes_must_agree(monkeypatch: pytest.MonkeyPatch) -> None:
    real = track.track_sequence
    count = {"n": 0}

    def drifting(tracker, name, dets, length, features=None, agent_of=None):
        result = real(tracker, name, dets, length, features, agent_of)
        count["n"] += 1
        if count["n"] == 3:  # the second timed pass differs from the first
            moved = Boxes(result.outputs.frame, result.outputs.id, result.outputs.xywh + 1.0,
                          result.outputs.conf, result.outputs.cls)
            return TrackResult(result.name, moved, result.frames, result.stage_ns,
                               result.detections_per_frame)
        return result

    monkeypatch.setattr(track, "track_sequence", drifting)
    with pytest.raises(RuntimeError, match="exp/constvel/S: repeated passes gave different"):
        time_passes([make_tracker("constvel")], "S", _detections(), 6, repeats=2,
                    labels=["exp/constvel/S"])


def _pass(ns_per_frame: list[int]) -> TrackResult:
    """A pass whose whole time is in `predict` (the other stages take 0 ns)."""
    stage_ns = {s: np.zeros(len(ns_per_frame), np.int64) for s in STAGES}
    stage_ns["predict"] = np.asarray(ns_per_frame, np.int64)
    return TrackResult("S", Boxes.empty(), len(ns_per_frame), stage_ns, 0.0)


def test_median_pass_and_per_frame_floor() -> None:
    passes = (_pass([4_000_000, 1_000_000]), _pass([1_000_000, 3_000_000]),
              _pass([2_000_000, 2_000_000]))
    summary = Timing(passes).summary()
    # totals 5, 4, 4 ms: sorted by FPS the middle pass is one of the 4 ms ones
    assert summary["tracker_s"] == pytest.approx(0.004)
    assert summary["fps"] == pytest.approx(2 / 0.004)
    # the floor takes frame 1 from pass 2 (1 ms) and frame 2 from pass 1 (1 ms): 2 ms
    assert summary["tracker_floor_s"] == pytest.approx(0.002)
    assert summary["fps_floor"] == pytest.approx(1000.0)
    assert summary["fps_runs"] == pytest.approx([400.0, 500.0, 500.0])
    assert summary["stages_ms"]["predict"] == pytest.approx(2.0)
    assert summary["repeats"] == 3


def test_one_function_tracks_a_sequence() -> None:
    """Every command tracks through runs/track.py: no other module drives a tracker."""
    from pathlib import Path

    harness = Path(track.__file__).parents[1]
    builders = sorted(str(p.relative_to(harness)) for p in harness.rglob("*.py")
                      if "RoadTrack(" in p.read_text())
    assert builders == ["runs/track.py"]
    callers = sorted(str(p.relative_to(harness)) for p in harness.rglob("*.py")
                     if "track_sequence(" in p.read_text())
    assert callers == ["runs/track.py"]
