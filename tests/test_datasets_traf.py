"""TRAF raw gt: strict parsing, the duplicate rule, inference, export to MOTChallenge layout."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.mot import load_sequence
from roadtrack.datasets.notices import (
    DuplicateIdWarning,
    InferredInfoWarning,
    MissingFramesWarning,
)
from roadtrack.datasets.textio import DataError
from roadtrack.datasets.traf import (
    export_traf,
    list_raw,
    load_raw,
    raw_path,
    read_traf_raw,
    resolve_duplicates,
)

TRAF_FRAMES = {  # lines (annotated frames) and last frame of each released file
    "TRAF29": (3098, 3099),
    "TRAF53_1": (1450, 1450),
    "TRAF53_2": (1450, 1450),
    "TRAF53_5": (1450, 1450),
    "TRAF53_6": (1450, 1450),
    "TRAF53_7": (1450, 1450),
}


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def quiet_load(path: Path, fps: float | None = None):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_raw(path, fps=fps)


# --------------------------------------------------------------------------- parsing


def test_parse_good_file(tmp_path: Path) -> None:
    text = "1,2,10,20,30,40,0,50,60,5,6,3\r\n\r\n2,0\r\n3,1,11,21,30,40,0,\r\n"
    boxes = read_traf_raw(write(tmp_path / "S_gt.txt", text))
    assert boxes.frame.tolist() == [1, 1, 3]
    assert boxes.id.tolist() == [0, 3, 0]  # ids start at 0 and are kept
    assert boxes.xywh.tolist() == [[10, 20, 30, 40], [50, 60, 5, 6], [11, 21, 30, 40]]
    assert boxes.row.tolist() == [0, 0, 2]


@pytest.mark.parametrize(
    ("text", "line", "words"),
    [
        ("1,1,10,20,30,40,0\n2,2,10,20,30,40,0\n", 2, "N = 2 needs 2 + 5*N = 12 values"),
        ("1,1,10,20,30,40,0\n\n2,1,10,20,30,40\n", 3, "found 6"),
        ("1,1,10,20,30,40,0\n2,-1\n", 2, "N = -1 is negative"),
        ("1,1.5,10,20,30,40,0\n", 1, "N (boxes on the line) 1.5 is not an integer"),
        ("1,1,10,20,30,40,0\n7\n", 2, "expected 'frame, N, ...', found 1 value"),
        ("0,1,10,20,30,40,0\n", 1, "frame 0 is below 1"),
        ("1.5,1,10,20,30,40,0\n", 1, "frame 1.5 is not an integer"),
        ("2,0\n2,0\n", 2, "frame 2 does not follow frame 2 of line 1"),
        ("1,0\n3,0\n2,0\n", 3, "frame 2 does not follow frame 3 of line 2"),
        ("1,2,10,20,30,40,0,1,1,0,4,1\n", 1, "box 2 (id 1): width and height must be positive"),
        ("1,1,10,20,30,40,-2\n", 1, "box 1: id -2 is not an integer >= 0"),
        ("1,1,10,20,30,40,0\n2,1,10,a,30,40,0\n", 2, "value 4: 'a' is not a number"),
        ("1,1,10,20,30,40,0\n2,1,10,,30,40,0\n", 2, "value 4: '' is not a number"),
        ("1,1,10,20,30,40,0\n2,1,10,nan,30,40,0\n", 2, "'nan' is not a finite number"),
    ],
)
def test_bad_raw_line(tmp_path: Path, text: str, line: int, words: str) -> None:
    path = write(tmp_path / "S_gt.txt", text)
    with pytest.raises(DataError) as info:
        read_traf_raw(path)
    assert info.value.path == str(path) and info.value.line == line, str(info.value)
    assert words in str(info.value), str(info.value)


def test_empty_and_missing_raw(tmp_path: Path) -> None:
    with pytest.raises(DataError, match="file is empty"):
        read_traf_raw(write(tmp_path / "S_gt.txt", "\n"))
    with pytest.raises(DataError, match="file not found"):
        read_traf_raw(tmp_path / "T_gt.txt")
    with pytest.raises(DataError, match="no such folder"):
        list_raw(tmp_path)
    write(tmp_path / "TRAF" / "raw" / "A_gt.txt", "1,0\n")
    with pytest.raises(DataError, match="has: A"):
        raw_path(tmp_path, "B")


def test_missing_frame_lines_warn(tmp_path: Path) -> None:
    path = write(tmp_path / "S_gt.txt", "2,1,10,20,30,40,0\n3,0\n5,0\n")
    with pytest.warns(MissingFramesWarning, match=r"no line for frame\(s\) 1, 4"):
        read_traf_raw(path)


# --------------------------------------------------------------------------- duplicates


def make(frames, ids, xywh) -> Boxes:
    return Boxes(np.array(frames), np.array(ids), np.array(xywh, float), np.ones(len(frames)))


def test_duplicate_rule() -> None:
    far, near = [200, 200, 10, 10], [0, 0, 10, 10]
    boxes = make(
        [1, 1, 1, 2, 2, 2, 2, 3, 3],
        [5, 2, 5, 5, 5, 2, 2, 5, 2],
        [near, near, far, near, [1, 0, 10, 10], near, far, near, far],
    )
    with pytest.warns(DuplicateIdWarning) as caught:
        fixed, report = resolve_duplicates(boxes, "S")
    assert len(caught) == 1
    # frame 1: 5 near keeps 5, 5 far is another agent -> new id 6. frame 2: the second 5
    # overlaps the first (IoU 0.82) -> dropped; 2 near continues 2, 2 far -> new id 7.
    # frame 3: the one id-2 box is where track 7 was, so it continues 7, not 2.
    assert fixed.frame.tolist() == [1, 1, 1, 2, 2, 2, 3, 3]
    assert fixed.id.tolist() == [5, 2, 6, 5, 2, 7, 5, 7]
    assert (report.dropped, report.relabelled) == (1, 3)
    assert report.dropped_frames == (2,) and report.relabelled_frames == (1, 2, 3)
    assert report.new_ids == ((5, 6, 1), (2, 7, 2))
    assert "dropped 1" in str(caught[0].message) and "relabelled 3" in str(caught[0].message)
    order = np.lexsort((fixed.id, fixed.frame))
    same = (np.diff(fixed.frame[order]) == 0) & (np.diff(fixed.id[order]) == 0)
    assert not same.any()


def test_no_duplicates_no_warning() -> None:
    boxes = make([1, 1, 2], [0, 1, 0], [[0, 0, 1, 1]] * 3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fixed, report = resolve_duplicates(boxes, "S")
    assert fixed is boxes and not report.changed


# --------------------------------------------------------------------------- real data


def test_real_traf_sequences(shared_data: Path) -> None:
    assert list_raw(shared_data) == sorted(TRAF_FRAMES)
    for name, (lines, last) in TRAF_FRAMES.items():
        seq, report = quiet_load(raw_path(shared_data, name))
        assert (seq.name, seq.benchmark, seq.split, seq.rules.name) == (
            name,
            "TRAF",
            "train",
            "TRAF",
        )
        assert seq.gt.num_frames_with_boxes == lines and seq.info.length == last
        assert seq.info.size == (640, 480) and seq.info.fps == 30.0
        assert {"width", "height", "fps"} <= set(seq.info.inferred)
        assert seq.gt.id.min() == 0  # ids start at 0, kept as they are
        assert seq.images == [] and seq.has_gt and not seq.server_only
        if name == "TRAF53_7":
            assert (report.dropped, report.relabelled) == (0, 259)
            assert len(report.new_ids) == 1  # one new track
            original, new, count = report.new_ids[0]
            assert (original, new, count) == (3, 84, 259)  # new id: max id 83 + 1
            assert report.relabelled_frames == tuple(range(32, 291))
            assert (seq.gt.id == new).sum() == 259
            # id 3 stays on the long-lived agent: its box moves smoothly through the frames
            # where the second agent appears (32) and leaves (291), never jumping across.
            track = seq.gt.select(seq.gt.id == 3)
            assert track.frame.tolist() == sorted(set(track.frame.tolist()))
            centre = track.xywh[:, :2] + track.xywh[:, 2:] / 2
            steps = np.abs(np.diff(centre, axis=0)).max(axis=1)
            assert steps.max() < 10, steps.max()
        elif name == "TRAF53_1":
            assert (report.dropped, report.relabelled) == (1, 0)
            assert report.dropped_frames == (42,)
        else:
            assert not report.changed


def test_real_traf_warnings_and_fps(shared_data: Path) -> None:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        seq, _ = load_raw(raw_path(shared_data, "TRAF53_7"), fps=25)
        load_raw(raw_path(shared_data, "TRAF29"))
    assert seq.info.fps == 25.0 and "fps" not in seq.info.inferred
    found = [(w.category, str(w.message).split(":")[0]) for w in caught]
    assert found == [
        (DuplicateIdWarning, "TRAF53_7"),  # one of each kind per sequence
        (InferredInfoWarning, "TRAF53_7"),
        (MissingFramesWarning, "TRAF29_gt.txt"),
        (InferredInfoWarning, "TRAF29"),
    ]
    assert "relabelled 259" in str(caught[0].message)
    assert "frame(s) 1 (first line is frame 2)" in str(caught[2].message)
    with pytest.raises(DataError, match="no det/ folder"):
        seq.detections()


def test_export_round_trip(shared_data: Path, tmp_path: Path) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        folders = export_traf(shared_data, tmp_path / "out", fps=25)
    assert [f.name for f in folders] == sorted(TRAF_FRAMES)
    assert not list((tmp_path / "out").rglob("*.tmp"))
    first = (tmp_path / "out" / "TRAF" / "train" / "TRAF53_7" / "gt" / "gt.txt").read_text()
    assert first.splitlines()[0] == "1,0,189,315,37,60,1,-1,1"
    for folder in folders:
        raw, _ = quiet_load(raw_path(shared_data, folder.name), fps=25)
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # a seqinfo.ini now exists: nothing is inferred
            seq = load_sequence(folder, "TRAF", "train")
        assert seq.info.size == (640, 480) and seq.info.length == raw.info.length
        assert seq.info.fps == 25.0 and seq.info.inferred == ()
        np.testing.assert_array_equal(seq.gt.frame, raw.gt.frame)
        np.testing.assert_array_equal(seq.gt.id, raw.gt.id)
        np.testing.assert_array_equal(seq.gt.xywh, raw.gt.xywh)
        assert (seq.gt.conf == 1).all() and (seq.gt.cls == -1).all()
