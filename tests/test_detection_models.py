"""Mask R-CNN detector, CNN and histogram embedders, weights resolution.

No weights can be downloaded here, so the models run with seeded random weights: these tests
check the plumbing (shapes, dtypes, frame numbers, class mapping, determinism, weights loading),
not accuracy. Images are small and proposals few, to keep the CPU time short.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from types import SimpleNamespace

import cv2
import numpy as np
import pytest
import torch

from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.notices import MissingImagesWarning
from roadtrack.harness.detection.base import DETECTORS, EMBEDDERS, get_detector, get_embedder
from roadtrack.harness.detection.embedders import CNNEmbedder, HistEmbedder
from roadtrack.harness.detection.maskrcnn import KEPT_COCO_CLASSES, MaskRCNN, keep_classes
from roadtrack.harness.detection.weights import (
    file_sha256,
    load_into,
    resolve_weights,
    torchvision_file_name,
)

SMALL = {"random_init": True, "seed": 0, "score_threshold": 0.0, "min_size": 240,
         "max_size": 320, "proposals": 50}


@pytest.fixture(scope="module")
def frames(shared_data: Path) -> dict[int, np.ndarray]:
    """Two real MOT17 frames (640x480), downscaled to 320x240, by frame number."""
    folder = shared_data / "MOT17" / "train" / "MOT17-05-FRCNN" / "img1"
    out = {}
    for number in (3, 4):
        image = cv2.imread(str(folder / f"{number:06d}.jpg"), cv2.IMREAD_COLOR)
        assert image is not None
        out[number] = cv2.resize(image, (320, 240), interpolation=cv2.INTER_AREA)
    return out


def fake_sequence(folder: Path, frames: dict[int, np.ndarray]) -> SimpleNamespace:
    """What detect_sequence / embed_sequence read: `.name` and `.images` (frame-numbered files)."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for number, image in sorted(frames.items()):
        path = folder / f"{number:06d}.png"  # lossless: the same pixels as in memory
        assert cv2.imwrite(str(path), image)
        paths.append(path)
    return SimpleNamespace(name="fake", images=paths)


# ---- weights ------------------------------------------------------------------------------

