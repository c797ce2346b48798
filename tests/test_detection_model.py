"""The temporal detection-error model (issue 12): old presets reproduced bit for bit, kernels
against their numpy definitions, fit(simulate(theta)) recovering theta, presets and the CLI."""

from __future__ import annotations

import hashlib
import json
import warnings

import numpy as np
import pytest
import yaml

from roadtrack.datasets import get_dataset
from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.rules import rules_for
from roadtrack.harness.detection import noise_kernels
from roadtrack.harness.detection.fit import FitInput, fit_model, logistic_fit
from roadtrack.harness.detection.gtnoise import GTNoise
from roadtrack.harness.detection.noise_model import (
    FEATURES,
    BetaScores,
    BoxError,
    Clutter,
    MarkovMisses,
    NoiseModel,
    QuantileScores,
    ScatteredFalsePositives,
)
from roadtrack.harness.detection.presets import load_preset, preset_names, write_preset
from roadtrack.harness.detection.simulate import box_scale, simulate, track_order
from roadtrack.harness.detection.statistics import detection_statistics

# sha256[:16] of (frame, xywh, conf, cls) bytes of the detections the original gt-noise
# (commit 0abedc4, before the temporal model) gave; the new code must give the same.
ORIGINAL = {
    ("traf", "TRAF53_5", "maskrcnn-like", 0): "baea247aea208357",
    ("traf", "TRAF53_5", "noisy", 3): "00265212403d5a61",
    ("mot17", "MOT17-09-FRCNN", "maskrcnn-like", 0): "debc20fbafa10896",
    ("mot17", "MOT17-09-FRCNN", "clean", 3): "c1eb6b64ea07f25d",
    ("mot15", "TUD-Campus", "noisy", 0): "751792850e5246a8",
    ("mot15", "TUD-Campus", "maskrcnn-like", 3): "88fe11bc771e8278",
}


def digest(b: Boxes) -> str:
    h = hashlib.sha256()
    for a in (b.frame, b.xywh, b.conf, b.cls):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:16]


@pytest.mark.parametrize("key", sorted(ORIGINAL))
def test_original_presets_reproduce_bit_for_bit(shared_data, key):
    dataset, name, preset, seed = key
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        seq = get_dataset(dataset).load(shared_data, name, "train")
    assert digest(GTNoise(preset, seed).detect_sequence(seq)) == ORIGINAL[key]


def tracks(n_tracks: int, length: int, seed: int = 0, height: float = 150.0) -> Boxes:
    """Boxes of agents walking side by side (no occlusion), all frames 1..length."""
    rng = np.random.default_rng(seed)
    frame = np.repeat(np.arange(1, length + 1), n_tracks)
    ids = np.tile(np.arange(1, n_tracks + 1), length)
    x = ids * 200.0 + rng.normal(0, 1, len(ids)).cumsum() * 0
    xywh = np.column_stack([x, np.full(len(ids), 100.0), np.full(len(ids), height * 0.4),
                            np.full(len(ids), height)])
    return Boxes(frame.astype(np.int64), ids.astype(np.int64), xywh, np.ones(len(ids)),
                 np.ones(len(ids), np.int64), np.ones(len(ids)))


def constant_chain(p_first: float, p_stay: float, p_recover: float) -> MarkovMisses:
    def logit(p: float) -> tuple[float, ...]:
        return (float(np.log(p / (1 - p))),) + (0.0,) * (len(FEATURES) - 1)

    return MarkovMisses(logit(p_first), logit(p_stay), logit(p_recover), (16.0, 1024.0))


def model_with(misses, box=None, clutter=None) -> NoiseModel:
    scores = QuantileScores(((0.5, 1.0),) * 4, (0.1, 0.6))
    return NoiseModel(misses, box or BoxError(), ScatteredFalsePositives(0.0), scores, clutter,
                      visibility="annotated")


def test_kernels_agree_with_numpy():
    rng = np.random.default_rng(4)
    gt = tracks(7, 60)
    gt = gt.select(rng.random(len(gt)) > 0.1)  # gaps: a track's chain restarts
    order, follows = track_order(gt.id, gt.frame, consecutive=True)
    u, p1, p2, p3 = (rng.random(len(gt)) for _ in range(4))
    fast = np.zeros(len(gt), bool)
    noise_kernels.markov_detected(u, order, follows, p1, p2, p3, fast)
    assert np.array_equal(fast, noise_kernels.markov_detected_numpy(u, order, follows, p1, p2,
                                                                    p3))
    eps = rng.normal(size=(len(gt), 4))
    rho = np.array([0.0, 0.3, 0.8, 0.99])
    order, follows = track_order(gt.id, gt.frame, consecutive=False)
    out = np.zeros_like(eps)
    noise_kernels.ar1_errors(eps, order, follows, gt.frame, rho, out)
    ref = noise_kernels.ar1_errors_numpy(eps, order, follows, gt.frame, rho)
    np.testing.assert_allclose(out, ref, rtol=0, atol=1e-12)
    assert np.array_equal(out[:, 0], eps[:, 0])  # rho 0: fresh noise
    model = model_with(constant_chain(0.5, 0.9, 0.2), BoxError(rho=(0.5, 0.5, 0.5, 0.5)))
    a = simulate(model, gt, "s", 0, 60, use_numba=True)
    b = simulate(model, gt, "s", 0, 60, use_numba=False)
    assert np.array_equal(a.frame, b.frame)
    np.testing.assert_allclose(a.xywh, b.xywh, rtol=0, atol=1e-9)


