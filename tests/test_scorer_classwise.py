"""The class-wise scorer against TrackEval 1.3.0's Kitti2DBox, value for value (==).

KITTI tracking files are generated here (seeded): cars, vans, pedestrians, sitting persons,
cyclists, trucks and DontCare regions; gt occluded 0..3 and truncated 0..2; a tracker that
jitters, switches ids, misses, adds false positives (small ones, ones inside DontCare, ones on
vans, persons and difficult gt), mistakes classes, and repeats boxes exactly (ties). Corners
carry KITTI's 6 decimals, so using x + w instead of the file's right edge would show. TrackEval
reads the files; our Boxes are parsed from the same strings with float(), so both see the same
doubles. (datasets/kitti.py's reader is not used: the test depends on the scorer only.)
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pytest

from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.classes import KITTI_CLASS_MAP
from roadtrack.datasets.rules import classwise_rules_for
from roadtrack.harness.scoring.classwise import (
    CLASS_AVERAGED,
    DET_AVERAGED,
    ClassSequenceInput,
    prepare_class,
    score_classwise,
)
from roadtrack.harness.scoring.metrics.base import Metric
from roadtrack.harness.scoring.score import default_metrics

KITTI = classwise_rules_for("KITTI")
TRACKER = "tracker"


@pytest.fixture(scope="module")
def reference():
    if os.environ.get("CI", "").lower() == "true":
        import trackeval  # noqa: F401 - on CI the test extra must be there
    pytest.importorskip("trackeval")
    from roadtrack.harness.scoring import reference

    return reference


# --- KITTI tracking files -------------------------------------------------------------------

@dataclass(frozen=True)
class Row:
    """One label_02 row: 0-based frame, id, type, truncated, occluded, corners as text."""

    frame: int
    id: int
    type: str
    ltrb: tuple[str, str, str, str]
    truncated: int = 0
    occluded: int = 0
    score: str | None = None  # tracker rows only

    def line(self) -> str:
        head = f"{self.frame} {self.id} {self.type} {self.truncated} {self.occluded} -1.570796"
        tail = " 1.520000 1.640000 3.850000 2.320000 1.710000 13.410000 -1.570796"
        return f"{head} {' '.join(self.ltrb)}{tail}" + (f" {self.score}" if self.score else "")


def _f6(value: float) -> str:
    return f"{value:.6f}"


def write_kitti(path: Path, rows: list[Row]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("".join(r.line() + "\n" for r in rows))


def read_kitti(path: Path, is_gt: bool) -> tuple[Boxes, Boxes]:
    """(boxes, DontCare regions) from a label file, numbers parsed with float() like TrackEval.

    frame + 1; xywh (l, t, r - l, b - t); corners as read; class ids of KITTI_CLASS_MAP; gt
    conf 0 where occluded > 2 or truncated > 0 (TrackEval's "difficult"), tracker conf = score.
    Rows with a negative id are dropped, except DontCare (TrackEval keeps those as regions).
    """
    cols: dict[str, list] = {k: [] for k in ("frame", "id", "cls", "conf", "ltrb", "row")}
    regions: dict[str, list] = {"frame": [], "ltrb": []}
    for n, text in enumerate(path.read_text().splitlines()):
        f = text.split()
        frame, ident, kind = int(float(f[0])) + 1, int(float(f[1])), f[2].lower()
        ltrb = [float(v) for v in f[6:10]]
        if kind == "dontcare":
            regions["frame"].append(frame)
            regions["ltrb"].append(ltrb)
            continue
        if ident < 0:
            continue
        if is_gt:
            conf = 0.0 if int(float(f[4])) > 2 or int(float(f[3])) > 0 else 1.0
        else:
            conf = float(f[17])
        for key, value in (("frame", frame), ("id", ident), ("ltrb", ltrb), ("row", n),
                           ("cls", KITTI_CLASS_MAP.id_of(kind)), ("conf", conf)):
            cols[key].append(value)
    return _boxes(cols), _boxes(regions)


def _boxes(cols: dict[str, list]) -> Boxes:
    n = len(cols["frame"])
    ltrb = np.array(cols["ltrb"], float).reshape(n, 4)
    xywh = np.column_stack([ltrb[:, :2], ltrb[:, 2:] - ltrb[:, :2]])
    return Boxes.sorted_by_frame(
        frame=np.array(cols["frame"], np.int64),
        id=np.array(cols.get("id", [-1] * n), np.int64),
        xywh=xywh, conf=np.array(cols.get("conf", [1.0] * n), float),
        cls=np.array(cols.get("cls", [-1] * n), np.int64), vis=np.ones(n),
        row=np.array(cols.get("row", [-1] * n), np.int64), corners=ltrb,
    )


def write_dataset(root: Path, sequences: dict[str, tuple[list[Row], list[Row], int]]
                  ) -> tuple[Path, Path, list[ClassSequenceInput]]:
    """KITTI layout (label_02/<SEQ>.txt, <tracker>/data/<SEQ>.txt) and our inputs from it."""
    gt_root, tracker_dir = root / "gt", root / TRACKER / "data"
    inputs = []
    for name, (gt_rows, tracker_rows, length) in sequences.items():
        write_kitti(gt_root / "label_02" / f"{name}.txt", gt_rows)
        write_kitti(tracker_dir / f"{name}.txt", tracker_rows)
        gt, ignored = read_kitti(gt_root / "label_02" / f"{name}.txt", is_gt=True)
        tracker, _ = read_kitti(tracker_dir / f"{name}.txt", is_gt=False)
        inputs.append(ClassSequenceInput(name, gt, tracker, ignored, length))
    return gt_root, tracker_dir, inputs


# --- a seeded scene and an imperfect tracker --------------------------------------------------

KINDS = ["Car", "Car", "Car", "Van", "Van", "Pedestrian", "Pedestrian", "Person", "Cyclist",
         "Truck"]
# What the tracker calls each kind (the rest of the time it keeps the kind).
CONFUSED = {"Van": "Car", "Person": "Pedestrian", "Cyclist": "Pedestrian", "Truck": "Car",
            "Car": "Van", "Pedestrian": "Cyclist"}


def kitti_scene(seed: int, length: int = 60, n_objects: int = 16
                ) -> tuple[list[Row], list[Row], int]:
    """(gt rows, tracker rows, seqmap length) of one generated sequence."""
    rng = np.random.default_rng(seed)
    gt: list[Row] = []
    trk: list[Row] = []
    regions = []
    for _ in range(3):  # static DontCare regions, present in a span of frames
        x, y = rng.uniform(0, 900), rng.uniform(100, 300)
        box = (x, y, x + rng.uniform(40, 160), y + rng.uniform(30, 100))
        a = int(rng.integers(0, length - 10))
        regions.append((box, a, int(rng.integers(a + 5, length))))
    next_id = [1000]

    def fresh() -> int:
        next_id[0] += 1
        return next_id[0]

    tracks = []
    for obj in range(n_objects):
        kind = KINDS[int(rng.integers(len(KINDS)))]
        tall = kind in ("Pedestrian", "Person", "Cyclist")
        w, h = (rng.uniform(15, 45), rng.uniform(18, 110)) if tall else (
            rng.uniform(40, 160), rng.uniform(18, 90))
        # Near the left edge, x + (r - x) == r fails for some 5 % of boxes: corners matter.
        near_edge = rng.random() < 0.3
        x, y = rng.uniform(0.5, 30) if near_edge else rng.uniform(0, 1100), rng.uniform(120, 280)
        v = rng.normal(0, 0.5 if near_edge else 4, 2)
        start = int(rng.integers(0, length - 5))
        stop = int(rng.integers(start + 3, length + 1))
        integer = rng.random() < 0.2  # whole-pixel boxes: exact ties with the duplicates below
        tracks.append((obj, kind, w, h, x, y, v, start, stop, integer))
    # Tracker ids: switches to a fresh id, and one swap between two objects.
    base = {obj: 100 + obj for obj in range(n_objects)}
    switch = {obj: (int(rng.integers(t[7], t[8])), fresh()) for obj, t in enumerate(tracks)
              if rng.random() < 0.3}
    swap_a, swap_b = (int(v) for v in rng.choice([o for o in base if o not in switch], 2,
                                                 replace=False))
    swap_at = int(rng.integers(0, length))
    wrong = {obj: rng.random() < 0.35 for obj in base}  # this object's tracker class is off

    def tracker_id(obj: int, f: int) -> int:
        if obj in switch and f >= switch[obj][0]:
            return switch[obj][1]
        if f >= swap_at and obj in (swap_a, swap_b):
            return base[swap_b if obj == swap_a else swap_a]
        return base[obj]

    for f in range(length):
        for box, a, b in regions:
            if a <= f <= b:
                gt.append(Row(f, -1, "DontCare", tuple(_f6(c) for c in box), -1, -1))
        for obj, kind, w, h, x0, y0, v, start, stop, integer in tracks:
            if not start <= f < stop:
                continue
            x, y = x0 + v[0] * (f - start), y0 + v[1] * (f - start)
            box = np.array([x, y, x + w, y + h])
            if integer:
                box = np.round(box)
            occluded = int(rng.choice([0, 0, 0, 1, 2, 3]))
            truncated = int(rng.choice([0, 0, 0, 0, 0, 1, 2]))
            gt.append(Row(f, obj, kind, tuple(_f6(c) for c in box), truncated, occluded))
            if rng.random() < 0.12:  # missed
                continue
            name = CONFUSED[kind] if wrong[obj] and rng.random() < 0.8 else kind
            noisy = box if integer else box + rng.normal(0, 0.04, 4) * [w, h, w, h]
            tid = tracker_id(obj, f)
            trk.append(Row(f, tid, name, tuple(_f6(c) for c in noisy), score=_f6(rng.random())))
            if integer and rng.random() < 0.3:  # an exact duplicate: a tie in every matching
                trk.append(Row(f, tid + 5000, name, tuple(_f6(c) for c in box),
                               score=_f6(rng.random())))
        for _ in range(int(rng.integers(0, 4))):  # false positives
            kind = ["Car", "Pedestrian"][int(rng.integers(2))]
            u = rng.random()
            if u < 0.3:  # small: some at exactly 25 or 26 px, most around them
                t = float(np.round(rng.uniform(120, 300), 6))
                h = float(rng.choice([25.0, 26.0, rng.uniform(20, 30)]))
                x = rng.uniform(0, 1100)
                box = (x, t, x + rng.uniform(15, 60), t + h)
            elif u < 0.6 and regions:  # partly or mostly inside a DontCare region
                (rx0, ry0, rx1, ry1), _, _ = regions[int(rng.integers(len(regions)))]
                w, h = rng.uniform(20, 60), rng.uniform(30, 60)
                inside = rng.uniform(0.3, 0.9)
                x = rx0 - (1 - inside) * w
                box = (x, ry0, x + w, ry0 + h)
            else:
                x, y = rng.uniform(0, 1100), rng.uniform(100, 300)
                box = (x, y, x + rng.uniform(20, 120), y + rng.uniform(30, 90))
            trk.append(Row(f, fresh(), kind, tuple(_f6(c) for c in box),
                           score=_f6(rng.random())))
        if rng.random() < 0.1:  # a negative id: TrackEval drops it, so must we
            trk.append(Row(f, -1, "Car", ("10.000000", "150.000000", "90.000000", "200.000000"),
                           score="0.5"))
    return gt, trk, length + int(rng.integers(0, 3))  # some trailing empty frames


# --- comparisons ----------------------------------------------------------------------------

def _assert_identical(ours: dict, theirs: dict, where: str) -> int:
    mismatched = {k: (ours[k], v) for k, v in theirs.items() if ours[k] != v}
    assert not mismatched, f"{where}: differs from TrackEval: {mismatched}"
    return len(theirs)


def assert_identical_to_trackeval(reference, gt_root: Path, tracker_dir: Path,
                                  inputs: list[ClassSequenceInput],
                                  classes: tuple[str, ...] = ("car", "pedestrian")) -> int:
    """Every value of every class, sequence, COMBINED and both class averages; returns how
    many values were compared."""
    ours = score_classwise(inputs, KITTI, classes).to_json()
    lengths = {s.name: s.length for s in inputs}
    theirs = reference.summarize_trackeval_kitti(
        reference.trackeval_kitti_folder(gt_root, tracker_dir, classes, lengths))
    compared = 0
    for cls in classes:
        for seq in lengths:
            compared += _assert_identical(ours["classes"][cls]["sequences"][seq],
                                          theirs["classes"][cls]["sequences"][seq],
                                          f"{cls} {seq}")
        compared += _assert_identical(ours["classes"][cls]["combined"],
                                      theirs["classes"][cls]["combined"], f"{cls} COMBINED")
    for key in (CLASS_AVERAGED, DET_AVERAGED):
        compared += _assert_identical(ours["class_averages"][key], theirs["class_averages"][key],
                                      key)
    compared += _assert_identical(ours["combined"], theirs["combined"], "combined")
    return compared


@pytest.mark.parametrize("seed", [0, 1])
def test_generated_kitti_identical_to_trackeval(tmp_path: Path, reference, seed: int) -> None:
    names = [f"{n:04d}" for n in range(4)]
    scenes = {name: kitti_scene(10 * seed + k) for k, name in enumerate(names)}
    gt_root, tracker_dir, inputs = write_dataset(tmp_path, scenes)
    compared = assert_identical_to_trackeval(reference, gt_root, tracker_dir, inputs)
    print(f"seed {seed}: {compared} values identical to TrackEval")
    assert compared == (2 * (4 + 1) + 3) * 18  # 2 classes x (4 sequences + COMBINED), 3 rows
    # The scenes must exercise what they are for.
    scores = score_classwise(inputs, KITTI)
    car, ped = scores.classes["car"].combined, scores.classes["pedestrian"].combined
    for row in (car, ped):
        assert row["IDSW"] > 0 and row["FP"] > 0 and row["FN"] > 0 and row["Frag"] > 0
    assert scores.class_averages[CLASS_AVERAGED]["MOTA"] != scores.combined["MOTA"]
    # Top-level rows per sequence: the classes' raw fields combined (detection-averaged).
    for seq, row in scores.sequences.items():
        for key in ("TP", "FP", "FN", "IDSW", "GT_Dets", "IDTP"):
            assert row[key] == sum(scores.classes[c].sequences[seq][key] for c in scores.classes)


def _preprocess_counts(inputs: list[ClassSequenceInput]) -> dict[str, tuple[int, int]]:
    """(tracker boxes of the class, those kept) per class: preprocessing must remove some."""
    out = {}
    for cls in ("car", "pedestrian"):
        given = kept = 0
        for s in inputs:
            given += int(np.sum(s.tracker.cls == KITTI_CLASS_MAP.id_of(cls)))
            kept += prepare_class(s.gt, s.tracker, s.ignored, KITTI, cls, s.length,
                                  s.name).num_tracker_dets
        out[cls] = (given, kept)
    return out


def test_generated_scenes_need_every_preprocessing_rule(tmp_path: Path) -> None:
    """Leaving out any one rule changes the scores: the equality test above can tell."""
    scenes = {f"{n:04d}": kitti_scene(n) for n in range(4)}
    _, _, inputs = write_dataset(tmp_path, scenes)
    counts = _preprocess_counts(inputs)
    assert all(kept < given for given, kept in counts.values())
    full = score_classwise(inputs, KITTI).to_json()
    no_height = score_classwise(inputs, replace(KITTI, min_height=0.0)).to_json()
    no_regions = score_classwise([replace(s, ignored=None) for s in inputs], KITTI).to_json()
    no_distractors = score_classwise(inputs, replace(KITTI, classes=replace(
        KITTI_CLASS_MAP, distractors={}))).to_json()
    for other in (no_height, no_regions, no_distractors):
        assert other["combined"]["FP"] > full["combined"]["FP"]
    # x + (r - x) is not always r: the file's corners are not the doubles xywh would give.
    derived = [(b.xywh[:, :2] + b.xywh[:, 2:] != b.corners[:, 2:]).any(axis=1).sum()
               for s in inputs for b in (s.gt, s.tracker)]
    assert sum(derived) > 10


def test_corners_are_used_as_given(reference) -> None:
    """IoU from the file's corners, as TrackEval's x0y0x1y1: not from x + w."""
    from roadtrack.harness.scoring.similarity import box_iou_pairs

    r = 112.345679
    lefts = [float(f"{v:.6f}") for v in np.arange(0.5, 9.0, 0.013)]
    inexact = [v for v in lefts if v + (r - v) != r]
    assert inexact  # about one left edge in twenty
    ltrb = np.array([[inexact[0], 100.0, r, 160.0], [inexact[1], 100.0, r, 160.0]])
    xywh = np.column_stack([ltrb[:, :2], ltrb[:, 2:] - ltrb[:, :2]])

    def boxes(k: int, corners: bool) -> Boxes:
        return Boxes(np.array([1]), np.array([k]), xywh[k : k + 1], np.ones(1), np.array([1]),
                     np.ones(1), np.array([-1]), ltrb[k : k + 1] if corners else None)

    exact = prepare_class(boxes(0, True), boxes(1, True), None, KITTI, "car", 1, "S").sim
    summed = prepare_class(boxes(0, False), boxes(1, False), None, KITTI, "car", 1, "S").sim
    import trackeval

    theirs = trackeval.datasets._base_dataset._BaseDataset._calculate_box_ious(
        ltrb[:1], ltrb[1:], box_format="x0y0x1y1")
    assert exact[0] == theirs[0, 0] == box_iou_pairs(ltrb[:1], ltrb[1:], ltrb=True)[0]
    assert summed[0] != exact[0]


# --- hand-made cases a wrong implementation fails ---------------------------------------------

def _box(left: float, top: float, right: float, bottom: float) -> tuple[str, str, str, str]:
    return (_f6(left), _f6(top), _f6(right), _f6(bottom))


def _hand_made() -> dict[str, tuple[list[Row], list[Row], int]]:
    """One rule per frame (0-based): see test_hand_made_cases for what each frame checks."""
    dontcare = _box(500, 100, 600, 200)
    gt = [
        Row(0, -1, "DontCare", dontcare, -1, -1),
        Row(0, 1, "Car", _box(0, 100, 100, 160)),  # matched, keeps frame 0 non-trivial
        Row(1, 2, "Van", _box(200, 100, 300, 160)),
        Row(3, 3, "Car", _box(400, 100, 440, 120)),  # 20 px tall, scored
        Row(4, 4, "Car", _box(700, 100, 800, 160), occluded=3),  # difficult
        Row(4, 5, "Car", _box(900, 100, 1000, 160), truncated=1),  # difficult
        Row(5, 6, "Person", _box(100, 100, 130, 180)),  # sitting person: pedestrian distractor
    ]
    trk = [
        Row(0, 10, "Car", _box(0, 100, 100, 160), score="0.9"),
        Row(0, 11, "Car", _box(460, 100, 560, 200), score="0.9"),  # 60 % inside DontCare
        Row(0, 12, "Car", _box(560, 100, 660, 200), score="0.9"),  # 40 % inside: FP
        Row(1, 13, "Car", _box(201, 100, 301, 160), score="0.9"),  # on a van: neither
        Row(2, 14, "Car", _box(0, 300, 50, 325), score="0.9"),  # 25 px, unmatched: removed
        Row(2, 15, "Pedestrian", _box(100, 300, 120, 326), score="0.9"),  # 26 px: FP
        Row(3, 16, "Car", _box(400, 100, 440, 120), score="0.9"),  # 20 px, matched: TP
        Row(4, 17, "Car", _box(700, 100, 800, 160), score="0.9"),  # on difficult: neither
        Row(4, 18, "Car", _box(900, 100, 1000, 160), score="0.9"),  # on difficult: neither
        Row(5, 19, "Pedestrian", _box(100, 100, 130, 180), score="0.9"),  # on a person
        Row(5, 20, "Car", _box(100, 100, 130, 180), score="0.9"),  # a car on a person: FP
    ]
    return {"0000": (gt, trk, 6)}


def test_hand_made_cases(tmp_path: Path) -> None:
    _, _, inputs = write_dataset(tmp_path, _hand_made())
    scores = score_classwise(inputs, KITTI)
    car = scores.classes["car"].sequences["0000"]
    ped = scores.classes["pedestrian"].sequences["0000"]
    # car: TP frame 0 and frame 3 (the 20 px box); FP the 40 % box and the car on a person.
    assert (car["TP"], car["FP"], car["FN"], car["GT_Dets"]) == (2, 2, 0, 2)
    # pedestrian: the 26 px box is FP; the one on a sitting person is nothing.
    assert (ped["TP"], ped["FP"], ped["FN"], ped["GT_Dets"]) == (0, 1, 0, 0)
    s = inputs[0]
    kept = prepare_class(s.gt, s.tracker, s.ignored, KITTI, "car", s.length, s.name)
    assert kept.num_tracker_dets == 4 and kept.num_gt_dets == 2
    # Over classes, detection-averaged: the sums of both.
    assert scores.combined["FP"] == 3 and scores.class_averages[CLASS_AVERAGED]["FP"] == 3
    assert scores.combined["GT_Dets"] == 2


def test_ioa_and_height_thresholds_exactly() -> None:
    """60 % inside an ignored region is removed, 40 % kept; 25 px removed, 26 px kept."""
    def boxes(frame, ltrb, cls=1, conf=1.0):
        ltrb = np.array(ltrb, float)
        n = len(ltrb)
        return Boxes.sorted_by_frame(
            frame=np.full(n, frame), id=np.arange(n), conf=np.full(n, conf),
            xywh=np.column_stack([ltrb[:, :2], ltrb[:, 2:] - ltrb[:, :2]]),
            cls=np.full(n, cls), vis=np.ones(n), row=np.full(n, -1), corners=ltrb)

    region = boxes(1, [[0, 0, 100, 100]], cls=-1)
    tracker = boxes(1, [[-40, 0, 60, 50], [-60, 0, 40, 50], [200, 0, 230, 25], [300, 0, 330, 26]])
    seq = prepare_class(Boxes.empty(), tracker, region, KITTI, "car", 1, "S")
    assert seq.num_tracker_dets == 2  # the 40 % box and the 26 px box
    # A matched small box stays: it is a TP, not removed.
    gt = boxes(1, [[200, 0, 230, 20]])
    small = boxes(1, [[200, 0, 230, 20]])
    seq = prepare_class(gt, small, None, KITTI, "car", 1, "S")
    assert (seq.num_gt_dets, seq.num_tracker_dets) == (1, 1)


def test_hand_made_cases_identical_to_trackeval(tmp_path: Path, reference) -> None:
    """Also with no pedestrian at all in gt or tracker: an empty class, as TrackEval has it."""
    scenes = _hand_made()
    gt, trk, length = scenes["0000"]
    cars_only = (
        [r for r in gt if r.type in ("Car", "Van", "DontCare")],
        [r for r in trk if r.type == "Car"], length,
    )
    scenes = scenes | {"0001": cars_only}
    gt_root, tracker_dir, inputs = write_dataset(tmp_path, scenes)
    compared = assert_identical_to_trackeval(reference, gt_root, tracker_dir, inputs)
    assert compared == (2 * (2 + 1) + 3) * 18
    only = [i for i in inputs if i.name == "0001"]
    gt_root, tracker_dir, _ = write_dataset(tmp_path / "empty", {"0001": cars_only})
    compared = assert_identical_to_trackeval(reference, gt_root, tracker_dir, only)
    assert compared == (2 * (1 + 1) + 3) * 18
    scores = score_classwise(only, KITTI)
    assert scores.classes["pedestrian"].combined["GT_Dets"] == 0
    assert scores.classes["pedestrian"].combined["Dets"] == 0


def test_one_class_and_json_layout(tmp_path: Path) -> None:
    _, _, inputs = write_dataset(tmp_path, {"0000": kitti_scene(3, length=20)})
    only_car = score_classwise(inputs, KITTI, ["car"])
    both = score_classwise(inputs, KITTI)
    out = only_car.to_json()
    assert list(out) == ["sequences", "combined", "classes", "class_averages"]
    assert list(out["classes"]) == ["car"]
    assert list(out["class_averages"]) == [CLASS_AVERAGED, DET_AVERAGED]
    assert out["classes"]["car"] == both.to_json()["classes"]["car"]
    # One class: both averages are that class's combined row.
    for key in (CLASS_AVERAGED, DET_AVERAGED):
        assert out["class_averages"][key] == out["classes"]["car"]["combined"]
    assert out["combined"] == out["class_averages"][DET_AVERAGED]
    assert out["sequences"]["0000"] == out["classes"]["car"]["sequences"]["0000"]
    with pytest.raises(ValueError, match="not scored"):
        score_classwise(inputs, KITTI, ["van"])
    with pytest.raises(ValueError, match="unknown class"):
        score_classwise(inputs, KITTI, ["bus"])


def test_class_averaged_combination_is_trackevals_rule() -> None:
    """Integer fields summed, floats the mean of the classes' final values (unscaled)."""
    metrics: list[Metric] = default_metrics()
    clear = next(m for m in metrics if m.name == "CLEAR")
    a = {"TP": 8, "FN": 2, "FP": 1, "IDSW": 1, "MT": 1, "PT": 0, "ML": 0, "Frag": 0,
         "MOTP_sum": 6.0}
    b = {"TP": 1, "FN": 9, "FP": 0, "IDSW": 0, "MT": 0, "PT": 0, "ML": 1, "Frag": 0,
         "MOTP_sum": 0.5}
    avg = clear.combine_classes_class_averaged([clear.final(a), clear.final(b)])
    assert avg["MOTA"] == np.mean([0.6, 0.1]) and avg["FP"] == 1 and avg["TP"] == 9
    assert clear.report(avg)["MOTA"] == 100 * float(np.mean([0.6, 0.1]))


def test_harness_score_kitti_files_identical_to_trackeval(tmp_path: Path, reference) -> None:
    """`harness score --benchmark KITTI` end to end: KITTI's own files, the adapter's reader
    (datasets/kitti.py) and the JSON other tools read, every value against TrackEval."""
    from roadtrack.harness.cli import main

    scenes = {f"{n:04d}": kitti_scene(100 + n, length=40) for n in range(3)}
    gt_root, tracker_dir, inputs = write_dataset(tmp_path, scenes)
    (gt_root / "evaluate_tracking.seqmap.training").write_text(
        "".join(f"{s.name} empty 000000 {s.length:06d}\n" for s in inputs))
    out = tmp_path / "scores.json"
    assert main(["score", "--benchmark", "KITTI", "--gt-root", str(gt_root), "--tracker-dir",
                 str(tracker_dir), "--classes", "car,pedestrian", "--json", str(out),
                 "--quiet"]) == 0
    ours = json.loads(out.read_text())
    assert set(ours) == {"sequences", "combined", "classes", "class_averages"}
    theirs = reference.summarize_trackeval_kitti(reference.trackeval_kitti_folder(
        gt_root, tracker_dir, ("car", "pedestrian"), {s.name: s.length for s in inputs}))
    compared = 0
    for cls in ("car", "pedestrian"):
        for seq in scenes:
            compared += _assert_identical(ours["classes"][cls]["sequences"][seq],
                                          theirs["classes"][cls]["sequences"][seq], seq)
        compared += _assert_identical(ours["classes"][cls]["combined"],
                                      theirs["classes"][cls]["combined"], cls)
    for key in (CLASS_AVERAGED, DET_AVERAGED):
        compared += _assert_identical(ours["class_averages"][key], theirs["class_averages"][key],
                                      key)
    assert compared == (2 * 4 + 2) * 18
    # without --classes a benchmark with classes is scored class by class all the same
    assert main(["score", "--benchmark", "KITTI", "--gt-root", str(gt_root / "label_02"),
                 "--tracker-dir", str(tracker_dir), "--json", str(out), "--quiet"]) == 0
    assert json.loads(out.read_text())["combined"] == ours["combined"]
