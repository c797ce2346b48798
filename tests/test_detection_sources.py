"""The three frame-free and CPU detection sources: public det files, HOG, gt-noise."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.mot import load_sequence
from roadtrack.datasets.notices import MissingImagesWarning
from roadtrack.datasets.rules import rules_for
from roadtrack.datasets.seqinfo import SeqInfo
from roadtrack.datasets.sequence import Sequence
from roadtrack.datasets.textio import DataError
from roadtrack.harness.detection.base import DETECTORS, get_detector
from roadtrack.harness.detection.gtnoise import PRESETS, GTNoise, occlusion
from roadtrack.harness.detection.hog import HOGDetector, hog_available
from roadtrack.harness.detection.public import PublicDetections, nms_keep


def iou_matrix(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ax2, ay2 = a[:, 0] + a[:, 2], a[:, 1] + a[:, 3]
    bx2, by2 = b[:, 0] + b[:, 2], b[:, 1] + b[:, 3]
    iw = np.clip(np.minimum(ax2[:, None], bx2) - np.maximum(a[:, None, 0], b[:, 0]), 0, None)
    ih = np.clip(np.minimum(ay2[:, None], by2) - np.maximum(a[:, None, 1], b[:, 1]), 0, None)
    inter = iw * ih
    return inter / (a[:, 2:].prod(1)[:, None] + b[:, 2:].prod(1) - inter)


def matched(gt: np.ndarray, det: np.ndarray, threshold: float = 0.5) -> np.ndarray:
    """Per det: matched one-to-one (Hungarian on IoU) to a gt box at IoU >= threshold."""
    from scipy.optimize import linear_sum_assignment

    ok = np.zeros(len(det), bool)
    if len(gt) and len(det):
        m = iou_matrix(gt, det)
        rows, cols = linear_sum_assignment(-m)
        ok[cols[m[rows, cols] >= threshold]] = True
    return ok


def make_sequence(tmp: Path, name: str = "SEQ-01", length: int = 3, det: str | None = None,
                  images: int = 0) -> Sequence:
    folder = tmp / name
    (folder / "det").mkdir(parents=True)
    (folder / "seqinfo.ini").write_text(
        f"[Sequence]\nname={name}\nimDir=img1\nframeRate=30\nseqLength={length}\n"
        "imWidth=64\nimHeight=48\nimExt=.jpg\n")
    if det is not None:
        (folder / "det" / "det.txt").write_text(det)
    if images:
        import cv2

        (folder / "img1").mkdir()
        for f in range(1, images + 1):
            cv2.imwrite(str(folder / "img1" / f"{f:06d}.jpg"), np.full((48, 64, 3), f, np.uint8))
    return load_sequence(folder, "MOT17", "train")


def gt_sequence(gt: Boxes, name: str = "synthetic", length: int | None = None,
                size: tuple[int, int] = (640, 480)) -> Sequence:
    length = int(gt.frame.max(initial=0)) if length is None else length
    info = SeqInfo(name, length, size[0], size[1], 30.0)
    return Sequence(name, "TRAF", "train", Path(f"/nonexistent/{name}_gt.txt"), info, gt,
                    rules_for("TRAF"))


def boxes(frame, xywh, cls=None) -> Boxes:
    frame = np.asarray(frame, np.int64)
    n = len(frame)
    return Boxes.sorted_by_frame(
        frame=frame, id=np.arange(n, dtype=np.int64), xywh=np.asarray(xywh, np.float64),
        conf=np.ones(n), cls=np.full(n, -1, np.int64) if cls is None else np.asarray(cls),
        vis=np.ones(n),
    )


def same(a: Boxes, b: Boxes) -> bool:
    return all(np.array_equal(getattr(a, c), getattr(b, c))
               for c in ("frame", "id", "xywh", "conf", "cls"))


def test_all_three_registered():
    assert {"public", "hog", "gt-noise"} <= set(DETECTORS)
    assert not PublicDetections.needs_images and not GTNoise.needs_images
    assert HOGDetector.needs_images


# ----------------------------------------------------------------------------- public

DET = ("2,-1,10,10,20,20,0.9\n1,-1,0,0,10,10,0.8\n1,-1,1,1,10,10,0.7\n"
       "1,-1,30,30,10,10,0.2\n2,-1,11,11,20,20,0.95\n")


def test_public_reads_filters_and_suppresses(tmp_path):
    seq = make_sequence(tmp_path, det=DET)
    everything = PublicDetections().detect_sequence(seq)
    assert same(everything, seq.detections())
    kept = get_detector("public", min_score=0.5).detect_sequence(seq)
    assert kept.conf.min() >= 0.5 and len(kept) == 4
    nms = get_detector("public", nms_iou=0.5).detect_sequence(seq)
    # frame 1: box 2 (IoU 0.68 with the 0.8 one) goes; frame 2: the 0.9 box goes
    assert nms.frame.tolist() == [1, 1, 2]
    assert nms.conf.tolist() == [0.8, 0.2, 0.95]
    both = get_detector("public", min_score=0.5, nms_iou=0.5).detect_sequence(seq)
    assert both.conf.tolist() == [0.8, 0.95]


def test_nms_is_per_frame_and_class():
    xywh = np.array([[0, 0, 10, 10], [0, 0, 10, 10], [0, 0, 10, 10], [0, 0, 10, 10.0]])
    scores = np.array([0.9, 0.8, 0.7, 0.6])
    groups = np.array([[1, 1], [1, 3], [2, 1], [1, 1]])
    assert nms_keep(xywh, scores, groups, 0.5).tolist() == [0, 1, 2]
    assert nms_keep(np.zeros((0, 4)), np.zeros(0), np.zeros(0), 0.5).tolist() == []


def test_public_nms_on_real_detections(shared_data):
    seq = load_sequence(shared_data / "MOT17/train/MOT17-04-FRCNN", "MOT17", "train")
    raw = seq.detections()  # FRCNN's own NMS left no pair above IoU 0.29
    out = get_detector("public", nms_iou=0.2).detect_sequence(seq)
    assert 0 < len(out) < len(raw)
    for f in np.unique(out.frame)[:50]:
        m = iou_matrix(out.xywh[out.frame == f], out.xywh[out.frame == f])
        np.fill_diagonal(m, 0)
        assert m.max(initial=0) <= 0.2 + 1e-9


def test_public_input_fingerprint_follows_the_file(tmp_path):
    seq = make_sequence(tmp_path, det=DET)
    source = PublicDetections()
    before = source.input_fingerprint(seq)
    assert before == source.input_fingerprint(seq) and len(before) == 64
    (seq.folder / "det" / "det.txt").write_text(DET.replace("0.95", "0.96"))
    assert source.input_fingerprint(seq) != before
    assert source.fingerprint() == {"detector": "public", "file": "det.txt", "min_score": None,
                                    "nms_iou": None}


def test_public_errors(tmp_path):
    seq = make_sequence(tmp_path, det=DET)
    with pytest.raises(DataError, match="det files present: det.txt"):
        PublicDetections(file="other.txt").input_fingerprint(seq)
    with pytest.raises(DataError, match="no det/ folder"):
        PublicDetections().detect_sequence(gt_sequence(boxes([1], [[0, 0, 5, 5]])))
    with pytest.raises(ValueError, match="nms_iou"):
        PublicDetections(nms_iou=1.5)
    with pytest.raises(ValueError, match="min_scor"):
        get_detector("public", min_scor=0.5)


# ----------------------------------------------------------------------------- hog

needs_hog = pytest.mark.skipif(
    not hog_available(), reason="this OpenCV has no cv2.HOGDescriptor (OpenCV 5 moved it to "
    "the contrib build: opencv-contrib-python-headless, or opencv-python-headless<5)")


@pytest.mark.skipif(hog_available(), reason="this OpenCV has the HOG detector")
def test_hog_says_what_is_missing():
    with pytest.raises(RuntimeError, match="contrib"):
        HOGDetector()


def test_hog_rejects_bad_parameters():
    for bad in ({"scale": 1.0}, {"win_stride": 0}, {"nms_iou": None}, {"padding": -1},
                {"max_width": 2.5}):
        with pytest.raises(ValueError, match=next(iter(bad))):
            HOGDetector(**bad)


# The test set: every visible pedestrian (class 1, conf != 0, visibility >= 0.5) at least 100 px
# tall *at the scale HOG runs at* (200 px in a 1920 px frame downscaled to 960). The default
# people detector's smallest window is 64x128 with the person about 96 px tall inside it, so
# smaller people cannot be found without upsampling: counting them would measure max_width, not
# the detector. Visibility >= 0.5: HOG is a whole-body template, it does not find half-hidden
# people (nor does the MOT gt box of a hidden person show what is in the image).
HOG_SEQUENCES = ("MOT17-04-FRCNN", "MOT17-05-FRCNN", "MOT17-09-FRCNN", "MOT17-11-FRCNN")
HOG_FRAMES = 3
# Measured with the defaults (OpenCV 4.12 and 5.1 contrib alike): recall 0.82 (37 of 45) at IoU
# >= 0.5 on these 12 frames; 0.78 (98 of 125) on all 41 MOT17 frames here, 0.21 there with raw
# (untightened) windows. Counting all visible pedestrians >= 100 px in the original frames it is
# 0.46 (184 of 396). The bound leaves room for other OpenCV versions and binomial noise (45
# boxes: one standard deviation is about 0.06).
HOG_MIN_RECALL = 0.6


@pytest.mark.slow
@needs_hog
def test_hog_recall_on_real_mot17_frames(shared_data):
    detector = get_detector("hog")
    hits = total = 0
    matched_scores, other_scores = [], []
    for name in HOG_SEQUENCES:
        seq = load_sequence(shared_data / "MOT17/train" / name, "MOT17", "train")
        seq.__dict__["images"] = seq.images[:HOG_FRAMES]  # the cached property, cut short
        with pytest.warns(MissingImagesWarning, match=f"images for {HOG_FRAMES} of"):
            dets = detector.detect_sequence(seq)
        assert (dets.cls == 1).all() and (dets.id == -1).all()
        assert (dets.xywh[:, :2] >= 0).all()
        assert (dets.xywh[:, 0] + dets.xywh[:, 2] <= seq.info.width + 1e-6).all()
        factor = min(1.0, detector.max_width / seq.info.width)
        gt = seq.gt
        for path in seq.images:
            f = int(path.stem)
            keep = ((gt.frame == f) & (gt.cls == 1) & (gt.conf != 0) & (gt.vis >= 0.5)
                    & (gt.xywh[:, 3] * factor >= 100))
            ok = matched(gt.xywh[keep], dets.xywh[dets.frame == f])
            hits += int(ok.sum())
            total += int(keep.sum())
            matched_scores += list(dets.conf[dets.frame == f][ok])
            other_scores += list(dets.conf[dets.frame == f][~ok])
    assert total >= 40
    assert hits / total >= HOG_MIN_RECALL, f"HOG recall {hits / total:.2f} ({hits}/{total})"
    assert np.mean(matched_scores) > np.mean(other_scores)  # scores rank: SVM margins


@needs_hog
def test_hog_input_fingerprint_and_tiny_frames(tmp_path):
    seq = make_sequence(tmp_path, images=2)
    detector = HOGDetector()
    before = detector.input_fingerprint(seq)
    with pytest.warns(MissingImagesWarning, match="images for 2 of 3 frames"):
        out = detector.detect_sequence(seq)  # 64x48: smaller than the window, no detections
    assert len(out) == 0
    import cv2

    cv2.imwrite(str(seq.images[1]), np.full((48, 64, 3), 200, np.uint8))
    assert detector.input_fingerprint(seq) != before
    assert detector.fingerprint()["max_width"] == 960


# ----------------------------------------------------------------------------- gt-noise


@pytest.fixture(scope="module")
def traf(shared_data):
    from roadtrack.datasets.traf import load_raw, raw_path

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        seq, _ = load_raw(raw_path(shared_data, "TRAF29"))
    return seq


def test_gtnoise_is_deterministic(traf):
    first = GTNoise().detect_sequence(traf)
    again = get_detector("gt-noise", preset="maskrcnn-like", seed=0).detect_sequence(traf)
    assert same(first, again) and len(first) > 0.8 * len(traf.gt)
    assert not same(first, GTNoise(seed=1).detect_sequence(traf))
    renamed = gt_sequence(traf.gt, name="TRAF29-copy", length=traf.info.length)
    assert not same(first, GTNoise().detect_sequence(renamed))


def test_gtnoise_false_positives_leave_true_detections_alone():
    gt = boxes(np.repeat(np.arange(1, 101), 2), np.tile([[10, 10, 30, 60], [300, 200, 40, 80]],
                                                           (100, 1)))
    seq = gt_sequence(gt)
    none = GTNoise(preset="maskrcnn-like", fp_per_frame=0).detect_sequence(seq)
    some = GTNoise(preset="maskrcnn-like", fp_per_frame=3).detect_sequence(seq)
    rows = {tuple(r) for r in none.xywh}
    assert rows <= {tuple(r) for r in some.xywh} and len(some) > len(none) + 200


def test_gtnoise_clean_recall(traf):
    det = GTNoise(preset="clean").detect_sequence(traf)
    gt = traf.gt.select(traf.gt.conf != 0)
    assert len(det) == len(gt)  # no misses, no false positives
    gt_off = gt.frame_offsets(traf.info.length)
    det_off = det.frame_offsets(traf.info.length)
    hits = 0
    for f in range(1, 400):
        g, d = gt.xywh[gt_off[f]:gt_off[f + 1]], det.xywh[det_off[f]:det_off[f + 1]]
        hits += int(matched(g, d).sum())
    assert hits == gt_off[400] - gt_off[1]


def test_occlusion_fraction():
    back = [0, 0, 10, 10]  # bottom at 10
    front = [4, 5, 10, 10]  # bottom at 15: in front, covers 6 x 5 = 30% of back
    alone = [100, 100, 10, 10]
    occ = occlusion(np.array([back, front, alone], np.float64))
    assert occ.tolist() == pytest.approx([0.3, 0.0, 0.0])
    # two occluders overlapping each other: the sum is capped at 1
    occ = occlusion(np.array([[0, 0, 10, 10], [0, 1, 10, 10], [0, 2, 10, 10]], np.float64))
    assert occ.tolist() == pytest.approx([1.0, 0.9, 0.0])


def test_gtnoise_misses_occluded_boxes_more():
    frames = 3000
    back = [100, 100, 40, 100]  # bottom 200
    front = [116, 140, 40, 100]  # bottom 240: covers 24 x 60 = 36% of back
    alone = [400, 100, 40, 100]
    gt = boxes(np.repeat(np.arange(1, frames + 1), 3), np.tile([back, front, alone], (frames, 1)))
    det = GTNoise(preset="maskrcnn-like", fp_per_frame=0, jitter=0.0).detect_sequence(
        gt_sequence(gt))
    found = {tuple(b): 0 for b in (back, front, alone)}
    for row in det.xywh:
        found[tuple(row)] += 1
    miss = {k: 1 - v / frames for k, v in found.items()}
    occ = 0.36
    expected_back = 0.05 + 0.6 * occ ** 2  # 0.128; front and alone: 0.05
    assert miss[tuple(back)] == pytest.approx(expected_back, abs=0.025)  # sd about 0.006
    assert miss[tuple(alone)] == pytest.approx(0.05, abs=0.015)
    assert miss[tuple(back)] > miss[tuple(alone)] + 0.04
    assert miss[tuple(front)] == pytest.approx(0.05, abs=0.015)
    # occlusion lowers the occluded box's scores
    back_scores = det.conf[(det.xywh == back).all(axis=1)]
    alone_scores = det.conf[(det.xywh == alone).all(axis=1)]
    assert back_scores.mean() < alone_scores.mean() - 0.1


def test_gtnoise_small_boxes_missed_more():
    frames = 2000
    gt = boxes(np.repeat(np.arange(1, frames + 1), 2),
               np.tile([[10, 10, 8, 15], [300, 10, 20, 50]], (frames, 1)))
    det = GTNoise(fp_per_frame=0).detect_sequence(gt_sequence(gt))
    small = int((det.xywh[:, 0] < 100).sum())
    assert 1 - small / frames == pytest.approx(0.25, abs=0.03)
    assert 1 - (len(det) - small) / frames == pytest.approx(0.05, abs=0.015)


def test_gtnoise_false_positive_rate():
    frames = 4000
    gt = boxes(np.arange(1, frames // 2 + 1), np.tile([[200, 150, 40, 90]], (frames // 2, 1)))
    seq = gt_sequence(gt, length=frames, size=(640, 480))  # half the frames have no gt
    det = GTNoise(preset="clean", fp_per_frame=0.5).detect_sequence(seq)
    fp = ~(np.abs(det.xywh - [200, 150, 40, 90]) < 10).all(axis=1)
    assert fp.sum() / frames == pytest.approx(0.5, abs=0.04)  # Poisson sd about 0.011
    assert fp[det.frame > frames // 2].sum() > 0.4 * (frames // 2)  # frames without gt too
    assert (det.xywh[fp, :2] >= 0).all()
    assert (det.xywh[fp, 0] + det.xywh[fp, 2] <= 640 + 1e-9).all()
    assert (det.xywh[fp, 1] + det.xywh[fp, 3] <= 480 + 1e-9).all()
    assert det.conf[fp].mean() < det.conf[~fp].mean() - 0.3
    assert ((det.conf >= 0) & (det.conf <= 1)).all()
    for f in (1, 2, 3):  # within a frame: by descending score
        scores = det.conf[det.frame == f]
        assert (np.diff(scores) <= 0).all()


def test_gtnoise_classes_and_ignored_rows():
    gt = Boxes.sorted_by_frame(
        frame=np.array([1, 1, 1]), id=np.array([1, 2, 3]),
        xywh=np.array([[0, 0, 50, 100], [200, 0, 50, 100], [400, 0, 50, 100.0]]),
        conf=np.array([1.0, 1.0, 0.0]), cls=np.array([1, 3, 1]), vis=np.ones(3),
    )
    det = GTNoise(preset="clean").detect_sequence(gt_sequence(gt))
    assert sorted(det.cls.tolist()) == [-1, 1]  # MOT pedestrian -> COCO person, car -> -1
    assert (det.xywh[:, 0] < 300).all()  # the conf-0 row is not detected


def test_gtnoise_fingerprint_and_caption():
    source = get_detector("gt-noise", preset="noisy", seed=3, jitter=0.2)
    fp = source.fingerprint()
    assert fp["detector"] == "gt-noise" and fp["preset"] == "noisy" and fp["seed"] == 3
    assert fp["jitter"] == 0.2 and fp["base_miss"] == PRESETS["noisy"]["base_miss"]
    assert set(PRESETS["noisy"]) <= set(fp)
    assert source.describe() == "gt-noise noisy seed 3 (jitter 0.2)"
    assert GTNoise().describe() == "gt-noise maskrcnn-like seed 0"
    assert GTNoise().fingerprint() != GTNoise(fp_per_frame=0.6).fingerprint()
    assert GTNoise(jitter=0.04).fingerprint() == GTNoise().fingerprint()


def test_gtnoise_input_fingerprint():
    gt = boxes([1, 2], [[0, 0, 10, 20], [1, 1, 10, 20]])
    source = GTNoise()
    before = source.input_fingerprint(gt_sequence(gt))
    assert before == source.input_fingerprint(gt_sequence(gt))
    moved = boxes([1, 2], [[0, 0, 10, 20], [1, 2, 10, 20]])
    assert source.input_fingerprint(gt_sequence(moved)) != before
    assert source.input_fingerprint(gt_sequence(gt, name="other")) != before


def test_gtnoise_rejects_unknown_and_bad_values():
    with pytest.raises(ValueError, match="'fast-rcnn'.*clean, maskrcnn-like, mot15-acf, "
                       "mot17-frcnn, noisy, paper-traf"):
        GTNoise(preset="fast-rcnn")
    with pytest.raises(ValueError, match="'jiter'"):
        get_detector("gt-noise", jiter=0.1)
    with pytest.raises(ValueError, match="base_miss"):
        GTNoise(base_miss=1.5)
    with pytest.raises(ValueError, match="fp_per_frame"):
        GTNoise(fp_per_frame=-1)
    no_gt = gt_sequence(boxes([1], [[0, 0, 5, 5]]))
    no_gt.gt = None
    with pytest.raises(ValueError, match="needs ground truth"):
        GTNoise().detect_sequence(no_gt)


def test_gtnoise_empty_gt():
    seq = gt_sequence(Boxes.empty(), length=50)
    det = GTNoise(fp_per_frame=1.0).detect_sequence(seq)
    assert 20 < len(det) < 90 and (det.cls == -1).all()
    assert len(GTNoise(preset="clean").detect_sequence(seq)) == 0
