"""Tracker core: the Kalman filter against filterpy, kernels against numpy, the life cycle."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from roadtrack.trackers import kalman, kernels
from roadtrack.trackers.motion import MotionModel, MotionState, get_motion_model
from roadtrack.trackers.tracker import INFEASIBLE, RoadTrack, gated_cost_numpy


def _measurements(rng, n):
    return np.column_stack([rng.uniform(0, 500, (n, 2)), rng.uniform(0.3, 0.6, n),
                            rng.uniform(50, 200, n)])


def test_batched_filter_equals_filterpy_deepsort_filter() -> None:
    """DeepSORT's filter written with filterpy, one object per track, over 25 steps."""
    from filterpy.kalman import KalmanFilter

    rng = np.random.default_rng(0)
    n = 6
    z = _measurements(rng, n)
    mean, cov = kalman.initiate(z)
    refs = []
    for i in range(n):
        kf = KalmanFilter(dim_x=8, dim_z=4)
        kf.F, kf.H = kalman.motion_matrix(), kalman.UPDATE_MATRIX.copy()
        kf.x, kf.P = mean[i].copy(), cov[i].copy()
        refs.append(kf)
    for step in range(25):
        for kf in refs:
            h = kf.x[3]
            p, v = h / 20, h / 160
            kf.Q = np.diag(np.square([p, p, 1e-2, p, v, v, 1e-5, v]))
            kf.predict()
        mean, cov = kalman.predict(mean, cov)
        zz = z + rng.normal(0, 2, (n, 4)) * [1, 1, 0.001, 1] + step * np.array([3, 1, 0, 0.5])
        for i, kf in enumerate(refs):
            p = kf.x[3] / 20
            kf.R = np.diag(np.square([p, p, 1e-1, p]))
            kf.update(zz[i])
        mean, cov = kalman.update(mean, cov, zz)
    for i, kf in enumerate(refs):
        np.testing.assert_allclose(mean[i], kf.x, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(cov[i], kf.P, rtol=1e-9, atol=1e-9)


def test_kernels_equal_numpy_reference() -> None:
    rng = np.random.default_rng(1)
    mean, cov = kalman.initiate(_measurements(rng, 7))
    mean[:, 4:] = rng.normal(0, 2, (7, 4))
    velocity = rng.normal(0, 3, (7, 2))
    for use_velocity in (False, True):
        ref_mean, ref_cov = kalman.predict(mean, cov, velocity if use_velocity else None)
        m, c = mean.copy(), cov.copy()
        kernels.kalman_predict(m, c, velocity, use_velocity, 1.0, kalman.STD_WEIGHT_POSITION,
                               kalman.STD_WEIGHT_VELOCITY)
        np.testing.assert_allclose(m, ref_mean, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(c, ref_cov, rtol=1e-12, atol=1e-12)
    mean, cov = ref_mean, ref_cov
    rows = np.array([0, 3, 5])
    z = _measurements(rng, 3)
    ref_mean, ref_cov = kalman.update(mean[rows], cov[rows], z)
    m, c = mean.copy(), cov.copy()
    kernels.kalman_update(m, c, rows, z, kalman.STD_WEIGHT_POSITION)
    np.testing.assert_allclose(m[rows], ref_mean, rtol=1e-11, atol=1e-9)
    np.testing.assert_allclose(c[rows], ref_cov, rtol=1e-9, atol=1e-9)
    untouched = np.setdiff1d(np.arange(7), rows)
    assert np.array_equal(m[untouched], mean[untouched])

    predicted = kalman.xyah_to_xywh(mean[:, :4])
    boxes = predicted[[0, 2, 4]] + rng.normal(0, 5, (3, 4))
    out = np.empty((7, 3))
    kernels.gated_iou_cost(predicted, boxes, mean[:, 0].copy(), mean[:, 1].copy(),
                           mean[:, 3].copy(), 0.5, INFEASIBLE, out)
    ref = gated_cost_numpy(predicted, mean[:, :2], mean[:, 3], boxes, 0.5)
    np.testing.assert_allclose(out, ref, rtol=1e-12, atol=1e-12)
    assert (ref == INFEASIBLE).any() and (ref < 1).any()


def _walker(frames: int, start=(100.0, 100.0), step=(4.0, 0.0), size=(40.0, 100.0)):
    return [np.array([[start[0] + f * step[0], start[1] + f * step[1], *size]])
            for f in range(frames)]


def _track(tracker: RoadTrack, frames: list[np.ndarray], scores=None):
    out = []
    for k, boxes in enumerate(frames):
        ids, _ = tracker.update(boxes, None if scores is None else scores[k])
        out.append(ids.tolist())
    return out


def test_birth_after_n_init_and_death_after_max_age() -> None:
    tracker = RoadTrack(get_motion_model("constvel"), n_init=3, max_age=5)
    frames = _walker(10) + [np.zeros((0, 4))] * 6 + _walker(3, start=(140.0, 100.0))
    ids = _track(tracker, frames)
    assert ids[:2] == [[], []] and ids[2:10] == [[1]] * 8  # confirmed at its 3rd hit
    assert ids[10:16] == [[]] * 6  # coasting boxes are not output
    assert ids[16:18] == [[], []] and ids[18] == [2]  # deleted after 5 misses: a new track


def test_tentative_track_dies_at_first_miss_and_coasting_option() -> None:
    tracker = RoadTrack(get_motion_model("constvel"), n_init=3, max_age=5)
    frames = _walker(2) + [np.zeros((0, 4))] + _walker(3, start=(112.0, 100.0))
    assert _track(tracker, frames)[-1] == [2]  # the first (tentative) track died
    coasting = RoadTrack(get_motion_model("constvel"), n_init=1, max_age=5, output_coasting=True)
    assert _track(coasting, _walker(3) + [np.zeros((0, 4))] * 2)[-2:] == [[1], [1]]


def test_low_score_detections_continue_tracks_but_never_start_them() -> None:
    tracker = RoadTrack(get_motion_model("constvel"), n_init=1, high_score=0.5)
    frames = _walker(6)
    low = [np.array([0.9])] * 3 + [np.array([0.2])] * 3
    assert _track(tracker, frames, low) == [[1]] * 6
    fresh = RoadTrack(get_motion_model("constvel"), n_init=1, high_score=0.5)
    assert _track(fresh, frames[:2], [np.array([0.2])] * 2) == [[], []]


def test_gate_rejects_far_detections() -> None:
    """A detection that overlaps the prediction a little but lies outside the gate."""
    wide = RoadTrack(get_motion_model("constvel"), n_init=1, gate=5.0, max_cost=0.99)
    narrow = RoadTrack(get_motion_model("constvel"), n_init=1, gate=0.05, max_cost=0.99)
    frames = [np.array([[100.0, 100, 40, 100]]), np.array([[130.0, 100, 40, 100]])]
    assert _track(wide, frames) == [[1], [1]]
    assert _track(narrow, frames) == [[1], [2]]


class _FixedVelocity(MotionModel):
    name = "test-fixed-velocity"

    def predict(self, state: MotionState, carry: Any = None):
        return np.tile([10.0, 0.0], (len(state), 1)), carry


def test_motion_model_drives_the_prediction() -> None:
    """With the model's velocity the prediction leads the filter's (zero at birth)."""
    for use_numba in (True, False):
        tracker = RoadTrack(_FixedVelocity(), n_init=1, use_numba=use_numba)
        tracker.update(np.array([[100.0, 100, 40, 100]]))
        tracker._predict()
        assert tracker.tracks.mean[0, 0] == pytest.approx(130.0)  # centre 120 + 10
        assert tracker.tracks.mean[0, 4] == 10.0


def test_appearance_term_decides_between_equal_overlaps() -> None:
    tracker = RoadTrack(get_motion_model("constvel"), n_init=1, lambda_appearance=0.5,
                        max_cost=0.9)
    a, b = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    tracker.update(np.array([[100.0, 100, 40, 100]]), features=a[None])
    boxes = np.array([[95.0, 100, 40, 100], [105.0, 100, 40, 100]])  # equal IoU either side
    ids, out = tracker.update(boxes, features=np.stack([b, a]))
    assert ids.tolist() == [1, 2]  # the other box starts track 2
    assert out[0, 0] > 100  # track 1 followed the box that looks like it (x = 105)


def test_numba_and_numpy_trackers_agree_on_real_detections(shared_data) -> None:
    from roadtrack.datasets import get_dataset
    from roadtrack.harness.runs.track import track_sequence

    seq = get_dataset("mot15").load(shared_data, "TUD-Stadtmitte")
    dets = seq.detections("det.txt")
    trackers = [RoadTrack(get_motion_model("constvel"), use_numba=flag, high_score=10,
                          iou_buffer=0.1, fuse_score=True) for flag in (True, False)]
    runs = [track_sequence(t, seq.name, dets, seq.info.length) for t in trackers]
    assert np.array_equal(runs[0].outputs.id, runs[1].outputs.id)
    np.testing.assert_allclose(runs[0].outputs.xywh, runs[1].outputs.xywh, atol=1e-9)
    assert len(runs[0].outputs) > 500
