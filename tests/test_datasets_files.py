"""MOTChallenge text readers: every bad input names its file and line; odd-but-valid files load."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.motfiles import read_detections, read_gt, read_results, write_results
from roadtrack.datasets.textio import DataError

GT_ROW = "1,1,10,20,30,40,1,-1,-1,-1"


def write(path: Path, text: str, newline: str = "\n") -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(text.replace("\n", newline).encode())
    return path


def raises_at(path: Path, line: int | None, words: str, func, *args, **kwargs) -> DataError:
    with pytest.raises(DataError) as info:
        func(path, *args, **kwargs)
    err = info.value
    assert err.path == str(path)
    assert str(path) in str(err)
    assert err.line == line, str(err)
    if line is not None:
        assert f"{path}:{line}:" in str(err)
    assert words in str(err), str(err)
    return err


@pytest.mark.parametrize(
    ("text", "line", "words"),
    [
        (f"{GT_ROW}\n2,1,10,x20,30,40,1,-1,-1,-1\n", 2, "'x20' is not a number"),
        (f"{GT_ROW}\n\n3,1,10,20,30\n", 3, "expected 9 to 10 values, found 5"),
        (f"{GT_ROW}\n{GT_ROW}\n3,1,10,20,30,40,1,-1,-1,-1,5,6\n", 3, "found 12"),
        (f"{GT_ROW}\n2,1,10,NaN,30,40,1,-1,-1,-1\n", 2, "not a finite number"),
        (f"{GT_ROW}\n2,1,10,20,30,40,1,-1,-1,nan\n", 2, "not a finite number"),
        (f"{GT_ROW}\n2,1,10,20,30,40,1,-1,-1,inf\n", 2, "not a finite number"),
        (f"{GT_ROW}\n2,1,10,20,0,40,1,-1,-1,-1\n", 2, "must be positive, found w=0 h=40"),
        (f"{GT_ROW}\n2,1,10,20,5,-4,1,-1,-1,-1\n", 2, "must be positive"),
        (f"{GT_ROW}\n0,1,10,20,30,40,1,-1,-1,-1\n", 2, "frame 0 is below 1"),
        (f"{GT_ROW}\n2.5,1,10,20,30,40,1,-1,-1,-1\n", 2, "frame 2.5 is not an integer"),
        (f"{GT_ROW}\n2,1,10,20,30,40,1,-1,-1\n", 2, "row has 9 values, the first row 10"),
        (f"{GT_ROW}\n{GT_ROW}\n", 2, "id 1 twice in frame 1 (lines 1 and 2)"),
    ],
)
def test_bad_gt_row_names_file_and_line(tmp_path: Path, text: str, line: int, words: str) -> None:
    raises_at(write(tmp_path / "gt.txt", text), line, words, read_gt)


def test_gt_frame_past_length(tmp_path: Path) -> None:
    path = write(tmp_path / "gt.txt", f"{GT_ROW}\n\n7,1,10,20,30,40,1,-1,-1,-1\n")
    raises_at(path, 3, "frame 7 is past the sequence's last frame 6", read_gt, length=6)
    assert len(read_gt(path, length=7)) == 2


def test_empty_gt_file(tmp_path: Path) -> None:
    raises_at(write(tmp_path / "gt.txt", "\n  \n"), None, "file is empty", read_gt)


def test_missing_file_and_folder(tmp_path: Path) -> None:
    raises_at(tmp_path / "nope.txt", None, "file not found", read_gt)
    raises_at(tmp_path, None, "is a folder", read_detections)


def test_duplicate_id_in_tracker_output(tmp_path: Path) -> None:
    text = "1,5,1,1,5,5,1,-1,-1,-1\n2,5,1,1,5,5\n1,6,1,1,5,5\n2,5,9,9,5,5\n"
    raises_at(
        write(tmp_path / "SEQ.txt", text), 4, "id 5 twice in frame 2 (lines 2 and 4)", read_results
    )


def test_tracker_output_bad_row(tmp_path: Path) -> None:
    raises_at(write(tmp_path / "SEQ.txt", "1,1,1,1,5,5\n2,1,1,1,5\n"), 2, "found 5", read_results)


def test_empty_tracker_output_is_valid(tmp_path: Path) -> None:
    assert len(read_results(write(tmp_path / "SEQ.txt", ""))) == 0


def test_unsorted_crlf_trailing_comma_load(tmp_path: Path) -> None:
    text = "3,2,1,1,5,5,1,-1,-1,-1,\n1,1,1,1,5,5,1,-1,-1,-1,\n\n2,1,1,1,5,5,1,-1,-1,-1,\n"
    path = write(tmp_path / "gt.txt", text, newline="\r\n")
    gt = read_gt(path)
    assert gt.frame.tolist() == [1, 2, 3]
    assert gt.id.tolist() == [1, 1, 2]
    assert gt.row.tolist() == [1, 2, 0]  # data rows, blank line not counted
    bad = write(tmp_path / "bad.txt", text + "4,1,1,1,0,5,1,-1,-1,-1,\n", newline="\r\n")
    raises_at(bad, 5, "must be positive", read_gt)


def test_unsorted_detections_sort_stably(tmp_path: Path) -> None:
    path = write(tmp_path / "det.txt", "2,-1,1,1,5,5,0.9\n1,-1,2,2,5,5,0.8\n2,-1,3,3,5,5,0.7\n")
    det = read_detections(path)
    assert det.frame.tolist() == [1, 2, 2]
    assert det.xywh[:, 0].tolist() == [2, 1, 3]  # file order kept within a frame
    assert (det.id == -1).all()


finite = st.floats(min_value=-1e4, max_value=1e4, allow_nan=False, allow_infinity=False)
positive = st.floats(min_value=0.01, max_value=1e4, allow_nan=False, allow_infinity=False)
box_rows = st.lists(
    st.tuples(
        st.integers(1, 50),
        st.integers(0, 30),
        finite,
        finite,
        positive,
        positive,
        st.floats(0, 1, allow_nan=False),
    ),
    max_size=40,
    unique_by=lambda r: (r[0], r[1]),
)


@settings(max_examples=60, deadline=None)
@given(rows=box_rows)
def test_results_round_trip(tmp_path_factory: pytest.TempPathFactory, rows: list) -> None:
    arr = np.array(rows, dtype=np.float64).reshape(-1, 7)
    boxes = Boxes.sorted_by_frame(
        frame=arr[:, 0].astype(np.int64),
        id=arr[:, 1].astype(np.int64),
        xywh=arr[:, 2:6],
        conf=arr[:, 6],
    )
    path = tmp_path_factory.mktemp("rt") / "SEQ.txt"
    write_results(path, boxes)
    back = read_results(path)
    # Widths that round to 0.000 would be written as invalid: the generator keeps them >= 0.01.
    np.testing.assert_array_equal(back.frame, boxes.frame)
    np.testing.assert_array_equal(back.id, boxes.id)
    np.testing.assert_allclose(back.xywh, boxes.xywh, atol=5e-4 + 1e-12)
    np.testing.assert_allclose(back.conf, boxes.conf, rtol=1e-5, atol=1e-6)
    assert not list(path.parent.glob("*.tmp")) and not list(path.parent.glob(".*.tmp"))
