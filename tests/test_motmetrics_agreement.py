"""Our scorer against py-motmetrics 1.4.0 on the same boxes: where they agree, how they differ.

py-motmetrics is the scorer most of the ecosystem uses; ours reproduces TrackEval 1.3.0 (the
MOTChallenge devkit). Both are fed the same boxes, motmetrics frame by frame with distance
1 - IoU and NaN where IoU < 0.5 (its MOTChallenge evaluation's `max_iou=0.5`). We compute that
matrix with numpy: `mm.distances.iou_matrix` calls `np.asfarray`, which numpy 2 removed.

- MOT15 (CEM on TUD-Campus, TUD-Stadtmitte): the raw gt and tracker boxes (MOT15 drops only gt
  marked conf 0, and these gt files have none), IoU computed here, independently of ours.
- MOT17 (Lif_T): the boxes *after* our preprocessing (distractor matches removed, pedestrian gt
  only), read from `prepare`'s SeqEval, with its IoU. That makes the comparison fair; it does
  not check the preprocessing itself (the TrackEval reference tests do).

What we found (docs/scoring.md, "Agreement with py-motmetrics", has the table):
- FP, FN, IDSW, MOTA, MOTP and Frag agree wherever the per-frame matchings agree, and IDF1,
  IDP, IDR agree everywhere (a global id assignment, independent of the frame matching).
- MT differs by definition: motmetrics counts a tracked ratio of exactly 0.8 as MT, TrackEval
  needs > 0.8 (MOT17-09 has one such gt: MT/PT 14/11 here, 15/10 in motmetrics).
- The matching differs on some sequences: motmetrics re-establishes an object's last
  correspondence from any earlier frame, greedily, before its Hungarian; TrackEval keeps only
  the previous frame's pairs (a +1000 bonus inside one Hungarian). On MOT17-05 that costs
  TrackEval one more IDSW (30 vs 29).
- Frag differs by definition only around frames without tracker boxes and gaps in a gt track
  (TrackEval steps over frames lacking gt or tracker boxes; motmetrics walks each object's own
  frames); the real gt tracks here have no such gaps, so there it agrees. Synthetic cases below.
"""

from __future__ import annotations

from dataclasses import dataclass

import motmetrics as mm
import numpy as np
import pandas as pd
import pytest

from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.rules import rules_for
from roadtrack.harness.scoring.evaldata import SeqEval, prepare
from roadtrack.harness.scoring.metrics.clear import clear_matches
from roadtrack.harness.scoring.score import SequenceInput, load_folder_inputs, score

MM_METRICS = [
    "num_false_positives",
    "num_misses",
    "num_switches",
    "mota",
    "motp",
    "mostly_tracked",
    "partially_tracked",
    "mostly_lost",
    "num_fragmentations",
    "idf1",
    "idp",
    "idr",
    "num_objects",
    "num_unique_objects",
]
MAX_DISTANCE = 0.5  # motmetrics' max_iou in its MOTChallenge evaluation: distance 1 - IoU
TOL = 1e-9

AGREE = ["TUD-Campus", "TUD-Stadtmitte", "MOT17-09-FRCNN"]
DIVERGE = "MOT17-05-FRCNN"
SOURCES = {
    "TUD-Campus": ("MOT15", "CEM"),
    "TUD-Stadtmitte": ("MOT15", "CEM"),
    "MOT17-09-FRCNN": ("MOT17", "Lif_T"),
    DIVERGE: ("MOT17", "Lif_T"),
}


