"""`harness train-motion` and harness/learn/: the torch twin of the numpy forward, the samples
against what `TrackHistory` holds, seeded training, the weights file, the CLI's errors, and
the shipped model.

Everything runs on generated synth sequences (no data root needed): 60-frame density scenes
of about 30 agents, a few epochs each.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from roadtrack.harness.bench.prediction import GtTracks, sequence_tracks
from roadtrack.harness.cli import main
from roadtrack.harness.learn import samples
from roadtrack.harness.learn.data import gt_history
from roadtrack.harness.learn.network import MotionNet, export_arrays, from_arrays
from roadtrack.harness.learn.train import train, train_motion
from roadtrack.trackers.motion import MotionState, get_motion_model
from roadtrack.trackers.motion.history import TrackHistory
from roadtrack.trackers.motion.learned import (
    LAYERS,
    NORMS,
    SHIPPED,
    FeatureConfig,
    features,
    forward,
    load_weights,
)

TRAIN = ["synth-front-30-f60"]
VAL = ["synth-front-30-f60-seed1"]
TEST_PRESETS = ("dense-100", "crowd-300")  # seed 0: the held-out test scenes


def _tracks(name: str) -> GtTracks:
    from roadtrack.datasets import registry

    return sequence_tracks(registry.get_dataset("synth").load("data", name, "train"))


def _random_arrays(rng: np.random.Generator, config: FeatureConfig, hidden: int = 5,
                   head: int = 7) -> dict[str, np.ndarray]:
    own, nbr = config.own_size, config.nbr_size
    shapes = {"nbr_w1": (nbr, hidden), "nbr_b1": (hidden,), "nbr_w2": (hidden, hidden),
              "nbr_b2": (hidden,), "head_w1": (own + 2 * hidden, head), "head_b1": (head,),
              "head_w2": (head, head), "head_b2": (head,), "head_w3": (head, 2),
              "head_b3": (2,)}
    arrays = {k: rng.normal(size=s) for k, s in shapes.items()}
    arrays.update(own_mean=rng.normal(size=own), own_std=rng.uniform(0.5, 2, size=own),
                  nbr_mean=rng.normal(size=nbr), nbr_std=rng.uniform(0.5, 2, size=nbr))
    return arrays


# --- the network --------------------------------------------------------------------------


@pytest.mark.parametrize("neighbours", [8, 1, 0])
def test_torch_module_matches_the_numpy_forward(neighbours: int) -> None:
    rng = np.random.default_rng(3)
    config = FeatureConfig(neighbours=neighbours)
    arrays = _random_arrays(rng, config)
    n = 64
    own = rng.normal(size=(n, config.own_size))
    nbr = rng.normal(size=(n, neighbours, config.nbr_size))
    mask = rng.random((n, neighbours)) < 0.5
    mask[: n // 4] = False  # some agents have no neighbour at all
    mask[n // 4: n // 2] = True
    nbr[~mask] = 0.0  # as `features` leaves them
    expected = forward(arrays, own, nbr, mask)
    net = from_arrays(arrays)
    with torch.no_grad():
        got = net(torch.from_numpy(own), torch.from_numpy(nbr), torch.from_numpy(mask)).numpy()
    assert got.shape == (n, 2)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-6)
    back = export_arrays(net)
    assert set(back) == {*LAYERS, *NORMS}
    for name in (*LAYERS, *NORMS):
        np.testing.assert_array_equal(back[name], arrays[name])


def test_untrained_network_gives_no_correction() -> None:
    config = FeatureConfig()
    torch.manual_seed(0)
    net = MotionNet(config.own_size, config.nbr_size)
    arrays = export_arrays(net)
    assert not arrays["head_w3"].any() and not arrays["head_b3"].any()
    rng = np.random.default_rng(0)
    out = forward(arrays, rng.normal(size=(5, config.own_size)),
                  rng.normal(size=(5, 8, config.nbr_size)), rng.random((5, 8)) < 0.5)
    assert not out.any()


# --- the samples --------------------------------------------------------------------------


def _gappy_tracks() -> GtTracks:
    """Four tracks over 40 frames, moving at constant velocity with a little noise: one
    throughout, one absent at frames 20 and 31, one entering at 25, one last seen at 30."""
    rng = np.random.default_rng(1)
    length, m = 40, 4
    frames = np.arange(length + 1, dtype=np.float64)
    start = np.array([[100, 200], [300, 220], [500, 240], [700, 260]], np.float64)
    velocity = np.array([[2.0, 0.1], [-1.5, 0.3], [0.5, -0.2], [3.0, 0.0]])
    centres = start[None] + frames[:, None, None] * velocity[None]
    centres = centres + rng.normal(scale=0.3, size=centres.shape)
    sizes = np.broadcast_to(np.array([[20, 50], [22, 55], [40, 30], [45, 35]], np.float64),
                            centres.shape).copy()
    absent = np.zeros((length + 1, m), bool)
    absent[0] = True
    absent[[20, 31], 1] = True
    absent[:25, 2] = True
    absent[31:, 3] = True
    centres[absent] = np.nan
    sizes[absent] = np.nan
    return GtTracks("gappy", np.array([3, 7, 11, 20]), centres, sizes,
                    np.array([1, 5, 2, 6], np.int64))


def test_history_matches_what_track_history_holds() -> None:
    tr = _gappy_tracks()
    config = FeatureConfig(history=6, window=8)
    length = config.carry_length
    history = TrackHistory.empty(length)
    seen = {}
    for frame in range(1, tr.length + 1):
        here = np.flatnonzero(tr.present(frame))
        history = history.appended(tr.ids[here], tr.centres[frame, here])
        seen[frame] = history
    for t in (5, 21, 26, 30, 34):
        columns = np.flatnonzero(tr.present(t))
        expected_p, expected_v = seen[t].of(tr.ids[columns])
        got_p, got_v = gt_history(tr, t, columns, length)
        np.testing.assert_array_equal(got_v, expected_v)
        np.testing.assert_array_equal(got_p, expected_p)
    restarted = gt_history(tr, 21, np.array([1]), length)[1][0]  # absent at 20
    assert restarted[-1] and not restarted[:-1].any()

    # the samples at one origin are `features` of the tracker's history, scene at once
    t = 26
    s = samples(tr, config, horizons=(1, 10, 30), stride=1)
    rows = np.flatnonzero(s.origin == t)
    scene = np.flatnonzero(tr.present(t) & tr.present(t - 1))
    assert list(s.track[rows]) == list(tr.ids[scene])
    past, valid = seen[t].of(tr.ids[scene])
    p = tr.centres[t, scene]
    f = features(p, p - tr.centres[t - 1, scene], tr.sizes[t, scene], tr.types[scene], past,
                 valid, config)
    for key in ("own", "nbr", "mask", "base", "heights"):
        np.testing.assert_allclose(getattr(s, key)[rows], f[key], rtol=1e-6, atol=1e-5)
    np.testing.assert_allclose(s.positions[rows], p, rtol=1e-6)
    # targets: the gt at t + k, masked where absent (track 7 at 31) or past the end (t + 30)
    ok = s.target_ok[rows] > 0
    assert ok[:, 0].all() and not ok[:, 2].any()
    assert list(ok[:, 1]) == [True, True, True, False]  # at 36 the last track has left
    np.testing.assert_allclose(s.targets[rows[0], 1], tr.centres[t + 10, scene[0]], rtol=1e-6)
    np.testing.assert_allclose(s.target_h[rows[0], 0], tr.sizes[t + 1, scene[0], 1])


# --- training -----------------------------------------------------------------------------


def _train(tmp_path: Path, out: str, **kwargs):
    args = {"dataset": "synth", "train_names": TRAIN, "val_names": VAL,
            "out": tmp_path / out, "epochs": 3, "data_root": tmp_path / "data",
            "train_dir": tmp_path / "train", "progress": False, "log": None}
    args.update(kwargs)
    return train_motion(**args)


def test_training_is_deterministic_and_never_worse_than_the_baseline(tmp_path: Path) -> None:
    first = _train(tmp_path, "a.npz")
    second = _train(tmp_path, "b.npz")
    assert first["fingerprint"] == second["fingerprint"]
    assert [c["val_loss"] for c in first["curve"]] == [c["val_loss"] for c in second["curve"]]
    assert first["val_loss"] <= first["baseline_val_loss"]
    assert first["curve"][0]["val_loss"] == first["baseline_val_loss"]
    assert first["val_loss_numpy"] == pytest.approx(first["val_loss"], rel=1e-4)
    other = _train(tmp_path, "c.npz", seed=1)
    assert other["fingerprint"] != first["fingerprint"]

    folder = Path(first["folder"])
    assert (folder / "curve.png").stat().st_size > 0
    stored = json.loads((folder / "train.json").read_text())
    assert stored["best_epoch"] == first["best_epoch"] and len(stored["curve"]) >= 2

    weights = load_weights(tmp_path / "a.npz")
    assert weights.fingerprint == first["fingerprint"]
    prov = weights.provenance
    assert set(prov["train_sequences"]) == set(TRAIN)
    assert set(prov["val_sequences"]) == set(VAL)
    assert all(len(v) == 16 for v in prov["train_sequences"].values())
    assert prov["best_epoch"] == first["best_epoch"] and prov["seed"] == 0
    assert "harness train-motion" in prov["command"] and prov["code"]["git_sha"]

    model = get_motion_model("learned", weights=str(tmp_path / "a.npz"))
    tr = _tracks(VAL[0])
    carry = model.initial_carry()
    for frame in range(2, 20):
        here = np.flatnonzero(tr.present(frame) & tr.present(frame - 1))
        p = tr.centres[frame, here]
        state = MotionState(tr.ids[here], p, p - tr.centres[frame - 1, here],
                            tr.sizes[frame, here], tr.types[here])
        v, carry = model.predict(state, carry)
        assert v.shape == (len(here), 2) and np.isfinite(v).all()


def _linear_tracks(m: int = 12, length: int = 60) -> GtTracks:
    """Exactly constant velocities: constvel-fit predicts them without error."""
    rng = np.random.default_rng(5)
    frames = np.arange(length + 1, dtype=np.float64)[:, None, None]
    start = rng.uniform(100, 900, size=(1, m, 2))
    velocity = rng.uniform(-3, 3, size=(1, m, 2))
    centres = start + frames * velocity
    centres[0] = np.nan
    sizes = np.broadcast_to(rng.uniform(20, 60, size=(1, m, 2)), centres.shape).copy()
    sizes[0] = np.nan
    return GtTracks("linear", np.arange(m, dtype=np.int64), centres, sizes,
                    np.full(m, 5, np.int64))


def test_the_untrained_epoch_is_kept_when_training_only_hurts() -> None:
    """On validation tracks that constvel-fit predicts exactly, any correction is worse: the
    kept epoch is 0, the zero correction, and the model is the baseline."""
    result = train([_tracks(TRAIN[0])], [_linear_tracks()], epochs=2, patience=5,
                   progress=False)
    assert result.best_epoch == 0
    assert result.val_loss == result.baseline_val_loss < 1e-4
    assert all(c["val_loss"] > result.val_loss for c in result.curve[1:])
    assert not result.arrays["head_w3"].any() and not result.arrays["head_b3"].any()


def test_zero_correction_predicts_as_constvel_fit(tmp_path: Path) -> None:
    from roadtrack.trackers.motion.learned import save_weights

    config = FeatureConfig()
    torch.manual_seed(0)
    path = tmp_path / "zero.npz"
    save_weights(path, export_arrays(MotionNet(config.own_size, config.nbr_size)), config, {})
    learned = get_motion_model("learned", weights=str(path))
    fit = get_motion_model("constvel-fit", window=config.window)
    tr = _tracks(TRAIN[0])
    c_learned, c_fit = learned.initial_carry(), fit.initial_carry()
    for frame in range(2, 30):
        here = np.flatnonzero(tr.present(frame) & tr.present(frame - 1))
        p = tr.centres[frame, here]
        state = MotionState(tr.ids[here], p, p - tr.centres[frame - 1, here],
                            tr.sizes[frame, here], tr.types[here])
        a, c_learned = learned.predict(state, c_learned)
        b, c_fit = fit.predict(state, c_fit)
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)


# --- the command line ---------------------------------------------------------------------


def _cli(tmp_path: Path, *extra: str) -> list[str]:
    return ["train-motion", "--dataset", "synth", "--data-root", str(tmp_path / "data"),
            "--train-dir", str(tmp_path / "train"), "--out", str(tmp_path / "m.npz"),
            "--no-progress", *extra]


def test_cli_trains_and_writes_the_weights(tmp_path: Path, capsys) -> None:
    code = main(_cli(tmp_path, "--train-sequences", TRAIN[0], "--val-sequences", VAL[0],
                     "--epochs", "2", "--hidden", "8", "--head", "16", "--horizons", "1,10",
                     "--json", str(tmp_path / "r.json")))
    assert code == 0
    out = capsys.readouterr().out
    assert "vs constvel-fit's" in out and "ratio" in out
    result = json.loads((tmp_path / "r.json").read_text())
    assert result["horizons"] == [1, 10] and result["settings"]["hidden"] == 8
    weights = load_weights(tmp_path / "m.npz")
    assert weights.arrays["nbr_w1"].shape[1] == 8
    assert weights.provenance["command"].startswith("harness train-motion --dataset synth")


@pytest.mark.parametrize(("extra", "message"), [
    (["--train-sequences", "sparse-10,synth-front-30-f60", "--val-sequences",
      "synth-front-30-f60"], "in both --train-sequences and --val-sequences"),
    (["--train-sequences", "no-such-scene", "--val-sequences", VAL[0]],
     "'no-such-scene' is not a synth train sequence"),
    (["--train-sequences", TRAIN[0], "--val-sequences", "nope"],
     "--val-sequences: 'nope' is not a synth"),
    (["--train-sequences", TRAIN[0], "--val-sequences", VAL[0], "--horizons", "0,5"],
     "--horizons"),
])
def test_cli_bad_input_exits_2(tmp_path: Path, capsys, extra: list[str], message: str) -> None:
    assert main(_cli(tmp_path, *extra)) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "m.npz").exists() and not (tmp_path / "train").exists()


@pytest.mark.skipif(torch.cuda.is_available(), reason="a CUDA device is there")
def test_cli_cuda_without_a_gpu_exits_2(tmp_path: Path, capsys) -> None:
    assert main(_cli(tmp_path, "--train-sequences", TRAIN[0], "--val-sequences", VAL[0],
                     "--device", "cuda")) == 2
    assert "no CUDA device" in capsys.readouterr().err
    assert not (tmp_path / "train").exists()


def test_cli_bad_numbers_exit_2(tmp_path: Path) -> None:
    with pytest.raises(SystemExit) as exc:
        main(_cli(tmp_path, "--train-sequences", TRAIN[0], "--val-sequences", VAL[0],
                  "--epochs", "-1"))
    assert exc.value.code == 2


# --- the shipped model --------------------------------------------------------------------


def test_shipped_weights_load_and_were_not_fitted_on_the_test_scenes() -> None:
    weights = load_weights(SHIPPED)
    prov = weights.provenance
    assert prov["dataset"] == "synth"
    used = set(prov["train_sequences"]) | set(prov["val_sequences"])
    assert not used & set(TEST_PRESETS), "the held-out test presets must not be trained on"
    assert not set(prov["train_sequences"]) & set(prov["val_sequences"])
    assert prov["val_loss"] <= prov["baseline_val_loss"]
    model = get_motion_model("learned")  # the default: the shipped file
    assert model.weights.fingerprint == weights.fingerprint
    tr = _tracks(VAL[0])
    here = np.flatnonzero(tr.present(10) & tr.present(9))
    p = tr.centres[10, here]
    v, _ = model.predict(MotionState(tr.ids[here], p, p - tr.centres[9, here],
                                     tr.sizes[10, here], tr.types[here]))
    assert v.shape == (len(here), 2) and np.isfinite(v).all()
