"""`harness bench --prediction`: closed-loop prediction error from gt state (issue 13).

The references are closed forms: constant velocity on uniformly accelerated gt errs by
a k (k + 1) / 2 at horizon k; a model that halves its velocity every step, rolled out closed
loop, falls short by |v| (k - sum_j 0.5^j); models with memory see exactly `history` true
frames; the interacting/free and density classes follow their definitions.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from roadtrack.datasets.boxes import Boxes
from roadtrack.harness.bench.prediction import (
    BASELINE,
    GtTracks,
    errors,
    gt_tracks,
    plan,
    prediction_benchmark,
    ratio_se,
    rollout,
    sequence_tracks,
)
from roadtrack.harness.cli import main
from roadtrack.trackers.agents import AgentType
from roadtrack.trackers.motion import get_motion_model
from roadtrack.trackers.motion.base import MotionModel, MotionState


def _boxes(tracks: dict[int, list[tuple[int, float, float]]], w: float = 10.0,
           h: float = 20.0) -> Boxes:
    """gt from {id: [(frame, centre x, centre y), ...]} with one box size."""
    rows = [(f, i, x - w / 2, y - h / 2) for i, points in tracks.items() for f, x, y in points]
    frame, ids, x, y = (np.array(c) for c in zip(*rows, strict=True))
    n = len(frame)
    return Boxes.sorted_by_frame(frame=frame.astype(np.int64), id=ids.astype(np.int64),
                                 xywh=np.column_stack([x, y, np.full(n, w), np.full(n, h)]),
                                 conf=np.ones(n))


def _tracks(tracks: dict[int, list[tuple[int, float, float]]], length: int, **kw: Any
            ) -> GtTracks:
    gt = _boxes(tracks, **kw)
    return gt_tracks("toy", gt, length, np.full(len(gt), -1))


class Halving(MotionModel):
    """Half of the state's velocity: closed loop, speed halves every step."""

    name = "test-halving"

    def predict(self, state: MotionState, carry: Any = None) -> tuple[np.ndarray, Any]:
        return 0.5 * state.velocities, carry


class Recorder(MotionModel):
    """Constant velocity that remembers the frames it saw (len of the carry)."""

    name = "test-recorder"
    first_calls: list[int] = []

    def initial_carry(self) -> list:
        return []

    def predict(self, state: MotionState, carry: Any = None) -> tuple[np.ndarray, Any]:
        Recorder.first_calls.append(len(carry))
        return state.velocities.copy(), carry + [state.positions.copy()]


def test_constvel_error_on_accelerated_gt_is_the_closed_form() -> None:
    a, length = 0.2, 60
    points = {7: [(t, 5 + 1.0 * t + 0.5 * a * t * t, 100.0) for t in range(1, length + 1)]}
    tracks = [_tracks(points, length, h=20.0)]
    rows = prediction_benchmark(tracks, {}, horizons=(1, 5, 10), history=0, stride=1)
    for row in (r for r in rows if r["motion"] == BASELINE):
        k = row["horizon"]
        assert row["motion"] == BASELINE and row["ratio_to_constvel"] == 1.0
        assert row["error_px"] == pytest.approx(a * k * (k + 1) / 2, rel=1e-9)
        assert row["error_bh"] == pytest.approx(a * k * (k + 1) / 2 / 20.0, rel=1e-9)
        assert row["agents"] == length - k - 1  # origins 2 .. length - k


def test_rollout_is_closed_loop() -> None:
    """The model's own velocity is fed back: halving compounds (0.5, 0.25, ...)."""
    length, v = 40, 2.0
    tracks = [_tracks({1: [(t, v * t, 0.0) for t in range(1, length + 1)]}, length)]
    the_plan = plan(tracks, (1, 3, 6), history=0, stride=5)
    err = errors(the_plan, rollout(Halving(), tracks, the_plan))
    for k in (1, 3, 6):
        covered = v * sum(0.5 ** j for j in range(1, k + 1))
        np.testing.assert_allclose(err[k]["px"], v * k - covered, rtol=1e-12)


def test_models_with_memory_see_history_frames_first() -> None:
    length = 51  # origins 9, 19, ..., 49: each has both steps of horizon 2
    tracks = [_tracks({1: [(t, t, 0.0) for t in range(1, length + 1)],
                       2: [(t, t, 50.0) for t in range(1, length + 1)]}, length)]
    the_plan = plan(tracks, (2,), history=7, stride=10)
    Recorder.first_calls = []
    rollout(Recorder(), tracks, the_plan)
    per_origin = 7 + 2  # warm-up frames, then the rollout's steps
    assert len(Recorder.first_calls) == per_origin * len(the_plan.origin)
    assert Recorder.first_calls[7::per_origin] == [7] * len(the_plan.origin)
    assert the_plan.origin[0] == 2 + 7