def iou_xywh(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(n, m) IoU of top-left x, y, w, h boxes (plain numpy, not the scorer's code)."""
    a0, a1 = a[:, None, :2], a[:, None, :2] + a[:, None, 2:]
    b0, b1 = b[None, :, :2], b[None, :, :2] + b[None, :, 2:]
    wh = np.clip(np.minimum(a1, b1) - np.maximum(a0, b0), 0, None)
    inter = wh[..., 0] * wh[..., 1]
    union = a[:, None, 2] * a[:, None, 3] + b[None, :, 2] * b[None, :, 3] - inter
    return inter / union


def mm_distances(iou: np.ndarray) -> np.ndarray:
    """What `mm.distances.iou_matrix(..., max_iou=0.5)` returns, without its numpy-2 crash."""
    distance = 1 - iou
    return np.where(distance > MAX_DISTANCE, np.nan, distance)


def accumulate_boxes(gt: Boxes, tracker: Boxes, length: int) -> mm.MOTAccumulator:
    """Feed motmetrics every frame 1..length, empty ones too, with the original ids."""
    acc = mm.MOTAccumulator(auto_id=True)
    for f in range(1, length + 1):
        g, t = gt.frame == f, tracker.frame == f
        acc.update(gt.id[g], tracker.id[t], mm_distances(iou_xywh(gt.xywh[g], tracker.xywh[t])))
    return acc


def accumulate_seqeval(seq: SeqEval) -> mm.MOTAccumulator:
    """Feed motmetrics the preprocessed boxes: SeqEval's ids and IoU, frame by frame."""
    acc = mm.MOTAccumulator(auto_id=True)
    g_off, t_off = seq.gt_offsets, seq.tracker_offsets
    for f in range(seq.length):
        acc.update(
            seq.gt_id[g_off[f] : g_off[f + 1]],
            seq.tracker_id[t_off[f] : t_off[f + 1]],
            mm_distances(seq.pairs.block(seq.sim, f)),
        )
    return acc


def mm_summary(acc: mm.MOTAccumulator) -> pd.Series:
    return mm.metrics.create().compute(acc, metrics=MM_METRICS, name="seq").iloc[0]


def mm_pairs(acc: mm.MOTAccumulator) -> set[tuple[int, int, int]]:
    """(0-based frame, gt id, tracker id) of every motmetrics match (MATCH or SWITCH)."""
    ev = acc.mot_events
    ev = ev[ev.Type.isin(["MATCH", "SWITCH"])]
    frames = ev.index.get_level_values("FrameId")
    return set(zip(frames.astype(int), ev.OId.astype(int), ev.HId.astype(int), strict=True))


@dataclass
class Compared:
    ours: dict
    mm: pd.Series
    ours_pairs: set[tuple[int, int, int]]  # in the ids motmetrics was fed
    mm_pairs: set[tuple[int, int, int]]
    ratio: np.ndarray  # our tracked ratio per gt id (matched frames / frames present)


def compare(inp: SequenceInput, benchmark: str) -> Compared:
    rules = rules_for(benchmark)
    ours = score([inp], rules).sequences[inp.name]
    seq = prepare(inp.gt, inp.tracker, rules, inp.length, inp.name)
    if benchmark == "MOT15":
        kept = inp.gt.select(np.trunc(inp.gt.conf) != 0)
        acc = accumulate_boxes(kept, inp.tracker, inp.length)
        gt_label, tracker_label = np.unique(kept.id), np.unique(inp.tracker.id)
    else:
        acc = accumulate_seqeval(seq)
        gt_label, tracker_label = np.arange(seq.num_gt_ids), np.arange(seq.num_tracker_ids)
    match = clear_matches(seq)
    ok = match >= 0
    ours_pairs = set(
        zip(
            seq.frame_of_gt()[ok].tolist(),
            gt_label[seq.gt_id[ok]].tolist(),
            tracker_label[seq.tracker_id[match[ok]]].tolist(),
            strict=True,
        )
    )
    present = np.bincount(seq.gt_id, minlength=seq.num_gt_ids)
    ratio = np.bincount(seq.gt_id[ok], minlength=seq.num_gt_ids) / present
    return Compared(ours, mm_summary(acc), ours_pairs, mm_pairs(acc), ratio)


@pytest.fixture(scope="module")
def compared(shared_data) -> dict[str, Compared]:
    out = {}
    for name, (benchmark, tracker) in SOURCES.items():
        inputs = load_folder_inputs(
            benchmark,
            shared_data / benchmark / "train",
            shared_data / "reference" / tracker,
            [name],
        )
        out[name] = compare(inputs.sequences[0], benchmark)
    return out


# --- where they agree -------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "fp", "fn", "idsw"),
    [("TUD-Campus", 13, 150, 7), ("TUD-Stadtmitte", 45, 452, 7), ("MOT17-09-FRCNN", 54, 1451, 10)],
)
def test_clear_counts_and_mota_agree(compared, name, fp, fn, idsw):
    c = compared[name]
    assert (c.ours["FP"], c.ours["FN"], c.ours["IDSW"]) == (fp, fn, idsw)
    assert (c.mm.num_false_positives, c.mm.num_misses, c.mm.num_switches) == (fp, fn, idsw)
    assert c.ours["MOTA"] == pytest.approx(100 * c.mm.mota, abs=TOL)
    assert (c.mm.num_objects, c.mm.num_unique_objects) == (c.ours["GT_Dets"], c.ours["GT_IDs"])


@pytest.mark.parametrize("name", AGREE)
def test_frame_matchings_identical(compared, name):
    """Pair for pair, so the differences below on these sequences are definitions only."""
    c = compared[name]
    assert c.ours_pairs == c.mm_pairs
    assert len(c.ours_pairs) == c.ours["TP"]


@pytest.mark.parametrize("name", AGREE)
def test_motp_is_100_times_one_minus_mean_distance(compared, name):
    """motmetrics' motp is the mean distance 1 - IoU over matches; ours the mean IoU, in %."""
    c = compared[name]
    assert c.ours["MOTP"] == pytest.approx(100 * (1 - c.mm.motp), abs=TOL)
    assert c.mm.motp < 0.5  # a distance, not a similarity: the two read in opposite directions


@pytest.mark.parametrize("name", [*AGREE, DIVERGE])
def test_identity_metrics_agree_even_where_matching_differs(compared, name):
    c = compared[name]
    for ours, theirs in (("IDF1", "idf1"), ("IDP", "idp"), ("IDR", "idr")):
        assert c.ours[ours] == pytest.approx(100 * c.mm[theirs], abs=TOL), ours


@pytest.mark.parametrize(
    ("name", "frag"), [("TUD-Campus", 7), ("TUD-Stadtmitte", 6), ("MOT17-09-FRCNN", 7)]
)
def test_frag_agrees_on_gap_free_gt_tracks(compared, name, frag):
    c = compared[name]
    assert c.ours["Frag"] == c.mm.num_fragmentations == frag


# --- where they differ ------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "ours_mt_pt_ml", "mm_mt_pt_ml", "at_08"),
    [
        ("TUD-Campus", (1, 6, 1), (1, 6, 1), 0),
        ("TUD-Stadtmitte", (5, 4, 1), (5, 4, 1), 0),
        ("MOT17-09-FRCNN", (14, 11, 1), (15, 10, 1), 1),
    ],
)
def test_mt_threshold_differs_at_exactly_80_percent(
    compared, name, ours_mt_pt_ml, mm_mt_pt_ml, at_08
):
    """TrackEval: MT > 0.8, PT >= 0.2; motmetrics: MT >= 0.8, PT in [0.2, 0.8). Same ML."""
    c = compared[name]
    mt_pt_ml = (c.mm.mostly_tracked, c.mm.partially_tracked, c.mm.mostly_lost)
    assert (c.ours["MT"], c.ours["PT"], c.ours["ML"]) == ours_mt_pt_ml
    assert mt_pt_ml == mm_mt_pt_ml
    r = c.ratio
    assert int(np.sum(r == 0.8)) == at_08
    assert c.ours["MT"] == int(np.sum(r > 0.8))
    assert c.mm.mostly_tracked == int(np.sum(r >= 0.8))
    assert c.ours["ML"] == c.mm.mostly_lost == int(np.sum(r < 0.2))


