"""KITTI tracking: strict label and result parsing as TrackEval converts them, the writer,
sequence lengths (images, seqmap, labels) and the loader."""

from __future__ import annotations

import time
import warnings
from pathlib import Path

import numpy as np
import pytest

from roadtrack.datasets import kitti
from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.classes import DETRAC_CLASS_MAP, KITTI_CLASS_MAP
from roadtrack.datasets.notices import InferredInfoWarning
from roadtrack.datasets.registry import get_dataset, open_folder
from roadtrack.datasets.textio import DataError
from roadtrack.datasets.verify import format_reports, verify

TAIL = "1.5 1.6 3.9 -2.1 1.7 14.6 1.6"  # h w l x y z rotation_y: read, not used
# Frame 0 (file) is frame 1 here. Line 3 is blank; line 7 is dropped (negative id, not
# DontCare); the DontCare rows are regions.
LABELS = f"""0 0 Car 0 0 -1.5 0.1 2.0 0.3 42.25 {TAIL}
0 1 van 1 0 -1.5 10 20 30 40 {TAIL}

0 -1 DontCare -1 -1 -10 100.5 110 200.25 150 -1 -1 -1 -1000 -1000 -1000 -10
2 0 Car 0 3 -1.5 712.400000000000034 143 810.73 307.92 {TAIL}
2 2 PEDESTRIAN 0.9 2.5 0.2 1 2 3 4 {TAIL}
2 -1 Cyclist 0 0 0 1 2 3 4 {TAIL}
2 3 Person 2 1 0 5 6 7 8 {TAIL}
2 4 Person_sitting 0 0 0 5 6 7 8 {TAIL}
3 5 Truck 0 0 0 5 6 7 8 {TAIL}
3 6 Cyclist 0 0 0 5 6 7 8 {TAIL}
3 7 Tram 0 0 0 5 6 7 8 {TAIL}
3 8 Misc 0 0 0 5 6 7 8 {TAIL}
3 3 dontcare -1 -1 -10 1 1 2 2 -1 -1 -1 -1000 -1000 -1000 -10
"""


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def training(root: Path) -> Path:
    return root / "KITTI" / "training"


def label(root: Path, name: str, text: str = LABELS) -> Path:
    return write(training(root) / "label_02" / f"{name}.txt", text)


def images(folder: Path, count: int, size: tuple[int, int] = (40, 30)) -> None:
    import cv2

    folder.mkdir(parents=True, exist_ok=True)
    for frame in range(count):  # KITTI's names are 0-based
        cv2.imwrite(str(folder / f"{frame:06d}.png"), np.zeros((size[1], size[0], 3), np.uint8))


# --------------------------------------------------------------------------- labels


def test_labels_every_field(tmp_path: Path) -> None:
    gt, regions = kitti.read_labels(write(tmp_path / "0000.txt", LABELS))
    assert gt.frame.tolist() == [1, 1, 3, 3, 3, 3, 4, 4, 4, 4]  # file frames + 1
    assert gt.id.tolist() == [0, 1, 0, 2, 3, 4, 5, 6, 7, 8]  # id -1 (line 7) dropped
    ids = {c.name: c.id for c in KITTI_CLASS_MAP.classes}
    assert gt.cls.tolist() == [ids[n] for n in (
        "car", "van", "car", "pedestrian", "person", "person", "truck", "cyclist", "tram",
        "misc")] == [1, 2, 1, 4, 5, 5, 3, 6, 7, 8]
    # Corners exactly as read; xywh = (left, top, right - left, bottom - top).
    assert gt.corners[0].tolist() == [0.1, 2.0, 0.3, 42.25]
    assert gt.xywh[0].tolist() == [0.1, 2.0, 0.3 - 0.1, 40.25]
    assert gt.xywh[0, 2] != 0.2 and gt.corners[0, 2] == 0.3  # right = left + w is not exact
    assert gt.xywh[1].tolist() == [10, 20, 20, 20]
    assert gt.corners[2, 0] == float("712.400000000000034")
    assert gt.ltrb is gt.corners
    # Difficult (conf 0): int(occluded) > 2 or int(truncated) > 0, as TrackEval's astype(int).
    assert gt.conf.tolist() == [1, 0, 0, 1, 0, 1, 1, 1, 1, 1]  # 0.9 and 2.5 truncate to 0, 2
    assert gt.vis.tolist() == [1, 1, 0, 1 - 2.5 / 3, 1 - 1 / 3, 1, 1, 1, 1, 1]
    assert gt.row.tolist() == [0, 1, 3, 4, 6, 7, 8, 9, 10, 11]  # data rows (blank line skipped)
    # DontCare, whatever its id, is a region (id -1), with its corners.
    assert regions.frame.tolist() == [1, 4]
    assert regions.corners.tolist() == [[100.5, 110, 200.25, 150], [1, 1, 2, 2]]
    assert regions.xywh.tolist() == [[100.5, 110, 99.75, 40], [1, 1, 1, 1]]
    assert regions.id.tolist() == [-1, -1] and regions.cls.tolist() == [-1, -1]


