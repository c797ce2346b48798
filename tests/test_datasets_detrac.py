"""UA-DETRAC: strict XML parsing (every error names its line), ignored regions, the loader."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from roadtrack.datasets import detrac
from roadtrack.datasets.classes import DETRAC_CLASS_MAP
from roadtrack.datasets.registry import get_dataset, open_folder
from roadtrack.datasets.sequence import SequenceNameError
from roadtrack.datasets.textio import DataError
from roadtrack.datasets.verify import format_reports, reports_to_dicts, verify

# Frame 3 comes before frame 1 (allowed); vehicle types in any case; target 2 of frame 1 has
# no truncation_ratio, target 4 of frame 3 a ratio above 1 (vis clipped to 0).
GOOD = """<?xml version="1.0" encoding="utf-8"?>
<sequence name="MVI_1">
  <sequence_attribute camera_state="unstable" sence_weather="sunny"/>
  <ignored_region>
    <box left="778.75" top="24.75" width="181.25" height="63.5"/>
    <box left="0" top="0" width="10" height="20"/>
  </ignored_region>
  <frame density="2" num="3">
    <target_list>
      <target id="4">
        <box left="1.5" top="2.5" width="30.25" height="40"/>
        <attribute orientation="18.4" speed="6.8" trajectory_length="5"
                   truncation_ratio="1.5" vehicle_type="Others"/>
      </target>
      <target id="1">
        <box left="11" top="12" width="13" height="14"/>
        <attribute trajectory_length="3" truncation_ratio="0" vehicle_type="bus"/>
        <occlusion>
          <region_overlap occlusion_id="4" occlusion_status="1" left="1" top="2"/>
        </occlusion>
      </target>
    </target_list>
  </frame>
  <frame density="2" num="1">
    <target_list>
      <target id="1">
        <box left="592.75" top="378.8" width="160.05" height="162.2"/>
        <attribute orientation="18.5" speed="6.9" truncation_ratio="0.25" vehicle_type="Car"/>
      </target>
      <target id="2">
        <box left="557.65" top="120.98" width="47.2" height="43.06"/>
        <attribute orientation="19.5" speed="6.9" trajectory_length="5" vehicle_type="VAN"/>
      </target>
    </target_list>
  </frame>
  <frame density="0" num="2">
    <target_list/>
  </frame>