def test_matching_diverges_on_mot17_05(compared):
    """motmetrics re-pairs an object with its last hypothesis from any earlier frame.

    At 0-based frame 330 gt 32 (relabelled) was last matched to tracker 17 at frame 319, then
    missed; TrackEval sees no previous-frame pair and gives 17 to gt 35 (higher IoU: a switch
    from 25), motmetrics restores 32-17. Same FP, FN and IDF1; IDSW 30 here, 29 there.
    """
    c = compared[DIVERGE]
    assert (c.ours["FP"], c.ours["FN"]) == (c.mm.num_false_positives, c.mm.num_misses) == (73, 2651)
    assert (c.ours["IDSW"], c.mm.num_switches) == (30, 29)
    gt_dets = c.ours["GT_Dets"]
    assert c.ours["MOTA"] == pytest.approx(100 * c.mm.mota - 100 / gt_dets, abs=TOL)
    assert c.ours["MOTP"] != pytest.approx(100 * (1 - c.mm.motp), abs=1e-6)
    only_mm, only_ours = c.mm_pairs - c.ours_pairs, c.ours_pairs - c.mm_pairs
    assert len(only_mm) == len(only_ours) == 7
    first = min(f for f, _, _ in only_mm | only_ours)
    assert first == 330
    # Up to `first` both matched identically, so `ours_pairs` is motmetrics' history too.
    for _, gt, tracker in (p for p in only_mm if p[0] == first):
        earlier = sorted((f, t) for f, g, t in c.ours_pairs if g == gt and f < first)
        last_frame, last_tracker = earlier[-1]
        assert last_tracker == tracker  # motmetrics carried the old correspondence forward
        assert last_frame < first - 1  # across frames where the gt was missed
    assert (first, 32, 17) in only_mm and (first, 35, 17) in only_ours


# --- definitions, on minimal synthetic sequences (TrackEval agrees with ours on each) ----------


