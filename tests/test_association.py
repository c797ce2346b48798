"""Sparse association (trackers/association.py): the same candidates, costs and matches as the
dense path, on random problems, a 2,000-agent crowd and real sequences, bit for bit."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.optimize import linear_sum_assignment

from roadtrack.trackers import association, kernels
from roadtrack.trackers.association import (
    INFEASIBLE,
    SparseCost,
    block_assignment,
    from_dense,
    gated_pairs,
    gated_pairs_numpy,
    sparse_assignment,
)
from roadtrack.trackers.motion import get_motion_model
from roadtrack.trackers.tracker import RoadTrack, TrackerConfig, gated_cost_numpy

SOLVERS = (sparse_assignment, block_assignment)

# -- helpers --------------------------------------------------------------------------------------


def _scene(rng: np.random.Generator, n: int, m: int, spread: float = 400.0
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Tracks (predicted xywh, centres, heights) and detections of mixed sizes, some far off."""
    heights = rng.uniform(5, 120, n)
    heights[: n // 10] *= 8  # a few big boxes: many grid cells each
    predicted = np.column_stack([rng.uniform(0, spread, (n, 2)), heights * 0.4, heights])
    centres = predicted[:, :2] + predicted[:, 2:] / 2
    boxes = np.column_stack([rng.uniform(0, spread, (m, 2)), rng.uniform(2, 60, (m, 2))])
    if m > 2:
        boxes[0, :2] = (-5000.0, 9000.0)  # far outside every gate
    if n > 2:
        centres[1] = (3000.0, -3000.0)  # a track far outside the detections' extent
    return predicted, centres, heights, boxes


def _dense_numba(predicted, centres, heights, boxes, gate) -> np.ndarray:
    out = np.empty((len(predicted), len(boxes)))
    kernels.gated_iou_cost(predicted, boxes, centres[:, 0].copy(), centres[:, 1].copy(),
                           heights.copy(), gate, INFEASIBLE, out)
    return out


def _same(a: SparseCost, b: SparseCost) -> bool:
    return (a.shape == b.shape and np.array_equal(a.rows, b.rows)
            and np.array_equal(a.cols, b.cols)
            and np.array_equal(a.values, b.values, equal_nan=True))


def _dense_matches(cost: np.ndarray) -> tuple[set, float]:
    """Feasible matches and their total cost, from linear_sum_assignment on the dense matrix."""
    if cost.size == 0:
        return set(), 0.0
    r, c = linear_sum_assignment(cost)
    ok = cost[r, c] < INFEASIBLE
    return set(zip(r[ok].tolist(), c[ok].tolist(), strict=True)), float(cost[r, c][ok].sum())


# -- gating ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("gate", [0.5, 3.0, 12.0])
def test_gated_pairs_are_the_dense_feasible_entries_bit_for_bit(seed: int, gate: float) -> None:
    rng = np.random.default_rng(seed)
    n, m = (0, 5, 40, 300, 7, 120)[seed], (4, 0, 60, 250, 1, 400)[seed]
    predicted, centres, heights, boxes = _scene(rng, n, m)
    dense_nb = from_dense(_dense_numba(predicted, centres, heights, boxes, gate))
    dense_np = from_dense(gated_cost_numpy(predicted, centres, heights, boxes, gate))
    assert _same(gated_pairs(predicted, centres, heights, boxes, gate), dense_nb)
    assert _same(gated_pairs_numpy(predicted, centres, heights, boxes, gate), dense_np)
    np.testing.assert_allclose(dense_nb.values, dense_np.values, rtol=0, atol=1e-12)


def test_gating_edge_cases_follow_the_dense_rule() -> None:
    """Zero, negative and infinite heights, a NaN detection, coincident centres, a pair exactly
    on the gate's circle: whatever the dense test says (NaN compares as inside)."""
    predicted = np.array([[0.0, 0.0, 10, 20], [100, 100, 10, 0], [50, 50, 10, -20],
                          [200, 0, 10, np.inf], [300, 300, 10, 20]])
    centres = predicted[:, :2] + np.nan_to_num(predicted[:, 2:] / 2, posinf=0.0)
    heights = predicted[:, 3].copy()
    boxes = np.array([[0.0, 0.0, 10, 20], [100, 100, 10, 0], [55, 55, 10, 20],
                      [np.nan, 5, 10, 20], [1e5, 1e5, 4, 4], [300.0, 300 + 60, 10, 20]])
    for gate in (0.0, 3.0):  # 0 x inf: a NaN radius, inside for every detection
        with np.errstate(invalid="ignore"):
            dense = from_dense(_dense_numba(predicted, centres, heights, boxes, gate))
            assert _same(gated_pairs(predicted, centres, heights, boxes, gate), dense)
            dense = from_dense(gated_cost_numpy(predicted, centres, heights, boxes, gate))
            assert _same(gated_pairs_numpy(predicted, centres, heights, boxes, gate), dense)
    pairs = set(zip(*(a.tolist() for a in (dense.rows, dense.cols)), strict=True))
    assert (4, 5) in pairs  # |offset| = 60 = 3 x 20: on the circle is inside


def test_take_equals_dense_indexing() -> None:
    rng = np.random.default_rng(3)
    cost = np.where(rng.random((30, 25)) < 0.2, rng.uniform(0, 1, (30, 25)), INFEASIBLE)
    sparse = from_dense(cost)
    rows, cols = np.flatnonzero(rng.random(30) < 0.5), np.flatnonzero(rng.random(25) < 0.6)
    assert _same(sparse.take(rows), from_dense(cost[rows]))
    assert _same(sparse.take(rows, cols), from_dense(cost[rows][:, cols]))
    assert _same(sparse.take(None, cols), from_dense(cost[:, cols]))
    assert np.array_equal(sparse.dense(), cost)
    with pytest.raises(ValueError, match="ascending"):
        sparse.take(rows[::-1])


# -- assignment -----------------------------------------------------------------------------------


def _random_cost(seed: int, n: int, m: int, density: float) -> np.ndarray:
    rng = np.random.default_rng(seed)
    feasible = rng.random((n, m)) < density
    return np.where(feasible, rng.uniform(-1.0, 2.0, (n, m)), INFEASIBLE)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(0, 14), m=st.integers(0, 14),
       density=st.floats(0.02, 1.0))