def test_values_equal_trackeval_conversion(tmp_path: Path) -> None:
    """TrackEval reads the text as strings and converts them with numpy: bit for bit ours."""
    corners = ["712.400000000000034", "0.30000000000000004", "1e3", "1241.0000000000002"]
    text = f"0 0 Car 0 0 0 {' '.join(corners)} {TAIL}\n"
    gt, _ = kitti.read_labels(write(tmp_path / "0000.txt", text))
    reference = np.asarray([corners], dtype=float)[0]
    assert gt.corners[0].tobytes() == reference.tobytes()


def test_empty_label_file(tmp_path: Path) -> None:
    gt, regions = kitti.read_labels(write(tmp_path / "0000.txt", "\n"))
    assert len(gt) == 0 and len(regions) == 0 and gt.corners.shape == (0, 4)


def test_reads_thousands_of_lines_fast(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    lines = []
    for frame in range(500):
        for track in range(10):
            x, y = rng.uniform(0, 1000, 2).tolist()
            lines.append(f"{frame} {track} Car 0 1 -1.5 {x!r} {y!r} {x + 50!r} {y + 30!r} {TAIL}")
    path = write(tmp_path / "0000.txt", "\n".join(lines) + "\n")
    start = time.perf_counter()
    gt, _ = kitti.read_labels(path)
    assert time.perf_counter() - start < 0.5 and len(gt) == 5000


# --------------------------------------------------------------------------- errors

GOOD_LINE = f"0 0 Car 0 0 -1.5 1 2 3 4 {TAIL}"
BAD_LABELS = {
    # name: (the bad line, what the message says); it is line 3, after a good line and a blank
    "too few columns": (f"1 0 Car 0 0 -1.5 1 2 3 4 {TAIL.rsplit(' ', 1)[0]}",
                        "expected 17 values, found 16; columns: frame track_id type"),
    "too many columns": (f"1 0 Car 0 0 -1.5 1 2 3 4 {TAIL} 0.9", "expected 17 values, found 18"),
    "non-numeric": (f"1 0 Car 0 0 -1.5 1 2 x 4 {TAIL}", "column 9: 'x' is not a number"),
    "non-finite": (f"1 0 Car 0 0 -1.5 1 2 inf 4 {TAIL}", "must be finite numbers"),
    "frame not integer": (f"1.5 0 Car 0 0 -1.5 1 2 3 4 {TAIL}", "frame '1.5' is not an integer"),
    "frame not a number": (f"a 0 Car 0 0 -1.5 1 2 3 4 {TAIL}", "frame 'a' is not a number"),
    "id not integer": (f"1 0.5 Car 0 0 -1.5 1 2 3 4 {TAIL}", "track id '0.5' is not an integer"),
    "unknown type": (f"1 0 Bus 0 0 -1.5 1 2 3 4 {TAIL}", "unknown type 'Bus'"),
    "right < left": (f"1 0 Car 0 0 -1.5 3 2 1 4 {TAIL}", "right 1.0 is left of left 3.0"),
    "bottom < top": (f"1 0 Car 0 0 -1.5 1 4 3 2 {TAIL}", "bottom 2.0 is above top 4.0"),
    "negative frame": (f"-1 0 Car 0 0 -1.5 1 2 3 4 {TAIL}", "frame -1 is negative"),
    "same id twice": (f"0 0 Van 0 0 -1.5 5 6 7 8 {TAIL}",
                      "track id 0 twice in frame 0 (lines 1 and 3)"),
    "frame past length": (f"5 0 Car 0 0 -1.5 1 2 3 4 {TAIL}",
                          "frame 5 is past the sequence's last frame 4"),
}


@pytest.mark.parametrize("case", sorted(BAD_LABELS))
def test_label_errors_name_file_and_line(tmp_path: Path, case: str) -> None:
    bad, message = BAD_LABELS[case]
    last = GOOD_LINE.replace("0 0", "4 0", 1)
    path = write(tmp_path / "0000.txt", f"{GOOD_LINE}\n\n{bad}\n{last}\n")
    with pytest.raises(DataError) as info:
        kitti.read_labels(path, length=5)
    assert info.value.path == str(path) and info.value.line == 3, str(info.value)
    assert message in info.value.reason, str(info.value)
    assert str(info.value).startswith(f"{path}:3: ")


def test_frame_far_beyond_the_file(tmp_path: Path) -> None:
    text = f"{GOOD_LINE}\n900000000 1 Car 0 0 0 1 2 3 4 {TAIL}\n"
    with pytest.raises(DataError, match="frame 900000000 is far beyond") as info:
        kitti.read_labels(write(tmp_path / "0000.txt", text))
    assert info.value.line == 2


def test_first_bad_line_is_named(tmp_path: Path) -> None:
    text = (f"{GOOD_LINE}\n0 1 Car 0 0 0 5 2 1 4 {TAIL}\n-3 1 Car 0 0 0 1 2 3 4 {TAIL}\n")
    with pytest.raises(DataError) as info:
        kitti.read_labels(write(tmp_path / "0000.txt", text))
    assert info.value.line == 2 and "right" in info.value.reason


# --------------------------------------------------------------------------- results


def test_results_columns_and_checks(tmp_path: Path) -> None:
    text = (f"1 3 Car -1 -1 -10 0.1 2 0.3 40 {TAIL} 0.75\n"
            f"0 2 pedestrian -1 -1 -10 1 2 3 4 {TAIL} 0.5\n"
            f"0 -1 Car -1 -1 -10 1 2 3 4 {TAIL} 0.5\n")
    boxes = kitti.read_results(write(tmp_path / "0000.txt", text), length=2)
    assert boxes.frame.tolist() == [1, 2] and boxes.id.tolist() == [2, 3]  # id -1 dropped
    assert boxes.conf.tolist() == [0.5, 0.75] and boxes.cls.tolist() == [4, 1]
    assert boxes.corners[1].tolist() == [0.1, 2, 0.3, 40]
    unscored = kitti.read_results(write(tmp_path / "u.txt", f"0 2 Car 0 0 0 1 2 3 4 {TAIL}\n"))
    assert unscored.conf.tolist() == [1.0]  # 17 columns: score 1
    assert len(kitti.read_results(write(tmp_path / "e.txt", ""))) == 0


@pytest.mark.parametrize(("bad", "message"), [
    (f"0 9 DontCare -1 -1 -10 1 2 3 4 {TAIL} 0.5", "DontCare in tracker results"),
    (f"0 1 Car -1 -1 -10 1 2 3 4 {TAIL}", "17 values, but the first line has 18"),
    (f"0 1 Car -1 -1 -10 1 2 3 4 {TAIL} 0.5 7", "expected 17 or 18 values, found 19"),
    (f"0 1 Car -1 -1 -10 1 2 3 4 {TAIL} 0.5", "track id 1 twice in frame 0 (lines 1 and 3)"),
    (f"2 1 Car -1 -1 -10 1 2 3 4 {TAIL} 0.5", "frame 2 is past the sequence's last frame 1"),
])
def test_result_errors_name_file_and_line(tmp_path: Path, bad: str, message: str) -> None:
    path = write(tmp_path / "0000.txt", f"0 1 Car -1 -1 -10 1 2 3 4 {TAIL} 0.9\n\n{bad}\n")
    with pytest.raises(DataError) as info:
        kitti.read_results(path, length=2)
    assert info.value.path == str(path) and info.value.line == 3, str(info.value)
    assert message in info.value.reason


def test_write_read_round_trip(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    n = 50
    xywh = np.column_stack([rng.uniform(0, 1200, n), rng.uniform(0, 370, n),
                            rng.uniform(1, 200, n), rng.uniform(1, 200, n)])
    boxes = Boxes(frame=np.repeat(np.arange(1, 11), 5), id=np.tile(np.arange(5), 10),
                  xywh=xywh, conf=rng.uniform(0, 1, n), cls=rng.choice([1, 2, 3, 4, 5, 6, 7, 8], n))
    path = tmp_path / "out" / "0000.txt"
    kitti.write_results(path, boxes, KITTI_CLASS_MAP)
    assert [p.name for p in path.parent.iterdir()] == ["0000.txt"]  # no temporary left
    first = path.read_text().splitlines()[0].split()
    assert first[:6] == ["0", "0", {1: "Car", 2: "Van", 3: "Truck", 4: "Pedestrian",
                                    5: "Person", 6: "Cyclist", 7: "Tram",
                                    8: "Misc"}[int(boxes.cls[0])], "-1", "-1", "-10"]
    assert first[10:17] == ["-1", "-1", "-1", "-1000", "-1000", "-1000", "-10"]
    back = kitti.read_results(path, length=10)
    assert back.frame.tolist() == boxes.frame.tolist() and back.id.tolist() == boxes.id.tolist()
    assert back.cls.tolist() == boxes.cls.tolist()
    assert back.conf.tobytes() == boxes.conf.tobytes()  # the score, exactly
    assert back.corners.tobytes() == boxes.ltrb.tobytes()  # right = left + w, exactly
    assert np.allclose(back.xywh, boxes.xywh, rtol=0, atol=1e-9)
    # Boxes read from a KITTI file keep their corners through a write.
    kitti.write_results(tmp_path / "again.txt", back)
    assert kitti.read_results(tmp_path / "again.txt").corners.tobytes() == back.corners.tobytes()


def test_writer_refuses_what_kitti_cannot_hold(tmp_path: Path) -> None:
    one = Boxes(np.array([1]), np.array([0]), np.array([[1.0, 2, 3, 4]]), np.array([0.5]),
                np.array([3]))
    with pytest.raises(ValueError, match="class 'bus' .* is not a KITTI class"):
        kitti.write_results(tmp_path / "a.txt", one, DETRAC_CLASS_MAP)
    with pytest.raises(ValueError, match="unknown class id 99"):
        kitti.write_results(tmp_path / "b.txt", Boxes(one.frame, one.id, one.xywh, one.conf,
                                                      np.array([99])))
    with pytest.raises(ValueError, match="frame 0 is below 1"):
        kitti.write_results(tmp_path / "c.txt", Boxes(np.array([0]), one.id, one.xywh, one.conf,
                                                      one.cls))
    assert not list(tmp_path.iterdir())
    kitti.write_results(tmp_path / "empty.txt", Boxes.empty(), KITTI_CLASS_MAP)
    assert (tmp_path / "empty.txt").read_text() == ""


# --------------------------------------------------------------------------- sequences


def test_length_from_images(tmp_path: Path) -> None:
    label(tmp_path, "0000")
    images(training(tmp_path) / "image_02" / "0000", 6)
    write(training(tmp_path) / "evaluate_tracking.seqmap.training", "0000 empty 000000 000099\n")
    dataset = get_dataset("kitti")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # nothing is guessed
        seq = dataset.load(tmp_path, "0000", "train")
    assert (seq.info.length, seq.info.size, seq.info.fps) == (6, (40, 30), 10.0)  # images win
    assert (seq.name, seq.benchmark, seq.split, seq.path.name) == ("0000", "KITTI", "train",
                                                                   "0000.txt")
    assert seq.classes is KITTI_CLASS_MAP and seq.rules.name == "KITTI"
    assert len(seq.gt) == 10 and seq.ignored.frame.tolist() == [1, 4]
    frames = {seq.frame_of(p): p for p in seq.images}
    assert list(frames) == [1, 2, 3, 4, 5, 6] and frames[1].name == "000000.png"
    images(training(tmp_path) / "image_02" / "0001", 3)
    label(tmp_path, "0001")  # frame 3 (0-based) needs 4 images
    with pytest.raises(DataError, match="frame 3 is past the sequence's last frame 2 .*3 images") \
            as info:
        dataset.load(tmp_path, "0001")
    assert info.value.line == 10


def test_length_from_seqmap(tmp_path: Path) -> None:
    label(tmp_path, "0000")
    write(training(tmp_path) / "evaluate_tracking.seqmap.training",
          "0000 empty 000000 000154\n0001 empty 000000 000012\n")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        seq = get_dataset("kitti").load(tmp_path, "0000")
    assert seq.info.length == 154 and seq.info.size == (1242, 375)
    (warning,) = caught
    assert issubclass(warning.category, InferredInfoWarning)
    assert "size 1242x375" in str(warning.message) and "inferred length" not in str(warning.message)
    assert seq.info.inferred == ("width", "height")
    label(tmp_path, "0001", f"12 0 Car 0 0 0 1 2 3 4 {TAIL}\n")  # 12 frames: 0..11
    with pytest.raises(DataError, match="12 frames, from evaluate_tracking.seqmap.training"):
        get_dataset("kitti").load(tmp_path, "0001")
    write(training(tmp_path) / "evaluate_tracking.seqmap.training", "a\n0000 empty 000000\n")
    with pytest.raises(DataError, match=r"seqmap\.training:2: expected 'name empty first last'"):
        get_dataset("kitti").load(tmp_path, "0000")


def test_length_from_labels_warns(tmp_path: Path) -> None:
    label(tmp_path, "0000")
    with pytest.warns(InferredInfoWarning) as caught:
        seq = get_dataset("kitti").load(tmp_path, "0000")
    assert seq.info.length == 4  # last labelled frame 3 (0-based) + 1
    assert seq.info.inferred == ("length", "width", "height")
    message = str(caught[0].message)
    assert message.startswith("0000: inferred length 4 (last labelled frame 3 + 1")
    assert "size 1242x375" in message


def test_sequences_splits_and_names(tmp_path: Path) -> None:
    label(tmp_path, "0000")
    label(tmp_path, "0002")
    images(training(tmp_path) / "image_02" / "0001", 2)  # images, no labels
    images(tmp_path / "KITTI" / "testing" / "image_02" / "0000", 3)
    dataset = get_dataset("kitti")
    assert dataset.sequences(tmp_path) == ["0000", "0001", "0002"]
    assert dataset.sequences(tmp_path, "test") == ["0000"]
    assert dataset.available(tmp_path) and not dataset.available(tmp_path / "none")
    assert dataset.has_sequence(tmp_path, "0001") and not dataset.has_sequence(tmp_path, "0009")
    no_labels = dataset.load(tmp_path, "0001")
    assert no_labels.gt is None and no_labels.info.length == 2 and len(no_labels.ignored) == 0
    test = dataset.load(tmp_path, "0000", "test")
    assert (test.split, test.gt, test.info.length, test.server_only) == ("test", None, 3, True)
    with pytest.raises(DataError, match="no such KITTI sequence; training has: 0000, 0001"):
        dataset.load(tmp_path, "0009")
    with pytest.raises(DataError, match="no such folder: expected the KITTI testing"):
        dataset.sequences(tmp_path / "other", "test")


def test_open_folder_at_training_or_label_02(tmp_path: Path) -> None:
    label(tmp_path, "0000")
    label(tmp_path, "0001")
    images(training(tmp_path) / "image_02" / "0000", 5)
    for folder in (training(tmp_path), training(tmp_path) / "label_02"):
        found = open_folder("KITTI", folder, option="--gt-root")
        assert found.names == ["0000", "0001"]
        seq = found.load("0000")
        assert (seq.split, seq.info.length, len(seq.gt)) == ("train", 5, 10)
        assert seq.classes is KITTI_CLASS_MAP and len(seq.ignored) == 2
    with pytest.raises(DataError, match=f"{training(tmp_path)} holds 2 sequences: use --gt-root"):
        open_folder("KITTI", tmp_path / "KITTI", option="--gt-root")
    # Scoring another benchmark on it says whose files these are.
    with pytest.raises(DataError, match="it holds KITTI raw gt files"):
        open_folder("MOT17", training(tmp_path) / "label_02")


def test_verify(tmp_path: Path) -> None:
    label(tmp_path, "0000")
    images(training(tmp_path) / "image_02" / "0000", 4)
    (report,) = verify(tmp_path, "kitti")
    assert report.ok and not report.notices
    assert (report.frames, report.images, report.gt_rows, report.gt_boxes) == (4, 4, 10, 7)
    assert report.classes == {"car": 2, "van": 1, "truck": 1, "pedestrian": 1, "person": 2,
                              "cyclist": 1, "tram": 1, "misc": 1}
    assert report.ignored_regions == 2
    assert "car:2 van:1" in format_reports([report])
