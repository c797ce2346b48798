"""The history-based motion models (issue 14): `constvel-fit` and `learned`'s numpy inference.

References: numpy's polyfit for the least-squares slope; `constvel-fit` with a window of 2 is
the two-step difference, i.e. constvel on gt; `learned` with a zero correction is
`constvel-fit`; a weights file altered after writing is refused by its fingerprint.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from roadtrack.harness.bench.prediction import (
    errors,
    gt_tracks,
    plan,
    prediction_benchmark,
    rollout,
)
from roadtrack.trackers.motion import MotionState, get_motion_model
from roadtrack.trackers.motion.history import TrackHistory, fitted_velocity
from roadtrack.trackers.motion.learned import (
    LAYERS,
    NORMS,
    FeatureConfig,
    features,
    forward,
    load_weights,
    save_weights,
)
from tests.test_prediction import _boxes


def test_fitted_velocity_is_the_least_squares_slope() -> None:
    rng = np.random.default_rng(0)
    positions = rng.normal(0, 5, (6, 9, 2)) + np.arange(9)[None, :, None] * 2.0
    valid = np.ones((6, 9), bool)
    valid[1, :4] = False  # a younger track: a run ending at the newest
    valid[2, :8] = False  # one point: no slope
    slope, count = fitted_velocity(positions, valid)
    for i in (0, 1, 3):
        t = np.flatnonzero(valid[i])
        for c in range(2):
            assert slope[i, c] == pytest.approx(np.polyfit(t, positions[i, t, c], 1)[0])
    assert count.tolist() == [9, 5, 1, 9, 9, 9] and slope[2].tolist() == [0.0, 0.0]


def test_history_keeps_the_last_frames_by_id_and_restarts_absent_tracks() -> None:
    h = TrackHistory.empty(3)
    h = h.appended(np.array([5, 2]), np.array([[5.0, 0], [2.0, 0]]))
    h = h.appended(np.array([2, 5]), np.array([[2.1, 0], [5.1, 0]]))
    h = h.appended(np.array([2]), np.array([[2.2, 0]]))  # 5 absent: forgotten
    h = h.appended(np.array([5, 2]), np.array([[5.3, 0], [2.3, 0]]))
    pos, valid = h.of(np.array([2, 5, 9]))
    assert pos[0, :, 0].tolist() == [2.1, 2.2, 2.3] and valid[0].all()
    assert valid[1].tolist() == [False, False, True] and pos[1, 2, 0] == 5.3
    assert not valid[2].any()


def _track_plan():
    rng = np.random.default_rng(1)
    length = 80
    points = {i: [(t, 10 * i + 1.5 * t + rng.normal(0, 0.5), 40.0 * i + rng.normal(0, 0.5))
                  for t in range(1, length + 1)] for i in range(6)}
    gt = _boxes(points)
    tracks = [gt_tracks("noisy", gt, length, np.full(len(gt), -1))]
    return tracks, plan(tracks, (1, 10), history=15, stride=5)


def test_constvel_fit_with_two_frames_is_constvel_and_a_longer_window_denoises() -> None:
    tracks, the_plan = _track_plan()
    models = {"constvel": get_motion_model("constvel"),
              "fit2": get_motion_model("constvel-fit", window=2),
              "fit12": get_motion_model("constvel-fit", window=12)}
    err = {name: errors(the_plan, rollout(model, tracks, the_plan))
           for name, model in models.items()}
    names = list(err)
    # true motion is linear: the slope over 12 noisy frames beats the two-step difference,
    # by far at k = 10 (the velocity noise grows with k, the gt's own noise does not)
    for k, bound in ((1, 0.7), (10, 0.25)):
        np.testing.assert_allclose(err[names[1]][k]["px"], err[names[0]][k]["px"], atol=1e-9)
        assert err[names[2]][k]["px"].mean() < bound * err[names[0]][k]["px"].mean()


def test_models_are_compared_with_the_stronger_baseline() -> None:
    """Noisy linear tracks: constvel-fit is the stronger baseline, and the ratio to it is the
    error over *its* error, in every breakdown."""
    tracks, _ = _track_plan()
    rows = prediction_benchmark(tracks, {"rvo": lambda: get_motion_model("rvo")},
                                horizons=(10,), history=15, stride=5)
    by = {r["motion"]: r for r in rows}
    assert by["rvo"]["baseline"] == "constvel-fit"
    assert by["rvo"]["ratio_to_baseline"] == pytest.approx(
        by["rvo"]["error_bh"] / by["constvel-fit"]["error_bh"])
    assert by["rvo"]["free"]["ratio_to_baseline"] is not None


def _arrays(config: FeatureConfig, seed: int, zero_head: bool) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    hidden, head = 16, 24
    shapes = {"nbr_w1": (config.nbr_size, hidden), "nbr_b1": (hidden,),
              "nbr_w2": (hidden, hidden), "nbr_b2": (hidden,),
              "head_w1": (config.own_size + 2 * hidden, head), "head_b1": (head,),
              "head_w2": (head, head), "head_b2": (head,), "head_w3": (head, 2),
              "head_b3": (2,)}
    out = {k: rng.normal(0, 0.2, s) for k, s in shapes.items()}
    if zero_head:
        out["head_w3"][:] = 0.0
        out["head_b3"][:] = 0.0
    out.update(own_mean=np.zeros(config.own_size), own_std=np.ones(config.own_size),
               nbr_mean=np.zeros(config.nbr_size), nbr_std=np.ones(config.nbr_size))
    return out


def _state(rng, n: int) -> MotionState:
    return MotionState(np.arange(n) * 3, rng.uniform(0, 400, (n, 2)), rng.normal(0, 2, (n, 2)),
                       np.column_stack([rng.uniform(10, 40, n), rng.uniform(30, 80, n)]),
                       rng.integers(0, 7, n))


def test_learned_with_a_zero_correction_is_constvel_fit(tmp_path: Path) -> None:
    config = FeatureConfig(history=6, neighbours=4, window=5)
    path = tmp_path / "zero.npz"
    save_weights(path, _arrays(config, 0, zero_head=True), config, {"test": True})
    learned = get_motion_model("learned", weights=str(path))
    fit = get_motion_model("constvel-fit", window=5)
    rng = np.random.default_rng(2)
    state = _state(rng, 30)
    a_carry = b_carry = None
    for _ in range(7):
        a, a_carry = learned.predict(state, a_carry)
        b, b_carry = fit.predict(state, b_carry)
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
        state = MotionState(state.ids, state.positions + a + rng.normal(0, 0.3, (30, 2)), a,
                            state.sizes, state.types)


def test_features_see_neighbours_in_box_heights_and_mask_the_far() -> None:
    config = FeatureConfig(history=3, neighbours=2, radius=2.0, window=2)
    p = np.array([[0.0, 0.0], [50.0, 0.0], [1000.0, 0.0]])
    sizes = np.array([[20.0, 50.0], [20.0, 100.0], [20.0, 50.0]])
    hist = np.repeat(p[:, None], 3, axis=1)
    f = features(p, np.zeros((3, 2)), sizes, np.array([1, 5, 0]), hist,
                 np.ones((3, 3), bool), config)
    assert f["nbr"].shape == (3, 2, config.nbr_size) and f["own"].shape == (3, config.own_size)
    assert f["nbr"][0, 0, :2].tolist() == [1.0, 0.0]  # 50 px right, in agent 0's heights
    assert f["nbr"][0, 0, 4] == pytest.approx(np.log(2.0))  # twice as tall
    assert f["mask"][0].tolist() == [True, False]  # agent 2 is 20 heights away: out of reach
    assert not f["nbr"][0, 1].any()


def test_forward_pools_only_the_masked_in_neighbours() -> None:
    config = FeatureConfig(history=3, neighbours=3)
    w = _arrays(config, 3, zero_head=False)
    rng = np.random.default_rng(4)
    own = rng.normal(size=(2, config.own_size))
    nbr = rng.normal(size=(2, 3, config.nbr_size))
    mask = np.array([[True, False, False], [True, True, True]])
    out = forward(w, own, nbr, mask)
    changed = nbr.copy()
    changed[0, 1:] = 99.0  # masked out: no effect
    np.testing.assert_array_equal(forward(w, own, changed, mask)[0], out[0])
    changed[0, 0] = 99.0
    assert not np.array_equal(forward(w, own, changed, mask)[0], out[0])


def test_weights_files_are_checked(tmp_path: Path) -> None:
    config = FeatureConfig()
    path = tmp_path / "w.npz"
    stamp = save_weights(path, _arrays(config, 5, zero_head=False), config, {"data": "x"})
    loaded = load_weights(path)
    assert loaded.fingerprint == stamp and loaded.provenance == {"data": "x"}
    with np.load(path) as data:
        stored = {k: data[k] for k in data.files}
    stored["head_b3"] = stored["head_b3"] + 1.0  # altered after writing
    np.savez(tmp_path / "altered.npz", **stored)
    with pytest.raises(ValueError, match="fingerprint"):
        load_weights(tmp_path / "altered.npz")
    del stored["nbr_w1"]
    np.savez(tmp_path / "partial.npz", **stored)
    with pytest.raises(ValueError, match="lacks 'nbr_w1'"):
        load_weights(tmp_path / "partial.npz")
    with pytest.raises(ValueError, match="not found"):
        get_motion_model("learned", weights=str(tmp_path / "none.npz"))
    assert set(LAYERS) | set(NORMS) <= set(loaded.arrays)


@pytest.mark.parametrize("weights", ["shipped", "random"])
def test_the_numba_kernel_equals_the_numpy_definition(tmp_path: Path, weights: str) -> None:
    path = None
    if weights == "random":
        config = FeatureConfig(history=5, neighbours=3, radius=4.0, window=4)
        path = tmp_path / "random.npz"
        save_weights(path, _arrays(config, 7, zero_head=False), config, {})
    params = {} if path is None else {"weights": str(path)}
    fast = get_motion_model("learned", **params)
    ref = get_motion_model("learned", use_numba=False, **params)
    rng = np.random.default_rng(8)
    for n in (0, 1, 2, 5, 40, 130):
        state = _state(rng, n)
        fast_carry = ref_carry = None
        for _ in range(6):
            got, fast_carry = fast.predict(state, fast_carry)
            want, ref_carry = ref.predict(state, ref_carry)
            np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)
            drop = rng.random(len(state)) < 0.1  # tracks end: their history goes
            state = MotionState(state.ids[~drop], (state.positions + want)[~drop], want[~drop],
                                state.sizes[~drop], state.types[~drop])


def test_history_kernel_equals_its_numpy_definition() -> None:
    rng = np.random.default_rng(9)
    fast = ref = TrackHistory.empty(4)
    ids = np.arange(30)
    for _ in range(8):
        keep = rng.random(len(ids)) < 0.85
        ids = np.concatenate([ids[keep], rng.integers(100, 10_000, 3)])
        ids = np.unique(ids)[rng.permutation(len(np.unique(ids)))]  # any order, distinct
        p = rng.normal(0, 50, (len(ids), 2))
        fast, f_past, f_valid = fast.extended(ids, p)
        ref, r_past, r_valid = ref.extended(ids, p, use_numba=False)
        for a, b in ((fast.ids, ref.ids), (fast.positions, ref.positions),
                     (fast.valid, ref.valid), (f_past, r_past), (f_valid, r_valid)):
            np.testing.assert_array_equal(a, b)
