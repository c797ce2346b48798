"""Image detectors and embedders on a sequence with images for only some frames say so.

The MOT17 copy here has 4 to 8 images a sequence: a detector run on it used to return
detections for those frames only, and an embedder NaN features for the rest, without a word.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence as Seq
from pathlib import Path

import cv2
import numpy as np
import pytest

from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.mot import load_sequence
from roadtrack.datasets.notices import DataWarning, MissingImagesWarning
from roadtrack.datasets.sequence import Sequence
from roadtrack.harness.detection.base import Detector, get_embedder

SEQINFO = ("[Sequence]\nname={name}\nimDir=img1\nframeRate=10\nseqLength={length}\n"
           "imWidth=64\nimHeight=48\nimExt=.jpg\n")


class OneBoxPerImage(Detector):
    """Cheap stand-in for an image detector: one box in the middle of every image."""

    name = "test-coverage-one-box"

    def detect_images(self, images: Seq[np.ndarray]
                      ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        out = []
        for image in images:
            height, width = image.shape[:2]
            box = np.array([[width / 4, height / 4, width / 2, height / 2]])
            out.append((box, np.array([0.9]), np.array([1])))
        return out


def make_sequence(root: Path, frames: list[int], length: int = 10) -> Sequence:
    """A test-split sequence of `length` frames with JPEGs for `frames` only."""
    folder = root / "TINY-01"
    (folder / "img1").mkdir(parents=True)
    (folder / "seqinfo.ini").write_text(SEQINFO.format(name="TINY-01", length=length))
    rng = np.random.default_rng(0)
    for frame in frames:
        image = rng.integers(0, 256, (48, 64, 3), dtype=np.uint8)
        assert cv2.imwrite(str(folder / "img1" / f"{frame:06d}.jpg"), image)
    return load_sequence(folder, "MOT15", "test")


def _detections(frames: list[int]) -> Boxes:
    n = len(frames)
    return Boxes.sorted_by_frame(frame=np.array(frames), id=np.full(n, -1),
                                 xywh=np.tile([8.0, 8.0, 20.0, 20.0], (n, 1)), conf=np.ones(n))


def test_detector_on_partial_frames_warns_with_counts(tmp_path: Path) -> None:
    seq = make_sequence(tmp_path, [1, 2, 5])
    with pytest.warns(MissingImagesWarning) as caught:
        boxes = OneBoxPerImage().detect_sequence(seq)
    assert boxes.frame.tolist() == [1, 2, 5]
    (warning,) = caught
    assert issubclass(warning.category, DataWarning)
    assert str(warning.message) == (
        "TINY-01: images for 3 of 10 frames; the detector 'test-coverage-one-box' saw only "
        "those, 7 frames without detections")


def test_detector_with_every_frame_is_quiet(tmp_path: Path) -> None:
    seq = make_sequence(tmp_path, [1, 2, 3], length=3)
    with warnings.catch_warnings():
        warnings.simplefilter("error", DataWarning)
        assert len(OneBoxPerImage().detect_sequence(seq)) == 3


def test_embedder_on_partial_frames_warns_and_leaves_nan(tmp_path: Path) -> None:
    seq = make_sequence(tmp_path, [1, 2, 5])
    detections = _detections([1, 3, 3, 5, 6])
    hist = get_embedder("hist")
    with pytest.warns(MissingImagesWarning) as caught:
        features = hist.embed_sequence(seq, detections)
    (warning,) = caught
    assert str(warning.message) == (
        "TINY-01: images for 3 of 10 frames; the embedder 'hist' saw only those, 3 detections "
        "in 2 frames without features (NaN)")
    unseen = np.isin(detections.frame, [3, 6])
    assert np.isnan(features[unseen]).all() and np.isfinite(features[~unseen]).all()


def test_embedder_with_images_for_every_detection_is_quiet(tmp_path: Path) -> None:
    """Frames without detections need no image: nothing was left unseen."""
    seq = make_sequence(tmp_path, [1, 2, 5])
    with warnings.catch_warnings():
        warnings.simplefilter("error", DataWarning)
        features = get_embedder("hist").embed_sequence(seq, _detections([1, 5, 5]))
    assert np.isfinite(features).all()


def test_real_mot17_sequence_reports_its_few_images(shared_data: Path) -> None:
    folder = shared_data / "MOT17" / "train" / "MOT17-05-FRCNN"
    seq = load_sequence(folder, "MOT17", "train")
    have = len(seq.images)
    with pytest.warns(MissingImagesWarning, match=(
            f"MOT17-05-FRCNN: images for {have} of 837 frames; the detector "
            f"'test-coverage-one-box' saw only those, {837 - have} frames without detections")):
        boxes = OneBoxPerImage().detect_sequence(seq)
    assert len(np.unique(boxes.frame)) == have


def test_a_cached_result_warns_again(tmp_path: Path) -> None:
    """The blind frames do not go away when the detections come from the cache."""
    from roadtrack.harness.detection.cache import StageCache
    from roadtrack.harness.detection.stage import detect

    seq = make_sequence(tmp_path, [1, 2, 5])
    cache = StageCache(tmp_path / "cache")
    with pytest.warns(MissingImagesWarning):
        assert not detect(seq, OneBoxPerImage(), cache).reused
    with pytest.warns(MissingImagesWarning, match=r"\(cached\) saw only those, 7 frame"):
        assert detect(seq, OneBoxPerImage(), cache).reused