def test_assignment_equals_dense_linear_sum_assignment(seed: int, n: int, m: int,
                                                       density: float) -> None:
    """Random sparse structures, continuous costs (no ties): the same matched set and total."""
    cost = _random_cost(seed, n, m, density)
    want, total = _dense_matches(cost)
    sparse = from_dense(cost)
    for solve in SOLVERS:
        picked = solve(sparse)
        got = set(zip(sparse.rows[picked].tolist(), sparse.cols[picked].tolist(), strict=True))
        assert got == want, solve.__name__
        assert sparse.values[picked].sum() == pytest.approx(total, abs=1e-9)


@pytest.mark.parametrize("shape", [(400, 380), (350, 420)])
def test_assignment_on_one_big_component(shape: tuple[int, int]) -> None:
    """A crowd: every gate overlaps its neighbours', one component of hundreds of nodes, with
    unmatched nodes on both sides; the cardinality is what the dense 1e6 fill maximises."""
    rng = np.random.default_rng(7)
    n, m = shape
    pt, pd = rng.uniform(0, 20, (n, 2)), rng.uniform(0, 20, (m, 2))
    dist = np.hypot(*(pt[:, None, :] - pd[None, :, :]).transpose(2, 0, 1))
    cost = np.where(dist < 1.2, dist + rng.uniform(0, 0.1, dist.shape), INFEASIBLE)
    want, total = _dense_matches(cost)
    sparse = from_dense(cost)
    for solve in SOLVERS:
        picked = solve(sparse)
        got = set(zip(sparse.rows[picked].tolist(), sparse.cols[picked].tolist(), strict=True))
        assert got == want
        assert sparse.values[picked].sum() == pytest.approx(total, abs=1e-9)


def test_cardinality_beats_cost_as_in_the_dense_matrix() -> None:
    """A-X 0.5, A-Y 1.0, B-X 1.0: the dense matrix pays 1e6 for an unmatched row, so it takes
    A-Y and B-X (2.0) over A-X alone; the sparse solvers must do the same."""
    cost = np.array([[0.5, 1.0], [1.0, INFEASIBLE]])
    want, _ = _dense_matches(cost)
    assert want == {(0, 1), (1, 0)}
    for solve in SOLVERS:
        picked = solve(from_dense(cost))
        assert picked.tolist() == [1, 2]


def test_non_finite_costs_are_an_error() -> None:
    bad = SparseCost(np.array([0]), np.array([0]), np.array([np.nan]), (1, 1))
    for solve in SOLVERS:
        with pytest.raises(ValueError, match="invalid numeric"):
            solve(bad)