def test_markov_misses_have_the_chains_run_lengths():
    # P(recover) 0.1: miss runs are geometric with mean 10; stationary recall 0.1/(0.1+0.05)
    gt = tracks(40, 500)
    det = simulate(model_with(constant_chain(0.667, 0.95, 0.1)), gt, "runs", 1, 500)
    s = detection_statistics(gt, det, 500, eval_classes=None)
    assert s["recall"] == pytest.approx(2 / 3, abs=0.03)
    # runs cut by the sequence end are shorter; the mean of complete geometric runs is 10
    assert 8.5 < s["mean_miss_run"] < 10.5
    independent = simulate(model_with(constant_chain(0.667, 0.667, 0.667)), gt, "runs", 1, 500)
    s0 = detection_statistics(gt, independent, 500, eval_classes=None)
    assert s0["recall"] == pytest.approx(2 / 3, abs=0.03)
    assert s0["mean_miss_run"] < 1.7  # 1 / (1 - 1/3) = 1.5: the memoryless model's runs


def test_fit_recovers_the_model_it_simulated():
    truth = model_with(constant_chain(0.6, 0.93, 0.08),
                       BoxError(bias=(0.01, -0.02, 0.03, 0.0), sigma=(0.03, 0.02, 0.05, 0.04),
                                rho=(0.7, 0.5, 0.8, 0.3)),
                       Clutter(births=0.2, agent_births=0.0, single=0.6, extra_life=3.0))
    gt = tracks(30, 600, height=160.0)
    det = simulate(truth, gt, "fit", 0, 600, 8000, 2000)
    model, se, summary = fit_model([FitInput("fit", gt, det, 600, rules_for("TRAF"))])
    p_stay = 1 / (1 + np.exp(-model.misses.stay[0]))
    p_recover = 1 / (1 + np.exp(-model.misses.recover[0]))
    assert p_stay == pytest.approx(0.93, abs=0.01)
    assert p_recover == pytest.approx(0.08, abs=0.01)
    assert se["misses"]["stay"][0] > 0
    np.testing.assert_allclose(model.box.bias, truth.box.bias, atol=0.004)
    # one height and full visibility: only the scale at them is identified, not its parts
    scale = box_scale(model.box, np.ones(1), np.array([160.0]))[0]
    np.testing.assert_allclose(scale, truth.box.sigma, rtol=0.08)
    np.testing.assert_allclose(model.box.rho, truth.box.rho, atol=0.05)
    # a background box that happens to overlap an agent is fitted as riding on it
    births = model.clutter.births + model.clutter.agent_births * 30
    assert births == pytest.approx(0.2, rel=0.15)
    assert model.clutter.births > 0.6 * births
    assert model.clutter.single == pytest.approx(0.6, abs=0.06)
    assert model.clutter.extra_life == pytest.approx(3.0, rel=0.2)


def test_logistic_fit_matches_group_frequencies():
    # one binary covariate: the MLE's probabilities are the two groups' frequencies
    x = np.column_stack([np.ones(300), np.repeat([0.0, 1.0], 150)])
    y = np.concatenate([np.arange(150) < 30, np.arange(150) < 120]).astype(float)
    beta, se = logistic_fit(x, y, ridge=0.0)
    assert 1 / (1 + np.exp(-beta[0])) == pytest.approx(0.2, abs=1e-9)
    assert 1 / (1 + np.exp(-beta.sum())) == pytest.approx(0.8, abs=1e-9)
    # the textbook standard error of a logit: sqrt(1/(n p (1 - p)))
    assert se[0] == pytest.approx(np.sqrt(1 / (150 * 0.2 * 0.8)), rel=1e-6)


def test_preset_file_round_trip_and_errors(tmp_path):
    model = model_with(constant_chain(0.5, 0.9, 0.2))
    path = tmp_path / "mine.yaml"
    write_preset(path, "mine", model, {"data": "test"}, {})
    name, back, data = load_preset(str(path))
    assert name == "mine.yaml" and back == model and data["provenance"] == {"data": "test"}
    first = GTNoise(str(path)).fingerprint()
    text = yaml.safe_load(path.read_text())
    text["model"]["box"]["sigma"] = [0.1, 0.1, 0.1, 0.1]
    path.write_text(yaml.safe_dump(text))
    assert GTNoise(str(path)).fingerprint() != first  # the cache key follows the contents
    text["model"]["box"]["rho"] = [1.0, 0, 0, 0]
    path.write_text(yaml.safe_dump(text))
    with pytest.raises(ValueError, match=r"mine.yaml: box.rho must be < 1"):
        GTNoise(str(path))
    text["model"]["box"]["rho"] = [0, 0, 0, 0]
    text["model"]["box"]["colour"] = 3
    path.write_text(yaml.safe_dump(text))
    with pytest.raises(ValueError, match=r"mine.yaml: model.box: unknown key 'colour'"):
        GTNoise(str(path))
    with pytest.raises(ValueError, match="no such gt-noise preset file"):
        GTNoise(str(tmp_path / "absent.yaml"))
    with pytest.raises(ValueError, match="unknown gt-noise preset 'typo'"):
        GTNoise("typo")
    with pytest.raises(ValueError, match="applies to the independent-miss presets"):
        GTNoise("mot17-frcnn", base_miss=0.1)


