"""seqinfo.ini parsing (strict, with line numbers) and inference when it is missing."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.notices import InferredInfoWarning
from roadtrack.datasets.seqinfo import infer_seqinfo, read_seqinfo, snap_resolution
from roadtrack.datasets.textio import DataError

GOOD = """[Sequence]
name=SEQ-1
imDir=img1
frameRate=14
seqLength=837
imWidth=640
imHeight=480
imExt=.jpg
"""


def write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def boxes(frames: list[int], xywh: list[list[float]]) -> Boxes:
    n = len(frames)
    return Boxes(np.array(frames), np.arange(n), np.array(xywh, float).reshape(n, 4), np.ones(n))


def test_read_good(tmp_path: Path) -> None:
    info = read_seqinfo(write(tmp_path / "seqinfo.ini", GOOD))
    assert (info.name, info.length, info.size, info.fps) == ("SEQ-1", 837, (640, 480), 14.0)
    assert (info.im_dir, info.im_ext, info.inferred) == ("img1", ".jpg", ())


def test_read_keys_are_case_insensitive_and_defaults(tmp_path: Path) -> None:
    text = "[Sequence]\nSEQLENGTH = 5\nimwidth=10\nimHeight=20\nframerate=25\n"
    info = read_seqinfo(write(tmp_path / "seqinfo.ini", text))
    assert (info.name, info.length, info.im_dir) == (tmp_path.name, 5, "img1")


@pytest.mark.parametrize(
    ("text", "line", "words"),
    [
        (GOOD.replace("seqLength=837", "seqLength=8.5"), 5, "seqLength = '8.5' is not an integer"),
        (GOOD.replace("imHeight=480", "imHeight="), 7, "imHeight = '' is not an integer"),
        (GOOD.replace("frameRate=14", "frameRate=0"), 4, "frameRate = 0 must be at least 1"),
        (GOOD.replace("imWidth=640\n", ""), 1, "[Sequence] has no imWidth"),
        ("\n; comment\n" + GOOD.replace("seqLength=837\n", ""), 3, "has no seqLength"),
        (GOOD.replace("imExt=.jpg", "imExt .jpg"), 8, "expected 'key = value', found 'imExt .jpg"),
        ("seqLength=3\n", 1, "no [Sequence] header before the first key"),
        (GOOD + "seqLength=12\n", 9, "seqlength is set twice in [Sequence]"),
        (GOOD + "[Sequence]\n", 9, "section [Sequence] appears twice"),
    ],
)
def test_bad_seqinfo_names_file_and_line(tmp_path: Path, text: str, line: int, words: str) -> None:
    path = write(tmp_path / "seqinfo.ini", text)
    with pytest.raises(DataError) as info:
        read_seqinfo(path)
    assert info.value.path == str(path)
    assert info.value.line == line, str(info.value)
    assert words in str(info.value)


def test_wrong_section_and_missing_file(tmp_path: Path) -> None:
    with pytest.raises(DataError, match=r"no \[Sequence\] section \(found \[Seq\]\)"):
        read_seqinfo(write(tmp_path / "seqinfo.ini", "[Seq]\nseqLength=3\n"))
    with pytest.raises(DataError, match="file not found"):
        read_seqinfo(tmp_path / "absent.ini")


@pytest.mark.parametrize(
    ("extent", "size"),
    [
        ((639, 479), (640, 480)),
        ((641, 482), (640, 480)),  # TRAF boxes overshoot 640x480 by a pixel or two
        ((700, 300), (768, 576)),
        ((1000, 370), (1242, 375)),
        ((1241.5, 400), (1280, 720)),
        ((1919, 1079), (1920, 1080)),
        ((2400.2, 1351), (2401, 1351)),  # nothing holds it: the ceiled extent
    ],
)
def test_snap_resolution(extent: tuple[float, float], size: tuple[int, int]) -> None:
    assert snap_resolution(*extent) == size


def test_infer_from_boxes_warns_once(tmp_path: Path) -> None:
    gt = boxes([1, 3], [[0, 0, 10, 10], [500, 400, 139, 79]])
    det = boxes([525], [[5, 5, 5, 5]])
    with pytest.warns(InferredInfoWarning) as caught:
        info = infer_seqinfo("ADL", [gt, det, None], benchmark="MOT20")
    assert len(caught) == 1
    message = str(caught[0].message)
    assert "ADL" in message and "length 525" in message and "640x480" in message
    assert (info.length, info.size, info.fps) == (525, (640, 480), 25.0)
    assert info.inferred == ("length", "width", "height", "fps")


def test_infer_explicit_values_are_not_inferred() -> None:
    gt = boxes([2], [[0, 0, 10, 10]])
    with pytest.warns(InferredInfoWarning) as caught:
        info = infer_seqinfo("S", [gt], fps=12.5)
    assert info.fps == 12.5 and info.inferred == ("length", "width", "height")
    assert "fps" not in str(caught[0].message)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        info = infer_seqinfo("S", [gt], fps=10, length=9, size=(30, 20))
    assert (info.length, info.size, info.inferred) == (9, (30, 20), ())


def test_infer_from_images(tmp_path: Path) -> None:
    cv2 = pytest.importorskip("cv2")
    images = []
    for k in range(1, 4):
        images.append(tmp_path / f"{k:06d}.jpg")
        cv2.imwrite(str(images[-1]), np.zeros((36, 52, 3), np.uint8))
    gt = boxes([2], [[0, 0, 1000, 1000]])  # boxes larger than the frame do not decide the size
    with pytest.warns(InferredInfoWarning, match="size 52x36"):
        info = infer_seqinfo("S", [gt], images)
    assert (info.length, info.size) == (3, (52, 36))
    with pytest.warns(InferredInfoWarning, match="only 3 images"):
        assert infer_seqinfo("S", [boxes([7], [[0, 0, 5, 5]])], images).length == 7


def test_infer_unreadable_image(tmp_path: Path) -> None:
    image = write(tmp_path / "000001.jpg", "not a jpeg")
    with pytest.raises(DataError, match="cannot be read as an image") as info:
        infer_seqinfo("S", [], [image])
    assert info.value.path == str(image)


def test_infer_with_nothing() -> None:
    with pytest.raises(DataError, match="cannot infer its length"):
        infer_seqinfo("S", [Boxes.empty()])