def test_empty_problems() -> None:
    for shape in ((0, 0), (3, 0), (0, 4), (3, 4)):
        empty = SparseCost(np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0), shape)
        for solve in SOLVERS:
            assert solve(empty).tolist() == []


# -- the tracker, both ways -----------------------------------------------------------------------


def _outputs(tracker: RoadTrack, frames) -> list[tuple[np.ndarray, np.ndarray]]:
    tracker.reset()
    return [tracker.update(*frame) for frame in frames]


def _assert_identical(runs: list[list[tuple[np.ndarray, np.ndarray]]]) -> None:
    first = runs[0]
    for other in runs[1:]:
        assert len(other) == len(first)
        for (ids_a, boxes_a), (ids_b, boxes_b) in zip(first, other, strict=True):
            assert np.array_equal(ids_a, ids_b)
            assert np.array_equal(boxes_a, boxes_b)


def _both_ways(motion: str, frames, numba: bool = True, **params) -> None:
    runs = [_outputs(RoadTrack(get_motion_model(motion), association=path,
                               use_numba=numba, **params), frames)
            for path in ("dense", "sparse")]
    _assert_identical(runs)


def _crowd(n: int, frames: int, seed: int = 0, features: int = 0) -> list[tuple]:
    """n agents at random in a square where each gate holds about a dozen detections; random
    sizes and velocities, 10 % missed, a few false boxes, scores on both sides of 0.5."""
    rng = np.random.default_rng(seed)
    side = 30.0 * np.sqrt(n)
    pos = rng.uniform(0, side, (n, 2))
    vel = rng.normal(0, 1.0, (n, 2))
    size = np.column_stack([rng.uniform(8, 20, n), rng.uniform(18, 45, n)])
    look = rng.normal(0, 1, (n, features))
    out = []
    for f in range(frames):
        centre = pos + f * vel
        keep = rng.random(n) > 0.1
        boxes = np.column_stack([centre - size / 2, size])[keep]
        boxes = boxes + rng.normal(0, 1.5, boxes.shape)
        fp = rng.integers(0, 10)
        fake = np.column_stack([rng.uniform(0, side, (fp, 2)), rng.uniform(8, 40, (fp, 2))])
        boxes = np.vstack([boxes, fake])
        boxes[:, 2:] = np.maximum(boxes[:, 2:], 1.0)
        scores = rng.uniform(0.2, 1.0, len(boxes))
        feats = np.vstack([look[keep], rng.normal(0, 1, (fp, features))])
        feats = feats + rng.normal(0, 0.3, feats.shape)
        out.append((boxes, scores, None, feats if features else None))
    return out


BYTE = dict(high_score=0.5, confirmed_first=True, n_init=2, iou_buffer=0.1, fuse_score=True)


@pytest.mark.slow
def test_dense_and_sparse_trackers_identical_on_a_2000_agent_crowd() -> None:
    frames = _crowd(2000, 12)
    assert sum(len(f[0]) for f in frames) > 12 * 1750
    _both_ways("constvel", frames, **BYTE)
    auto = RoadTrack(get_motion_model("constvel"), **BYTE)  # sparse at this size
    _assert_identical([_outputs(auto, frames), _outputs(RoadTrack(
        get_motion_model("constvel"), association="dense", **BYTE), frames)])
    _both_ways("constvel", frames[:6], numba=False, high_score=0.5, n_init=2)


def test_dense_and_sparse_trackers_identical_with_appearance() -> None:
    frames = _crowd(300, 15, seed=1, features=8)
    for numba in (True, False):
        _both_ways("constvel", frames, numba=numba, lambda_appearance=0.3, max_cost=0.8,
                   **{k: v for k, v in BYTE.items() if k != "fuse_score"})


def test_auto_takes_dense_below_the_threshold_and_sparse_above() -> None:
    from roadtrack.trackers.tracker import DENSE_MAX_PAIRS

    tracker = RoadTrack(get_motion_model("constvel"))
    side = int(np.sqrt(DENSE_MAX_PAIRS))
    assert not tracker._sparse(side, side)
    assert tracker._sparse(side + 1, side + 1)
    assert RoadTrack(get_motion_model("constvel"), association="sparse")._sparse(1, 1)
    assert not RoadTrack(get_motion_model("constvel"), association="dense")._sparse(10**4, 10**4)
    with pytest.raises(ValueError, match="association"):
        TrackerConfig(association="greedy")