</sequence>
"""


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def train_dir(root: Path) -> Path:
    return root / "DETRAC" / "train"


def images(folder: Path, count: int, size: tuple[int, int] = (32, 24)) -> None:
    import cv2

    folder.mkdir(parents=True, exist_ok=True)
    for frame in range(1, count + 1):
        cv2.imwrite(str(folder / f"img{frame:05d}.jpg"), np.zeros((size[1], size[0], 3), np.uint8))


# --------------------------------------------------------------------------- parsing


def test_every_field(tmp_path: Path) -> None:
    xml = detrac.read_detrac_xml(write(tmp_path / "MVI_1.xml", GOOD))
    gt = xml.gt
    assert xml.name == "MVI_1" and xml.frames == 3 and xml.last_frame == 3
    assert xml.attributes == {"camera_state": "unstable", "sence_weather": "sunny"}
    # Sorted by frame, file order kept within a frame; frames are DETRAC's own (1-based).
    assert gt.frame.tolist() == [1, 1, 3, 3]
    assert gt.id.tolist() == [1, 2, 4, 1]
    assert gt.xywh.tolist() == [[592.75, 378.8, 160.05, 162.2], [557.65, 120.98, 47.2, 43.06],
                                [1.5, 2.5, 30.25, 40.0], [11.0, 12.0, 13.0, 14.0]]
    ids = {c.name: c.id for c in DETRAC_CLASS_MAP.classes}
    assert gt.cls.tolist() == [ids["car"], ids["van"], ids["others"], ids["bus"]] == [1, 2, 4, 3]
    assert gt.conf.tolist() == [1, 1, 1, 1]
    assert gt.vis.tolist() == [0.75, 1.0, 0.0, 1.0]  # 1 - truncation, clipped; 1 without one
    assert gt.row.tolist() == [2, 3, 0, 1]  # the target's place in the file
    assert gt.corners is None
    assert xml.regions.tolist() == [[778.75, 24.75, 181.25, 63.5], [0, 0, 10, 20]]


def test_regions_hold_in_every_frame() -> None:
    regions = np.array([[1.0, 2.0, 3.0, 4.0], [5.0, 6.0, 7.0, 8.0]])
    boxes = detrac.ignored_boxes(regions, 3)
    assert boxes.frame.tolist() == [1, 1, 2, 2, 3, 3]
    assert boxes.xywh.tolist() == regions.tolist() * 3
    assert (boxes.id == -1).all() and (boxes.conf == 1).all()
    assert len(detrac.ignored_boxes(np.zeros((0, 4)), 3)) == 0


def test_no_regions_and_empty_frames(tmp_path: Path) -> None:
    text = '<sequence name="S">\n  <frame num="1"/>\n  <frame num="2"><target_list/></frame>\n' \
           "</sequence>\n"
    xml = detrac.read_detrac_xml(write(tmp_path / "S.xml", text))
    assert len(xml.gt) == 0 and xml.regions.shape == (0, 4) and xml.frames == 2


# --------------------------------------------------------------------------- errors


BAD_CASES = {
    # name: (text, a piece of the bad line (its first occurrence), what the message says)
    "malformed": (GOOD.replace("    </target_list>\n  </frame>\n  <frame density=\"2\" num=\"1\">",
                               "    </target_list>\n  </fram>\n  <frame density=\"2\" num=\"1\">"),
                  "</fram>", "not well-formed XML: mismatched tag"),
    "unknown vehicle": (GOOD.replace('vehicle_type="VAN"', 'vehicle_type="truck"'),
                        'vehicle_type="truck"', "unknown vehicle_type 'truck'"),
    "no vehicle type": (GOOD.replace(' vehicle_type="VAN"', ""), 'trajectory_length="5"/>',
                        "has no vehicle_type="),
    "missing attribute": (GOOD.replace('width="47.2" height="43.06"', 'width="47.2"'),
                          'width="47.2"/>', "<box> has no height="),
    "non-numeric": (GOOD.replace('left="557.65"', 'left="5x7"'), 'left="5x7"',
                    "left='5x7' is not a number"),
    "non-finite": (GOOD.replace('top="120.98"', 'top="nan"'), 'top="nan"',
                   "top='nan' is not a finite number"),
    "bad truncation": (GOOD.replace('truncation_ratio="0.25"', 'truncation_ratio="a"'),
                       'truncation_ratio="a"', "truncation_ratio='a' is not a number"),
    "negative width": (GOOD.replace('width="13"', 'width="-13"'), 'width="-13"',
                       "must not be negative"),
    "negative region": (GOOD.replace('width="10" height="20"', 'width="10" height="-2"'),
                        'height="-2"', "ignored region: width and height must not be negative"),
    "frame zero": (GOOD.replace('num="2"', 'num="0"'), 'num="0"', "num must be at least 1"),
    "frame not integer": (GOOD.replace('num="2"', 'num="2.5"'), 'num="2.5"',
                          "num='2.5' is not an integer"),
    "no frame num": (GOOD.replace('density="0" num="2"', 'density="0"'), 'density="0"',
                     "<frame> has no num="),
    "duplicate frame": (GOOD.replace('num="2"', 'num="3"'), 'density="0" num="3"',
                        "frame 3 appears twice (first on line 8)"),
    "duplicate target": (GOOD.replace('<target id="2">', '<target id="1">'),
                         '<target id="1">\n        <box left="557.65"',
                         "frame 1: target id 1 appears twice (first on line 26)"),
    "bad target id": (GOOD.replace('<target id="2">', '<target id="two">'), 'id="two"',
                      "id='two' is not a number"),
    "unknown element": (GOOD.replace("<occlusion>", "<occlusoin>").replace(
        "</occlusion>", "</occlusoin>"), "<occlusoin>", "unexpected <occlusoin> in <target>"),
    "two boxes": (GOOD.replace('<box left="11" top="12" width="13" height="14"/>',
                               '<box left="11" top="12" width="13" height="14"/>\n'
                               '        <box left="1" top="1" width="1" height="1"/>'),
                  '<box left="1" top="1"', "expected one <box>, found 2"),
    "no attribute": (GOOD.replace(
        '        <attribute orientation="19.5" speed="6.9" trajectory_length="5" '
        'vehicle_type="VAN"/>\n', ""), '<target id="2">', "expected one <attribute>, found 0"),
    # An element over several lines is named by the line its tag opens on.
    "multi-line element": (GOOD.replace('vehicle_type="Others"', 'vehicle_type="Lorry"'),
                           '<attribute orientation="18.4"', "unknown vehicle_type 'Lorry'"),
    "wrong root": ('<?xml version="1.0"?>\n\n<annotations name="x"/>\n', "<annotations",
                   "root element is <annotations>, expected <sequence>"),
}


def _line_of(text: str, piece: str) -> int:
    return text[: text.index(piece)].count("\n") + 1


@pytest.mark.parametrize("case", sorted(BAD_CASES))
def test_errors_name_file_and_line(tmp_path: Path, case: str) -> None:
    text, piece, message = BAD_CASES[case]
    assert text != GOOD
    path = write(tmp_path / "MVI_1.xml", text)
    with pytest.raises(DataError) as info:
        detrac.read_detrac_xml(path)
    line = _line_of(text, piece)
    assert info.value.path == str(path) and info.value.line == line, str(info.value)
    assert message in info.value.reason, str(info.value)
    assert str(info.value).startswith(f"{path}:{line}: ")


def test_not_xml_and_missing_file(tmp_path: Path) -> None:
    with pytest.raises(DataError, match=r"S\.xml:1: not well-formed XML: syntax error"):
        detrac.read_detrac_xml(write(tmp_path / "S.xml", "frame,id\n"))
    with pytest.raises(DataError, match="not well-formed XML: no element found"):
        detrac.read_detrac_xml(write(tmp_path / "E.xml", ""))
    with pytest.raises(DataError, match="file not found"):
        detrac.read_detrac_xml(tmp_path / "none.xml")


def test_frame_far_beyond_the_file(tmp_path: Path) -> None:
    text = '<sequence>\n  <frame num="1"/>\n  <frame num="900000000"/>\n</sequence>\n'
    with pytest.raises(DataError, match="far beyond") as info:
        detrac.read_detrac_xml(write(tmp_path / "S.xml", text))
    assert info.value.line == 3


# --------------------------------------------------------------------------- sequences


def test_loader_with_images(tmp_path: Path) -> None:
    write(train_dir(tmp_path) / "MVI_1.xml", GOOD)
    images(train_dir(tmp_path) / "MVI_1", 5)  # more frames than annotated (3)
    dataset = get_dataset("detrac")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # nothing is guessed
        seq = dataset.load(tmp_path, "MVI_1", "train")
    assert (seq.name, seq.benchmark, seq.split) == ("MVI_1", "DETRAC", "train")
    assert seq.path == train_dir(tmp_path) / "MVI_1.xml" and seq.folder is None
    assert (seq.info.length, seq.info.width, seq.info.height, seq.info.fps) == (5, 32, 24, 25.0)
    assert seq.classes is DETRAC_CLASS_MAP and seq.rules.name == "DETRAC"
    assert len(seq.gt) == 4
    assert seq.ignored.frame.tolist() == [1, 1, 2, 2, 3, 3, 4, 4, 5, 5]
    assert seq.ignored.xywh[:2].tolist() == [[778.75, 24.75, 181.25, 63.5], [0, 0, 10, 20]]
    frames = {seq.frame_of(p): p for p in seq.images}
    assert list(frames) == [1, 2, 3, 4, 5] and frames[1].name == "img00001.jpg"
    assert dataset.load(tmp_path, "MVI_1", fps=30).info.fps == 30.0


def test_loader_without_images_and_listing(tmp_path: Path) -> None:
    write(train_dir(tmp_path) / "MVI_1.xml", GOOD)
    write(train_dir(tmp_path) / "MVI_2.xml", '<sequence><frame num="7"/></sequence>')
    images(train_dir(tmp_path) / "MVI_3", 2)  # frames, no annotation
    dataset = get_dataset("detrac")
    assert dataset.sequences(tmp_path) == ["MVI_1", "MVI_2", "MVI_3"]
    assert dataset.available(tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # DETRAC's size and rate are known: nothing guessed
        seq = dataset.load(tmp_path, "MVI_1")
    assert (seq.info.length, seq.info.size, seq.info.fps) == (3, (960, 540), 25.0)
    assert len(seq.ignored) == 2 * 3
    empty = dataset.load(tmp_path, "MVI_2")
    assert empty.info.length == 7 and len(empty.gt) == 0 and len(empty.ignored) == 0
    bare = dataset.load(tmp_path, "MVI_3")
    assert bare.gt is None and bare.info.length == 2 and len(bare.ignored) == 0
    assert dataset.has_sequence(tmp_path, "MVI_3") and not dataset.has_sequence(tmp_path, "X")
    with pytest.raises(DataError, match="no such DETRAC sequence; train has: MVI_1, MVI_2"):
        dataset.load(tmp_path, "MVI_9")
    with pytest.raises(SequenceNameError):
        dataset.load(tmp_path, "../MVI_1")
    with pytest.raises(DataError, match="no such folder"):
        dataset.sequences(tmp_path, "test")
    assert not get_dataset("detrac").available(tmp_path / "nothing")


def test_open_folder(tmp_path: Path) -> None:
    write(train_dir(tmp_path) / "MVI_1.xml", GOOD)
    images(train_dir(tmp_path) / "MVI_1", 3)
    found = open_folder("DETRAC", train_dir(tmp_path), option="--gt-root")
    assert found.names == ["MVI_1"]
    seq = found.load("MVI_1")
    assert seq.split == "train" and seq.info.length == 3 and len(seq.gt) == 4
    assert seq.classes is DETRAC_CLASS_MAP and len(seq.ignored) == 6
    with pytest.raises(DataError, match=f"{train_dir(tmp_path)} holds 1 sequences"):
        open_folder("DETRAC", tmp_path, option="--gt-root")


def test_verify(tmp_path: Path) -> None:
    write(train_dir(tmp_path) / "MVI_1.xml", GOOD)
    images(train_dir(tmp_path) / "MVI_1", 2)  # 2 of 3 frames
    (report,) = verify(tmp_path, "detrac")
    assert (report.frames, report.gt_rows, report.gt_boxes, report.gt_ids) == (3, 4, 4, 3)
    assert report.classes == {"car": 1, "van": 1, "bus": 1, "others": 1}
    assert report.ignored_regions == 6 and report.images == 2
    assert report.problems == ["MVI_1/ has 2 of 3 frames"]
    text = format_reports([report])
    assert "car:1 van:1 bus:1 others:1" in text and "ignored" in text.splitlines()[0]
    assert reports_to_dicts([report])[0]["classes"]["van"] == 1


def test_verify_output_of_other_datasets_is_unchanged(tmp_path: Path) -> None:
    folder = tmp_path / "MOT15" / "train" / "A"
    write(folder / "seqinfo.ini", "[Sequence]\nname=A\nframeRate=25\nseqLength=2\n"
                                  "imWidth=640\nimHeight=480\n")
    write(folder / "gt" / "gt.txt", "1,1,1,1,5,5,1,-1,-1,-1\n")
    write(folder / "det" / "det.txt", "1,-1,1,1,5,5,0.5\n")
    reports = verify(tmp_path, "mot15")
    (as_dict,) = reports_to_dicts(reports)
    assert "classes" not in as_dict and "ignored_regions" not in as_dict
    header = format_reports(reports).splitlines()[0].split()
    assert "classes" not in header and "ignored" not in header and header[-1] == "notices"
