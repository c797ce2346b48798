"""Detection-level statistics (harness/detection/statistics.py): tiny known cases, real MOT17."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from roadtrack.datasets import get_dataset
from roadtrack.datasets.boxes import Boxes
from roadtrack.harness.detection.statistics import detection_statistics, match_frames
from roadtrack.harness.scoring.similarity import box_iou_pairs


def boxes(rows, *, gt: bool) -> Boxes:
    """rows: (frame, id, x, y, w, h[, conf[, cls[, vis]]]); detections get id -1, class -1."""
    n = len(rows)
    cols = [list(r) + [1.0, 1 if gt else -1, 1.0][len(r) - 6:] for r in rows]
    a = np.array(cols, float).reshape(n, 9)
    return Boxes.sorted_by_frame(
        frame=a[:, 0].astype(np.int64), id=a[:, 1].astype(np.int64) if gt else np.full(n, -1),
        xywh=a[:, 2:6], conf=a[:, 6], cls=a[:, 7].astype(np.int64), vis=a[:, 8],
    )


def iou(a, b) -> float:
    return float(box_iou_pairs(np.array([a], float), np.array([b], float))[0])


def test_miss_runs_of_one_track():
    # one track over 10 frames, detected except in frames 3-5 and 8: runs [3, 1]
    gt = boxes([(f, 7, 0, 0, 10, 10) for f in range(1, 11)], gt=True)
    det = boxes([(f, -1, 0, 0, 10, 10) for f in range(1, 11) if f not in (3, 4, 5, 8)], gt=False)
    s = detection_statistics(gt, det, 10)
    assert s["miss_run_histogram"] == [[1, 1], [3, 1]]
    assert s["num_miss_runs"] == 2
    assert s["mean_miss_run"] == 2.0
    assert s["median_miss_run"] == 2.0
    assert s["p90_miss_run"] == pytest.approx(2.8)  # linear: 1 + 0.9 * (3 - 1)
    assert s["recall"] == pytest.approx(0.6)
    assert s["precision"] == 1.0 and s["mean_iou"] == 1.0 and s["fp_per_frame"] == 0.0


def test_miss_runs_end_at_track_ends_and_gaps():
    # track 1 is missed in its last frame (5), track 2 in its first (6): two runs, not one of 2.
    # track 3 has no gt box in frames 3-4: misses in frames 2 and 5 are two runs.
    # track 4 is never missed: no run of length 0.
    gt = boxes([(f, 1, 0, 0, 10, 10) for f in range(1, 6)]
               + [(f, 2, 100, 0, 10, 10) for f in range(6, 11)]
               + [(f, 3, 200, 0, 10, 10) for f in (1, 2, 5, 6)]
               + [(f, 4, 300, 0, 10, 10) for f in range(1, 11)], gt=True)
    det = boxes([(f, -1, 0, 0, 10, 10) for f in range(1, 5)]
                + [(f, -1, 100, 0, 10, 10) for f in range(7, 11)]
                + [(f, -1, 200, 0, 10, 10) for f in (1, 6)]
                + [(f, -1, 300, 0, 10, 10) for f in range(1, 11)], gt=False)
    s = detection_statistics(gt, det, 10)
    assert s["miss_run_histogram"] == [[1, 4]]
    assert s["num_tracks"] == 4 and s["num_misses"] == 4


def test_iou_threshold():
    gt = boxes([(1, 1, 0, 0, 10, 10), (2, 1, 0, 0, 10, 10)], gt=True)
    det = boxes([(1, -1, 0, 0, 10, 4.9), (2, -1, 0, 0, 10, 5)], gt=False)
    assert iou((0, 0, 10, 10), (0, 0, 10, 4.9)) == pytest.approx(0.49)
    assert iou((0, 0, 10, 10), (0, 0, 10, 5)) == 0.5
    s = detection_statistics(gt, det, 2)
    assert s["num_matches"] == 1  # 0.49 is not matched, exactly 0.5 is
    assert s["mean_iou"] == 0.5 and s["recall"] == 0.5 and s["precision"] == 0.5
    assert detection_statistics(gt, det, 2, min_iou=0.4)["num_matches"] == 2


def test_hungarian_picks_the_higher_iou_pair():
    # gt 0 comes first in the file, but the detection overlaps gt 1 more
    gt = boxes([(1, 1, 0, 0, 10, 10), (1, 2, 2, 0, 10, 10)], gt=True)
    det = boxes([(1, -1, 1.6, 0, 10, 10)], gt=False)
    g, d, ious = match_frames(gt, det, 1)
    assert list(g) == [1] and list(d) == [0]
    assert ious[0] == pytest.approx(iou((2, 0, 10, 10), (1.6, 0, 10, 10)))
    assert ious[0] > iou((0, 0, 10, 10), (1.6, 0, 10, 10)) >= 0.5


def test_hungarian_is_not_greedy():
    # greedy takes the best pair (gt 0, det 0: 0.82) and leaves gt 1 unmatched; the assignment
    # maximising the summed IoU matches both (0.54 + 0.54)
    gt = boxes([(1, 1, 0, 0, 10, 10), (1, 2, 4, 0, 10, 10)], gt=True)
    det = boxes([(1, -1, 1, 0, 10, 10), (1, -1, -3, 0, 10, 10)], gt=False)
    assert iou((-3, 0, 10, 10), (4, 0, 10, 10)) < 0.5
    g, d, _ = match_frames(gt, det, 1)
    assert sorted(zip(g.tolist(), d.tolist(), strict=True)) == [(0, 1), (1, 0)]


def test_matching_agrees_with_full_matrix_assignment():
    # crowded frames: detections are jittered copies of gt boxes (several candidates a box)
    rng = np.random.default_rng(3)
    length, n_gt = 20, 300
    frames = rng.integers(1, length + 1, n_gt)
    xy = rng.uniform(0, 30, (n_gt, 2))
    gt = boxes([(f, i, *p, 10, 10) for i, (f, p) in enumerate(zip(frames, xy, strict=True))],
               gt=True)
    pick = rng.integers(0, n_gt, 280)
    det = boxes([(frames[k], -1, *(xy[k] + rng.normal(0, 2, 2)), *rng.uniform(8, 12, 2))
                 for k in pick], gt=False)
    g, d, ious = match_frames(gt, det, length)
    expected = []
    for f in range(1, length + 1):
        gi, di = np.flatnonzero(gt.frame == f), np.flatnonzero(det.frame == f)
        if not len(gi) or not len(di):
            continue
        m = box_iou_pairs(gt.xywh[np.repeat(gi, len(di))], det.xywh[np.tile(di, len(gi))])
        m = m.reshape(len(gi), len(di))
        r, c = linear_sum_assignment(np.where(m >= 0.5, m, 0.0), maximize=True)
        keep = m[r, c] >= 0.5
        expected += [(int(gi[a]), int(di[b]), m[a, b]) for a, b in zip(r[keep], c[keep],
                                                                         strict=True)]
    got = sorted(zip(g.tolist(), d.tolist(), ious.tolist(), strict=True))
    assert len(expected) > 100
    assert got == sorted(expected)


def test_recall_by_visibility_bins():
    vis = [0.0, 0.24, 0.25, 0.49, 0.5, 0.74, 0.75, 1.0]
    gt = boxes([(f, f, 0, 0, 10, 10, 1, 1, v) for f, v in enumerate(vis, start=1)], gt=True)
    hit = (1, 3, 4, 7, 8)  # vis 0.0, 0.25, 0.49, 0.75, 1.0
    det = boxes([(f, -1, 0, 0, 10, 10) for f in hit], gt=False)
    s = detection_statistics(gt, det, len(vis))
    assert s["gt_by_visibility"] == [2, 2, 2, 2]
    assert s["matched_by_visibility"] == [1, 2, 0, 2]
    assert s["recall_by_visibility"] == [0.5, 1.0, 0.0, 1.0]


def test_precision_and_fp_per_frame():
    # frame 2 has one gt and three detections, two of them far away; frames 1, 3, 4 are empty
    gt = boxes([(2, 1, 0, 0, 10, 10)], gt=True)
    det = boxes([(2, -1, 0, 0, 10, 10), (2, -1, 50, 50, 10, 10), (2, -1, 80, 0, 10, 10)],
                gt=False)
    s = detection_statistics(gt, det, 4)
    assert s["precision"] == pytest.approx(1 / 3)
    assert s["num_false_positives"] == 2
    assert s["fp_per_frame"] == 0.5  # over the sequence's 4 frames, not the 1 with boxes
    assert s["recall"] == 1.0


def test_filtering_of_gt_and_detections():
    gt = boxes([(1, 1, 0, 0, 10, 10, 1, 1), (1, 2, 100, 0, 10, 10, 0, 1),  # conf 0: ignored
                (1, 3, 200, 0, 10, 10, 1, 7)], gt=True)  # static person (class 7)
    det = boxes([(1, -1, 0, 0, 10, 10, 0.1), (1, -1, 100, 0, 10, 10, 0.11),
                 (1, -1, 200, 0, 10, 10, 0.9)], gt=False)
    s = detection_statistics(gt, det, 1, min_score=0.1)  # keeps scores > 0.1 only
    assert (s["num_gt"], s["num_detections"], s["num_matches"]) == (1, 2, 0)
    s = detection_statistics(gt, det, 1)
    assert (s["num_gt"], s["num_detections"], s["num_matches"]) == (1, 3, 1)
    assert s["num_false_positives"] == 2  # a detection on a distractor is a false positive
    s = detection_statistics(gt, det, 1, eval_classes=None)
    assert (s["num_gt"], s["num_matches"]) == (2, 2)  # every class, still without conf 0


def test_empty_inputs_are_json_ready():
    s = detection_statistics(Boxes.empty(), Boxes.empty(), 5)
    json.dumps(s, allow_nan=False)
    assert s["recall"] is None and s["precision"] is None and s["mean_iou"] is None
    assert s["mean_miss_run"] is None and s["miss_run_histogram"] == []
    assert s["recall_by_visibility"] == [None] * 4 and s["fp_per_frame"] == 0.0


def test_frames_outside_the_sequence_are_refused():
    gt = boxes([(6, 1, 0, 0, 10, 10)], gt=True)
    with pytest.raises(ValueError, match="outside 1..5"):
        detection_statistics(gt, Boxes.empty(), 5)


# Reference ranges over the seven MOT17 train sequences, measured independently (FRCNN det.txt,
# scores > 0.1): (low, high, decimals the bounds are given to).
TABLE = {
    "recall": (0.35, 0.60, 2), "precision": (0.81, 0.99, 2), "mean_iou": (0.83, 0.91, 2),
    "mean_miss_run": (8, 88, 0), "p90_miss_run": (20, 191, 0), "fp_per_frame": (0.04, 2.8, 2),
}
VIS_TABLE = [(0.00, 0.07), (0.01, 0.13), (0.58, 0.82), (0.88, 1.00)]

# This implementation's matched counts (gt kept, detections kept, matches): a regression pin,
# not an external reference.
COUNTS = {
    "MOT17-02-FRCNN": (18581, 8013, 6485), "MOT17-04-FRCNN": (47557, 28230, 26367),
    "MOT17-05-FRCNN": (6917, 3758, 3636), "MOT17-09-FRCNN": (5325, 3019, 2999),
    "MOT17-10-FRCNN": (12839, 9507, 7701), "MOT17-11-FRCNN": (9436, 5913, 5674),
    "MOT17-13-FRCNN": (11642, 8154, 6793),
}


def in_table(value: float, low: float, high: float, decimals: int) -> bool:
    """Inside [low, high] once rounded to the precision the bounds are given to."""
    half = 0.5 * 10.0 ** -decimals
    return low - half <= value < high + half


def test_mot17_train_inside_reference_table(shared_data):
    dataset = get_dataset("mot17")
    names = dataset.sequences(shared_data)
    assert sorted(names) == sorted(COUNTS)
    outside = []
    for name in names:
        seq = dataset.load(shared_data, name)
        s = detection_statistics(seq.gt, seq.detections(), seq.info.length, min_score=0.1)
        json.dumps(s, allow_nan=False)
        assert (s["num_gt"], s["num_detections"], s["num_matches"]) == COUNTS[name]
        for key, (low, high, decimals) in TABLE.items():
            if not in_table(s[key], low, high, decimals):
                outside.append(f"{name} {key} {s[key]:.4f} not in {low}-{high}")
        for k, (low, high) in enumerate(VIS_TABLE):
            if not in_table(s["recall_by_visibility"][k], low, high, 2):
                outside.append(f"{name} vis bin {k} {s['recall_by_visibility'][k]:.4f}")
    assert not outside, "\n".join(outside)