def test_shipped_presets_load_with_provenance():
    assert {"mot17-frcnn", "mot15-acf", "paper-traf", "maskrcnn-like"} <= set(preset_names())
    for name in ("mot17-frcnn", "mot15-acf", "paper-traf"):
        _, model, data = load_preset(name)
        assert isinstance(model.misses, MarkovMisses) and model.clutter is not None
        assert {"data", "detector", "command", "date"} <= set(data["provenance"])
    assert load_preset("mot17-frcnn")[1].distractors == (2, 7, 8, 12)
    assert load_preset("paper-traf")[1].visibility == "geometric"
    assert isinstance(load_preset("maskrcnn-like")[1].scores, BetaScores)


def test_fitted_preset_reproduces_mot17_held_out_statistics(shared_data):
    """Fit on six MOT17 sequences, simulate the seventh: the issue's detection goals that the
    model meets there (recall, mean IoU within 0.05; median miss run within 1.5x)."""
    ds = get_dataset("mot17")
    fit, test = ["MOT17-04-FRCNN", "MOT17-05-FRCNN", "MOT17-09-FRCNN", "MOT17-10-FRCNN",
                 "MOT17-11-FRCNN", "MOT17-13-FRCNN"], "MOT17-02-FRCNN"

    def inputs(name):
        seq = ds.load(shared_data, name, "train")
        det = seq.detections("det.txt")
        det = det.select(det.conf > 0.1)
        return seq, FitInput(name, seq.gt, det, seq.info.length, rules_for("MOT17"))

    model, _, _ = fit_model([inputs(n)[1] for n in fit])
    seq, real = inputs(test)
    sim = simulate(model, seq.gt, test, 0, seq.info.length, seq.info.width, seq.info.height)
    a = detection_statistics(seq.gt, real.detections, seq.info.length)
    b = detection_statistics(seq.gt, sim, seq.info.length)
    assert abs(a["recall"] - b["recall"]) <= 0.05
    assert abs(a["mean_iou"] - b["mean_iou"]) <= 0.05
    assert max(a["median_miss_run"], b["median_miss_run"]) <= 1.5 * min(
        a["median_miss_run"], b["median_miss_run"])
    # and the memoryless preset is far from it: its misses last a frame or two
    old = GTNoise("maskrcnn-like").detect_sequence(seq)
    assert detection_statistics(seq.gt, old, seq.info.length)["median_miss_run"] <= 2


@pytest.mark.slow
def test_cli_fit_and_validate(shared_data, tmp_path, capsys):
    from roadtrack.harness.cli import main

    out = tmp_path / "p.yaml"
    assert main(["detect", "fit", "--dataset", "mot17", "--detections", "public",
                 "--data-root", str(shared_data), "--sequences",
                 "MOT17-09-FRCNN,MOT17-11-FRCNN", "--out", str(out)]) == 0
    data = yaml.safe_load(out.read_text())
    assert data["provenance"]["sequences"] == ["MOT17-09-FRCNN", "MOT17-11-FRCNN"]
    assert data["provenance"]["min_score"] == pytest.approx(0.1)
    report = tmp_path / "v.json"
    assert main(["detect", "validate", "--dataset", "mot17", "--detections", "public",
                 "--data-root", str(shared_data), "--fit-sequences",
                 "MOT17-09-FRCNN,MOT17-11-FRCNN", "--test-sequences", "MOT17-05-FRCNN",
                 "--seeds", "2", "--motion", "constvel", "--out", str(tmp_path / "v"),
                 "--cache-dir", str(tmp_path / "cache"), "--json", str(report)]) == 0
    result = json.loads(report.read_text())
    row = result["detection"]["MOT17-05-FRCNN"]
    assert row["real"]["recall"] == pytest.approx(0.53, abs=0.01)  # the measurement
    assert row["simulated_se"]["recall"] is not None  # two seeds: an error bar
    cell = result["tracking"]["COMBINED"]["constvel"]
    assert set(cell) == {"real", "simulated", "simulated_se"}
    assert -100 < cell["simulated"]["MOTA"] <= 100
    assert main(["detect", "validate", "--dataset", "mot17", "--detections", "public",
                 "--data-root", str(shared_data), "--fit-sequences", "MOT17-05-FRCNN",
                 "--test-sequences", "MOT17-05-FRCNN", "--no-tracking"]) == 2
    assert "in both --fit-sequences and --test-sequences" in capsys.readouterr().err
