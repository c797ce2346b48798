"""Scorer internals: kernels against their numpy references, edge cases against TrackEval."""

from __future__ import annotations

import os
from dataclasses import replace

import numpy as np
import pytest

from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.rules import rules_for
from roadtrack.harness.scoring.evaldata import frame_offsets, prepare
from roadtrack.harness.scoring.score import score
from roadtrack.harness.scoring.similarity import pair_ious
from roadtrack.harness.scoring.sums import framewise_totals
from tests.tie_sequences import synthetic_sequence


@pytest.fixture(scope="module")
def reference():
    if os.environ.get("CI", "").lower() == "true":
        import trackeval  # noqa: F401
    pytest.importorskip("trackeval")
    from roadtrack.harness.scoring import reference

    return reference


def test_pair_iou_kernel_is_bit_identical_to_numpy() -> None:
    seq = synthetic_sequence(3)
    g_off = frame_offsets(seq.gt.frame, seq.length)
    t_off = frame_offsets(seq.tracker.frame, seq.length)
    fast_pairs, fast = pair_ious(seq.gt.xywh, seq.tracker.xywh, g_off, t_off, use_numba=True)
    ref_pairs, ref = pair_ious(seq.gt.xywh, seq.tracker.xywh, g_off, t_off, use_numba=False)
    assert np.array_equal(fast_pairs.rows, ref_pairs.rows)
    assert np.array_equal(fast_pairs.cols, ref_pairs.cols)
    assert np.array_equal(fast, ref)  # bitwise, not approximately
    assert (fast > 0).any() and (fast == 1).any()  # overlaps and exact duplicates exist


def test_pair_iou_degenerate_boxes() -> None:
    """Zero-area and identical boxes follow TrackEval's rules (IoU 0, IoU 1)."""
    a = np.array([[0, 0, 10, 10], [5, 5, 0, 4], [0, 0, 10, 10]], float)
    b = np.array([[0, 0, 10, 10], [5, 5, 10, 10], [20, 20, 1, 1]], float)
    off = np.array([0, 3])
    for use_numba in (True, False):
        _, sim = pair_ious(a, b, off, off, use_numba=use_numba)
        m = sim.reshape(3, 3)
        assert m[0, 0] == 1.0 and m[0, 2] == 0.0
        assert (m[1] == 0).all()  # a zero-width box overlaps nothing
        assert m[0, 1] == pytest.approx(25 / 175)


def test_framewise_totals_kernel_matches_sequential_python() -> None:
    rng = np.random.default_rng(0)
    values = rng.random((4, 1000)) * 1e3
    offsets = np.unique(np.concatenate([[0, 1000], rng.integers(0, 1000, 50)]))
    fast = framewise_totals(values, offsets, use_numba=True)
    slow = framewise_totals(values, offsets, use_numba=False)
    assert np.array_equal(fast, slow)
    # and this is frame by frame, in order, not numpy's pairwise sum
    manual = 0.0
    for a, b in zip(offsets[:-1], offsets[1:], strict=True):
        s = 0.0
        for v in values[0, a:b]:
            s += v
        manual += s
    assert fast[0] == manual
    assert manual != values[0].sum()  # which rounds differently here: the check can tell them apart


def _sequence_with(seq, **changes):
    return replace(seq, **changes)


@pytest.mark.parametrize("case", ["empty_tracker", "all_gt_ignored", "one_frame", "no_overlap"])
def test_edge_cases_identical_to_trackeval(case: str, reference) -> None:
    base = synthetic_sequence(5, length=20, name="EDGE")
    gt, trk = base.gt, base.tracker
    if case == "empty_tracker":
        seq = _sequence_with(base, tracker=Boxes.empty())
    elif case == "all_gt_ignored":
        seq = _sequence_with(base, gt=replace(gt, conf=np.zeros(len(gt))))
    elif case == "one_frame":
        seq = _sequence_with(base, gt=gt.select(gt.frame == 7), tracker=trk.select(trk.frame == 7))
    else:
        seq = _sequence_with(base, tracker=replace(trk, xywh=trk.xywh + 1000.0))
    rules = rules_for("MOT15")
    ours = score([seq], rules)
    theirs = reference.trackeval_inputs([seq], rules)
    expected = reference.summarize_trackeval(theirs["EDGE"])
    assert {k: ours.sequences["EDGE"][k] for k in expected} == expected
    expected = reference.summarize_trackeval(theirs["COMBINED_SEQ"])
    assert {k: ours.combined[k] for k in expected} == expected


def test_duplicate_ids_in_memory_are_refused() -> None:
    seq = synthetic_sequence(1)
    trk = seq.tracker
    dup = Boxes.sorted_by_frame(
        frame=np.concatenate([trk.frame, trk.frame[:1]]), id=np.concatenate([trk.id, trk.id[:1]]),
        xywh=np.vstack([trk.xywh, trk.xywh[:1]]), conf=np.ones(len(trk) + 1),
    )
    with pytest.raises(ValueError, match="more than once in frame"):
        prepare(seq.gt, dup, rules_for("MOT15"), seq.length, "SYN")


def test_distractor_preprocessing_removes_matched_tracker_boxes() -> None:
    """MOT17: a tracker box on a static person (class 7) is neither FP nor TP."""
    gt = Boxes.sorted_by_frame(
        frame=np.array([1, 1]), id=np.array([1, 2]),
        xywh=np.array([[0, 0, 10, 20], [50, 0, 10, 20]], float), conf=np.ones(2),
        cls=np.array([1, 7]), vis=np.ones(2),
    )
    trk = Boxes.sorted_by_frame(
        frame=np.array([1, 1]), id=np.array([1, 2]),
        xywh=np.array([[0, 0, 10, 20], [51, 0, 10, 20]], float), conf=np.ones(2),
    )
    from roadtrack.harness.scoring.score import SequenceInput

    mot17 = score([SequenceInput("S", gt, trk, 1)], rules_for("MOT17")).sequences["S"]
    mot15 = score([SequenceInput("S", gt, trk, 1)], rules_for("MOT15")).sequences["S"]
    assert (mot17["FP"], mot17["FN"], mot17["GT_Dets"]) == (0, 0, 1)
    assert (mot15["FP"], mot15["FN"], mot15["GT_Dets"]) == (0, 0, 2)  # MOT15: no classes