def test_sparse_tracker_is_deterministic() -> None:
    frames = _crowd(400, 10, seed=2)
    tracker = RoadTrack(get_motion_model("simcai"), association="sparse", **BYTE)
    _assert_identical([_outputs(tracker, frames), _outputs(tracker, frames)])


def test_scaling_profile_scene_runs_both_ways() -> None:
    from tests.scaling_profile import profile_config, synthetic_scene

    scene = synthetic_scene(150, 12)
    runs = []
    for path in ("dense", "sparse"):
        tracker = RoadTrack(get_motion_model("rvo"), profile_config(association=path))
        runs.append([tracker.update(b, s) for b, s in scene])
        assert all(len(v) == 12 for v in tracker.timings.values())
    _assert_identical(runs)
    assert len(runs[0][-1][0]) > 100


# -- real sequences -------------------------------------------------------------------------------


def _frames(detections, length: int) -> list[tuple]:
    from roadtrack.trackers.agents import agent_types

    offsets = detections.frame_offsets(length)
    types = agent_types(detections.cls, detections.xywh)
    return [(detections.xywh[offsets[f]:offsets[f + 1]], detections.conf[offsets[f]:offsets[f + 1]],
             types[offsets[f]:offsets[f + 1]]) for f in range(1, length + 1)]


MOT17_CONFIGS = [
    dict(min_score=float(np.nextafter(0.1, 1.0)), n_init=1, high_score=0.5, birth_score=0.85),
    dict(min_score=0.1, **BYTE),
]


@pytest.mark.slow
@pytest.mark.parametrize("params", MOT17_CONFIGS)
def test_dense_and_sparse_identical_on_mot17_04(shared_data, params) -> None:
    from roadtrack.datasets.registry import get_dataset

    seq = get_dataset("mot17").load(shared_data, "MOT17-04-FRCNN")
    frames = _frames(seq.detections(), seq.info.length)
    assert max(len(f[0]) for f in frames) > 30
    for motion in ("constvel", "simcai"):
        _both_ways(motion, frames, **params)
    _both_ways("constvel", frames, numba=False, **params)


@pytest.mark.slow
def test_dense_and_sparse_identical_on_traf_gt_noise(shared_data) -> None:
    from roadtrack.datasets.registry import get_dataset
    from roadtrack.harness.detection.gtnoise import GTNoise

    dataset = get_dataset("traf")
    models = {"TRAF29": ("constvel", "simcai"), "TRAF53_1": ("socialforce", "rvo", "simcai")}
    for name, motions in models.items():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            seq = dataset.load(shared_data, name)
        detections = GTNoise("noisy", seed=1).detect_sequence(seq)
        length = max(int(seq.info.length or 0), int(detections.frame.max(initial=0)))
        frames = _frames(detections, length)
        for motion in motions:
            _both_ways(motion, frames, high_score=0.5, birth_score=0.85, n_init=1)


def test_pair_cosine_numba_and_numpy_agree() -> None:
    rng = np.random.default_rng(4)
    a, b = rng.normal(0, 1, (20, 16)), rng.normal(0, 1, (30, 16))
    rows, cols = rng.integers(0, 20, 100), rng.integers(0, 30, 100)
    fast = association.pair_cosine(a, b, rows, cols, True)
    ref = association.pair_cosine(a, b, rows, cols, False)
    np.testing.assert_allclose(fast, ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast, 1 - (a @ b.T)[rows, cols], rtol=0, atol=1e-12)
    # each value depends on its own pair only
    assert np.array_equal(association.pair_cosine(a, b, rows[5:9], cols[5:9], True), fast[5:9])


def test_tracker_cost_is_the_same_both_ways_every_frame() -> None:
    """The tracker's own first-round cost (buffered IoU, fused scores) on its Kalman
    predictions: the dense matrix's feasible entries are the sparse values, frame by frame."""
    frames = _crowd(250, 8, seed=5)
    tracker = RoadTrack(get_motion_model("constvel"), association="sparse", n_init=1)
    config = tracker.config
    for boxes, scores, _, _ in frames:
        tracker.update(boxes, scores)
        for numba in (True, False):
            tracker.config = TrackerConfig(**{**config.__dict__, "use_numba": numba})
            dense = tracker._cost(boxes, None, 0.1, scores, sparse=False)
            sparse = tracker._cost(boxes, None, 0.1, scores, sparse=True)
            assert _same(sparse, from_dense(dense))
        tracker.config = config
    assert len(tracker.tracks) > 200