def test_missing_weights_say_where_to_put_them(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("TORCH_HOME", str(tmp_path / "torch"))
    with pytest.raises(ValueError) as info:
        MaskRCNN()
    message = str(info.value)
    checkpoints = tmp_path / "torch" / "hub" / "checkpoints"
    cached = checkpoints / "maskrcnn_resnet50_fpn_v2_coco-73cbd019.pth"
    assert str(cached) in message
    assert "--weights" in message and "Nothing is downloaded" in message
    with pytest.raises(ValueError, match="nope.pth"):
        MaskRCNN(weights=str(tmp_path / "nope.pth"))
    with pytest.raises(ValueError, match="resnet18-f37072fd.pth"):
        CNNEmbedder()


def test_weights_come_from_the_path_else_the_cache(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("TORCH_HOME", str(tmp_path / "torch"))
    name = torchvision_file_name("https://download.pytorch.org/models/x-0123.pth")
    assert name == "x-0123.pth"
    cached = tmp_path / "torch" / "hub" / "checkpoints" / name
    cached.parent.mkdir(parents=True)
    cached.write_bytes(b"cached")
    explicit = tmp_path / "mine.pth"
    explicit.write_bytes(b"mine" * 100_000)
    assert resolve_weights("m", None, name) == cached
    assert resolve_weights("m", str(explicit), name) == explicit
    want = hashlib.sha256(explicit.read_bytes()).hexdigest()
    assert file_sha256(explicit, chunk_size=4096) == want


def test_fingerprints_carry_the_weights_hash_not_the_path(tmp_path) -> None:
    weights = tmp_path / "w.pth"
    weights.write_bytes(b"not really weights")
    digest = "sha256:" + hashlib.sha256(b"not really weights").hexdigest()
    assert MaskRCNN(weights=str(weights)).fingerprint()["weights"] == digest  # built lazily
    random = MaskRCNN(random_init=True, seed=3).fingerprint()
    assert random["weights"] == "random-init-3" and random["classes"] == list(KEPT_COCO_CLASSES)
    assert random["device"] in ("cpu", "cuda")
    with pytest.raises(ValueError, match="either weights or random_init"):
        MaskRCNN(weights=str(weights), random_init=True)


def test_a_state_dict_that_does_not_fit_is_a_clear_error(tmp_path) -> None:
    path = tmp_path / "other.pth"
    torch.save(torch.nn.Linear(3, 2).state_dict(), path)
    with pytest.raises(ValueError, match="does not fit the model"):
        load_into("m", torch.nn.Linear(4, 2), path)
    garbage = tmp_path / "garbage.pth"
    garbage.write_bytes(b"garbage")
    with pytest.raises(ValueError, match="cannot read weights file"):
        load_into("m", torch.nn.Linear(4, 2), garbage)


# ---- Mask R-CNN ---------------------------------------------------------------------------

def test_registered_and_kept_classes_are_the_agent_classes() -> None:
    assert DETECTORS["maskrcnn"] is MaskRCNN
    assert EMBEDDERS["cnn"] is CNNEmbedder and EMBEDDERS["hist"] is HistEmbedder
    assert KEPT_COCO_CLASSES == (1, 2, 3, 4, 6, 8)
    assert isinstance(get_detector("maskrcnn", random_init=True), MaskRCNN)


@pytest.mark.slow
def test_dropped_classes_fold_into_background_and_kept_scores_stay() -> None:
    from torchvision.models.detection.faster_rcnn import FastRCNNPredictor

    predictor = FastRCNNPredictor(16, 91)
    x = torch.randn(5, 16)
    with torch.no_grad():
        before = torch.softmax(predictor(x)[0], 1)
        keep_classes(predictor, KEPT_COCO_CLASSES)
        after = torch.softmax(predictor(x)[0], 1)
    kept = list(KEPT_COCO_CLASSES)
    dropped = [c for c in range(1, 91) if c not in kept]
    torch.testing.assert_close(after[:, kept], before[:, kept])
    assert float(after[:, dropped].abs().max()) == 0.0
    torch.testing.assert_close(after[:, 0], before[:, [0, *dropped]].sum(1))


@pytest.fixture(scope="module")
def detected(frames):
    detector = MaskRCNN(**SMALL)
    return detector.detect_images([frames[3], frames[4]])


@pytest.mark.slow
def test_maskrcnn_plumbing_on_real_frames(detected, frames) -> None:
    assert len(detected) == 2
    total = 0
    for (boxes, scores, classes), image in zip(detected, frames.values(), strict=True):
        k = len(boxes)
        total += k
        assert boxes.shape == (k, 4) and scores.shape == (k,) and classes.shape == (k,)
        assert boxes.dtype == np.float64 and scores.dtype == np.float64
        assert classes.dtype == np.int64
        assert set(classes.tolist()) <= set(KEPT_COCO_CLASSES)
        assert np.all((scores >= 0) & (scores <= 1))
        height, width = image.shape[:2]
        assert np.all(boxes[:, 2:] >= 0)
        assert np.all(boxes[:, 0] >= 0) and np.all(boxes[:, 1] >= 0)
        assert np.all(boxes[:, 0] + boxes[:, 2] <= width + 1e-3)
        assert np.all(boxes[:, 1] + boxes[:, 3] <= height + 1e-3)
    # Threshold 0 and dropped classes folded away: random weights still give kept-class boxes.
    assert total > 0


@pytest.mark.slow
def test_maskrcnn_sequence_is_deterministic_with_frame_numbers(detected, frames,
                                                               tmp_path) -> None:
    seq = fake_sequence(tmp_path / "img1", frames)
    boxes = MaskRCNN(**SMALL).detect_sequence(seq)  # a fresh model, same seed
    assert set(np.unique(boxes.frame).tolist()) <= {3, 4}
    assert np.all(boxes.id == -1)
    for number, (xywh, scores, classes) in zip((3, 4), detected, strict=True):
        rows = boxes.frame == number
        np.testing.assert_array_equal(boxes.cls[rows], classes)
        np.testing.assert_allclose(boxes.xywh[rows], xywh, rtol=0, atol=1e-5)
        np.testing.assert_allclose(boxes.conf[rows], scores, rtol=0, atol=1e-7)


@pytest.mark.slow
def test_masks_come_separately_with_the_same_boxes(detected, frames) -> None:
    [(xywh, scores, classes, masks)] = MaskRCNN(**SMALL, masks=True).detect_masks([frames[3]])
    assert masks.dtype == bool and masks.shape == (len(xywh), *frames[3].shape[:2])
    np.testing.assert_array_equal(classes, detected[0][2])
    # batch of 1 here, of 2 there: float rounding in the convolutions differs (~1e-4 px)
    np.testing.assert_allclose(xywh, detected[0][0], rtol=0, atol=1e-3)


def test_maskrcnn_needs_images() -> None:
    with pytest.raises(ValueError, match="needs the frames"):
        MaskRCNN(random_init=True).detect_sequence(SimpleNamespace(name="s", images=[]))
    with pytest.raises(ValueError, match="masks=True"):
        MaskRCNN(random_init=True).detect_masks([])


# ---- CNN embedder -------------------------------------------------------------------------

@pytest.fixture(scope="module")
def cnn() -> CNNEmbedder:
    return CNNEmbedder(backbone="resnet18", random_init=True, seed=0)


BOXES = np.array([[10, 20, 40, 90], [10, 20, 40, 90], [150, 60, 50, 120], [250, 100, 60, 60],
                  [-10, -10, 50, 80], [0, 0, 40, 70], [400, 400, 30, 30], [30, 30, 0, 10]], float)


def test_cnn_rows_are_unit_norm_and_consistent(cnn, frames) -> None:
    image = frames[3]
    out = cnn.embed(image, BOXES)
    assert out.shape == (len(BOXES), 512) and out.dtype == np.float32
    np.testing.assert_allclose(np.linalg.norm(out[:6], axis=1), 1.0, atol=1e-5)
    np.testing.assert_array_equal(out[0], out[1])  # same crop, same vector
    assert float(out[0] @ out[2]) < 0.999  # different crops differ
    np.testing.assert_allclose(out[4], out[5], atol=1e-6)  # clipped to the same window
    assert not out[6].any() and not out[7].any()  # outside the image / empty: zero rows
    one_by_one = np.vstack([cnn.embed(image, box[None]) for box in BOXES])
    np.testing.assert_allclose(out, one_by_one, rtol=0, atol=1e-5)
    assert cnn.embed(image, np.zeros((0, 4))).shape == (0, 512)


@pytest.mark.filterwarnings("ignore:`torch.jit:FutureWarning")
def test_cnn_weights_file_and_torchscript_model(cnn, frames, tmp_path) -> None:
    import torchvision

    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(0)
        net = torchvision.models.resnet18(weights=None)
    path = tmp_path / "resnet18.pth"
    torch.save(net.state_dict(), path)
    loaded = CNNEmbedder(weights=str(path))
    assert loaded.fingerprint()["weights"] == f"sha256:{file_sha256(path)}"
    np.testing.assert_allclose(loaded.embed(frames[3], BOXES[:3]), cnn.embed(frames[3], BOXES[:3]),
                               rtol=0, atol=1e-6)

    tiny = torch.nn.Sequential(torch.nn.Conv2d(3, 8, 3), torch.nn.AdaptiveAvgPool2d(1),
                               torch.nn.Flatten())
    script = tmp_path / "reid.pt"
    torch.jit.script(tiny).save(str(script))
    reid = get_embedder("cnn", model=str(script))
    assert reid.fingerprint()["model"] == f"sha256:{file_sha256(script)}"
    assert reid.embed(frames[3], np.zeros((0, 4))).shape == (0, 8)
    out = reid.embed(frames[3], BOXES[:3])
    assert out.shape == (3, 8)
    np.testing.assert_allclose(np.linalg.norm(out, axis=1), 1.0, atol=1e-5)


# ---- histogram embedder -------------------------------------------------------------------

def test_hist_separates_colours() -> None:
    rng = np.random.default_rng(0)
    image = np.zeros((100, 200, 3), np.uint8)
    image[:, :100] = (30, 30, 220)  # BGR red
    image[:, 100:] = (220, 40, 30)  # BGR blue
    image = np.clip(image.astype(int) + rng.integers(-15, 16, image.shape), 0, 255).astype(np.uint8)
    hist = HistEmbedder()
    out = hist.embed(image, np.array([[5, 5, 40, 40], [50, 50, 45, 45], [120, 10, 60, 60],
                                      [300, 300, 10, 10]], float))
    assert out.shape == (4, 8 * 8 * 4) and out.dtype == np.float32
    np.testing.assert_allclose(np.linalg.norm(out[:3], axis=1), 1.0, atol=1e-5)
    assert float(out[0] @ out[1]) > 0.9  # two red boxes
    assert float(out[0] @ out[2]) < 0.5  # red vs blue
    assert not out[3].any()
    assert hist.fingerprint() == {"embedder": "hist", "bins": [8, 8, 4]}
    with pytest.raises(ValueError, match="three positive"):
        HistEmbedder(bins=(8, 8))


def test_embed_sequence_aligns_rows_and_leaves_nan_without_images(frames, tmp_path) -> None:
    seq = fake_sequence(tmp_path / "img1", frames)  # frames 3 and 4 only
    detections = Boxes.sorted_by_frame(
        frame=np.array([4, 3, 5, 4, 3]), id=np.full(5, -1),
        xywh=np.array([[0, 0, 50, 50], [10, 10, 40, 60], [0, 0, 9, 9], [100, 50, 60, 80],
                       [200, 100, 30, 30]], float),
        conf=np.ones(5),
    )
    hist = HistEmbedder()
    with pytest.warns(MissingImagesWarning, match="1 detection in 1 frame without features"):
        features = hist.embed_sequence(seq, detections)
    assert features.shape == (5, 256)
    for number in (3, 4):
        rows = detections.frame == number
        np.testing.assert_array_equal(features[rows],
                                      hist.embed(frames[number], detections.xywh[rows]))
    assert np.isnan(features[detections.frame == 5]).all()