def _boxes(rows: list[tuple[int, int, float]]) -> Boxes:
    """(frame, id, x) rows: 10 x 10 boxes at (x, 0)."""
    a = np.array(rows, float).reshape(-1, 3)
    xywh = np.column_stack(
        [a[:, 2], np.zeros(len(a)), np.full(len(a), 10.0), np.full(len(a), 10.0)]
    )
    return Boxes.sorted_by_frame(
        frame=a[:, 0].astype(np.int64), id=a[:, 1].astype(np.int64), xywh=xywh, conf=np.ones(len(a))
    )


FAR = 100.0
SYNTHETIC = {
    # gt 1 in frames 1-4, tracked in 1, 2, 4; frame 3 has no tracker box at all. TrackEval skips
    # frames lacking gt or tracker boxes without touching its state: no fragmentation.
    "frame-without-tracker-boxes": (
        [(f, 1, 0) for f in (1, 2, 3, 4)],
        [(f, 7, 0) for f in (1, 2, 4)],
        4,
        {"Frag": 0},
        {"num_fragmentations": 1},
    ),
    # The same, with a false positive elsewhere in frame 3: now both count one fragmentation.
    "frame-with-a-far-fp": (
        [(f, 1, 0) for f in (1, 2, 3, 4)],
        [(f, 7, 0) for f in (1, 2, 4)] + [(3, 8, FAR)],
        4,
        {"Frag": 1},
        {"num_fragmentations": 1},
    ),
    # gt 1 not annotated in frame 3 (other boxes are): TrackEval restarts its track, motmetrics
    # only walks the frames where gt 1 exists.
    "gap-in-gt-track": (
        [(f, 1, 0) for f in (1, 2, 4)] + [(3, 2, FAR)],
        [(f, 7, 0) for f in (1, 2, 3, 4)] + [(3, 8, FAR)],
        4,
        {"Frag": 1},
        {"num_fragmentations": 0},
    ),
    # Tracked in 4 of 5 frames: ratio exactly 0.8.
    "tracked-80-percent": (
        [(f, 1, 0) for f in range(1, 6)],
        [(f, 7, 0) for f in range(1, 5)] + [(5, 8, FAR)],
        5,
        {"MT": 0, "PT": 1},
        {"mostly_tracked": 1, "partially_tracked": 0},
    ),
    # Tracker 7 on gt 1 in frame 1; gt 1 missed in frame 2; in frame 3 tracker 7 overlaps gt 1
    # (IoU 0.82) and gt 2 (IoU 1). TrackEval: no previous-frame pair, so the best IoU, 2-7:
    # gt 2 MT, gt 1 PT (1 of 3). motmetrics restores 1-7 before its Hungarian: gt 1 PT (2 of 3,
    # with a fragmentation), gt 2 missed: ML.
    "carry-forward-across-a-miss": (
        [(1, 1, 0), (2, 1, 0), (3, 1, 0), (3, 2, 1)],
        [(1, 7, 0), (2, 8, FAR), (3, 7, 1)],
        3,
        {"MT": 1, "PT": 1, "ML": 0, "Frag": 0},
        {"mostly_tracked": 0, "partially_tracked": 1, "mostly_lost": 1, "num_fragmentations": 1},
    ),
}


def _synthetic(case: str) -> SequenceInput:
    gt_rows, tracker_rows, length, _, _ = SYNTHETIC[case]
    return SequenceInput(case, _boxes(gt_rows), _boxes(tracker_rows), length)


@pytest.mark.parametrize("case", list(SYNTHETIC))
def test_synthetic_definitions_differ(case):
    _, _, _, ours_expected, mm_expected = SYNTHETIC[case]
    inp = _synthetic(case)
    ours = score([inp], rules_for("MOT15")).sequences[case]
    theirs = mm_summary(accumulate_boxes(inp.gt, inp.tracker, inp.length))
    assert {k: ours[k] for k in ours_expected} == ours_expected
    assert {k: int(theirs[k]) for k in mm_expected} == mm_expected
    # FP and FN agree in every case, whatever the matching.
    assert (ours["FP"], ours["FN"]) == (theirs.num_false_positives, theirs.num_misses)


@pytest.mark.parametrize("case", list(SYNTHETIC))
def test_synthetic_expectations_are_trackevals(case):
    pytest.importorskip("trackeval")
    from roadtrack.harness.scoring.reference import summarize_trackeval, trackeval_inputs

    _, _, _, ours_expected, _ = SYNTHETIC[case]
    te = summarize_trackeval(trackeval_inputs([_synthetic(case)], rules_for("MOT15"))[case])
    assert {k: te[k] for k in ours_expected} == ours_expected