def test_interacting_free_and_density_classes() -> None:
    """Two agents closing head-on interact; a third far away, moving in parallel, is free."""
    length, h = 30, 20.0
    points = {1: [(t, 10.0 * t, 0.0) for t in range(1, length + 1)],
              2: [(t, 300 - 10.0 * t, 0.0) for t in range(1, length + 1)],
              3: [(t, 10.0 * t, 1000.0) for t in range(1, length + 1)]}
    tracks = [_tracks(points, length, h=h)]
    the_plan = plan(tracks, (5,), history=0, stride=1)
    ctx = the_plan.context[5]
    first = ctx["origin"] == 0  # origin t = 2: agents 1 and 2 are 260 px apart
    track_ids = tracks[0].ids[ctx["track"][first]]
    inter = dict(zip(track_ids.tolist(), ctx["interacting"][first].tolist(), strict=True))
    assert inter == {1: False, 2: False, 3: False}  # 260 px - 100 px closing > one height
    meet = ctx["origin"] == the_plan.origin.tolist().index(13)  # 40 px apart, closing 20/frame
    inter = dict(zip(tracks[0].ids[ctx["track"][meet]].tolist(),
                     ctx["interacting"][meet].tolist(), strict=True))
    assert inter == {1: True, 2: True, 3: False}
    assert ctx["density"][meet].tolist() == [1, 1, 0]  # 40 px < 3 box heights; 1000 px not


def test_every_model_is_scored_on_the_same_samples_and_types_come_from_classes() -> None:
    from roadtrack.datasets.synth.generate import cached_spec, spec_for_name

    seq = cached_spec(spec_for_name("synth-front-30-f60")).sequence(".", "train")
    tracks = [sequence_tracks(seq)]
    assert set(np.unique(tracks[0].types)) <= {int(t) for t in AgentType if t != 0}
    rows = prediction_benchmark(
        tracks, {m: (lambda m=m: get_motion_model(m)) for m in ("simcai", "rvo")},
        horizons=(1, 10), history=5, stride=5)
    assert [r["motion"] for r in rows] == (["constvel"] * 2 + ["constvel-fit"] * 2
                                           + ["simcai"] * 2 + ["rvo"] * 2)
    for k in (1, 10):
        same = {r["agents"] for r in rows if r["horizon"] == k}
        assert len(same) == 1
        for r in rows:
            if r["horizon"] == k:
                assert r["interacting"]["agents"] + r["free"]["agents"] == r["agents"]
                assert sum(g["agents"] for g in r["by_type"].values()) == r["agents"]
                assert sum(g["agents"] for g in r["by_density"].values()) == r["agents"]


def test_ratio_se_is_zero_for_identical_models_and_grows_with_spread() -> None:
    base = np.array([1.0, 2.0, 3.0, 4.0])
    clusters = np.array([0, 0, 1, 1])
    assert ratio_se(base, base, clusters) == 0.0
    assert ratio_se(base * 2, base, clusters) == pytest.approx(0.0)
    noisy = ratio_se(np.array([2.0, 2.0, 3.0, 8.0]), base, clusters)
    assert noisy is not None and noisy > 0
    assert ratio_se(base, base, np.zeros(4)) is None  # one cluster: no spread to measure


def test_bad_horizons_and_strides_are_errors() -> None:
    tracks = [_tracks({1: [(t, t, 0.0) for t in range(1, 10)]}, 9)]
    with pytest.raises(ValueError, match="horizons"):
        plan(tracks, (0, 5))
    with pytest.raises(ValueError, match="stride"):
        plan(tracks, (1,), stride=0)


def test_cli_writes_the_interface_json_and_plot(tmp_path: Path, capsys) -> None:
    out = tmp_path / "pred.json"
    assert main(["bench", "--prediction", "--dataset", "synth", "--sequences",
                 "synth-front-30-f60", "--motion", "rvo,simcai", "--horizons", "1,5",
                 "--history", "5", "--stride", "5", "--motion-param", "simcai.steer=0.5",
                 "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "ratio to constvel" in text and "simcai interacting" in text
    data = json.loads(out.read_text())
    assert out.with_suffix(".png").is_file()
    assert {"results", "fingerprint", "inputs", "horizons"} <= set(data)
    row = next(r for r in data["results"] if r["motion"] == "simcai" and r["horizon"] == 5)
    assert {"motion", "horizon", "error_bh", "error_bh_median", "error_px",
            "ratio_to_constvel", "agents", "by_type", "by_density", "interacting",
            "free"} <= set(row)
    assert [r["motion"] for r in data["results"]][0] == "constvel"


@pytest.mark.parametrize("argv, message", [
    (["--repeats", "3"], "--repeats does not apply to bench --prediction"),
    (["--horizons", "0,5"], "--horizons: whole numbers >= 1"),
    (["--motion", "warp"], "unknown motion model 'warp'"),
    (["--motion-param", "simcai.steer=2"], "steer must be"),
])
def test_cli_refuses_bad_flags(argv: list[str], message: str, capsys) -> None:
    base = ["bench", "--prediction", "--dataset", "synth", "--sequences", "sparse-10"]
    assert main([*base, *argv]) == 2
    assert message in capsys.readouterr().err
