"""MOTChallenge layout adapter: synthetic layouts for every rule, the real MOT15/MOT17 copies."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from roadtrack.datasets.mot import (
    find_sequence,
    is_known_test_sequence,
    known_test_sequences,
    list_sequences,
    load_sequence,
)
from roadtrack.datasets.notices import InferredInfoWarning
from roadtrack.datasets.textio import DataError

SEQINFO = (
    "[Sequence]\nname={name}\nimDir=img1\nframeRate=25\nseqLength={length}\n"
    "imWidth=640\nimHeight=480\nimExt=.jpg\n"
)
GT10 = "1,1,10,10,20,40,1,-1,-1,-1\n2,1,12,10,20,40,1,-1,-1,-1\n2,2,100,50,30,60,0,-1,-1,-1\n"
GT9 = "1,1,10,10,20,40,1,1,1\n2,1,12,10,20,40,1,1,0.5\n2,2,100,50,30,60,1,7,1\n"
DET = "2,-1,12,10,20,40,0.9\n1,-1,10,10,20,40,0.8\n"


def make_seq(
    root: Path,
    bench: str,
    split: str,
    name: str,
    *,
    gt: str | None = GT10,
    det: dict[str, str] | None = None,
    length: int | None = 5,
) -> Path:
    folder = root / bench / split / name
    folder.mkdir(parents=True)
    if length is not None:
        (folder / "seqinfo.ini").write_text(SEQINFO.format(name=name, length=length))
    if gt is not None:
        (folder / "gt").mkdir()
        (folder / "gt" / "gt.txt").write_text(gt)
    for file, text in ({"det.txt": DET} if det is None else det).items():
        (folder / "det").mkdir(exist_ok=True)
        (folder / "det" / file).write_text(text)
    return folder


def test_load_train_sequence(tmp_path: Path) -> None:
    path = make_seq(tmp_path, "MOT15", "train", "A")
    seq = load_sequence(path, "mot15", "train")
    assert (seq.name, seq.benchmark, seq.split, seq.rules.name) == ("A", "MOT15", "train", "MOT15")
    assert seq.info.length == 5 and seq.info.inferred == ()
    assert seq.has_gt and not seq.server_only
    assert len(seq.gt) == 3 and (seq.gt.cls == -1).all()
    assert seq.images == []
    det = seq.detections()
    assert det.frame.tolist() == [1, 2]  # unsorted file, sorted boxes
    assert seq.det_files() == ["det.txt"]


def test_fps_argument_overrides_seqinfo(tmp_path: Path) -> None:
    path = make_seq(tmp_path, "MOT15", "train", "A")
    assert load_sequence(path, "MOT15", "train", fps=7).info.fps == 7.0


def test_gt_frame_past_seqinfo_length(tmp_path: Path) -> None:
    path = make_seq(tmp_path, "MOT15", "train", "A", length=1)
    with pytest.raises(DataError) as info:
        load_sequence(path, "MOT15", "train")
    assert info.value.path == str(path / "gt" / "gt.txt") and info.value.line == 2
    assert "past the sequence's last frame 1" in str(info.value)


def test_detection_frame_past_length_and_missing_file(tmp_path: Path) -> None:
    path = make_seq(
        tmp_path, "MOT15", "train", "A", det={"det.txt": "9,-1,1,1,5,5,1\n", "frcnn.txt": DET}
    )
    seq = load_sequence(path, "MOT15", "train")
    with pytest.raises(DataError, match=r"det\.txt:1: frame 9 is past"):
        seq.detections()
    with pytest.raises(DataError, match="det files present: det.txt, frcnn.txt") as info:
        seq.detections("sdp.txt")
    assert info.value.path == str(path / "det" / "sdp.txt")


def test_test_split_has_no_gt(tmp_path: Path) -> None:
    path = make_seq(tmp_path, "MOT17", "test", "MOT17-01-FRCNN", gt=None)
    seq = load_sequence(path, "MOT17", "test")
    assert seq.gt is None and not seq.has_gt and seq.server_only


def test_train_without_gt_is_server_only(tmp_path: Path) -> None:
    path = make_seq(tmp_path, "MOT15", "train", "A", gt=None)
    assert load_sequence(path, "MOT15", "train").server_only


@pytest.mark.parametrize("bench", ["MOT16", "MOT17", "MOT20"])
def test_class_benchmarks_require_nine_columns(tmp_path: Path, bench: str) -> None:
    path = make_seq(tmp_path, bench, "train", "S", gt="\n" + GT10)
    with pytest.raises(DataError) as info:
        load_sequence(path, bench, "train")
    assert info.value.line == 2
    assert f"{bench} requires the 9-column gt layout with classes" in str(info.value)
    assert "found 10 values" in str(info.value)
    good = load_sequence(make_seq(tmp_path, bench, "train", "T", gt=GT9), bench, "train")
    assert good.gt.cls.tolist() == [1, 1, 7] and good.gt.vis.tolist() == [1, 0.5, 1]


def test_traf_in_mot_layout_reads_nine_or_ten_columns(tmp_path: Path) -> None:
    nine = "1,0,10,10,20,40,1,-1,1\n2,0,12,10,20,40,1,-1,1\n"
    for name, gt in (("T9", nine), ("T10", GT10)):
        seq = load_sequence(make_seq(tmp_path, "TRAF", "train", name, gt=gt), "TRAF", "train")
        assert seq.rules.name == "TRAF" and seq.has_gt


def test_empty_gt_file(tmp_path: Path) -> None:
    path = make_seq(tmp_path, "MOT17", "train", "S", gt="")
    with pytest.raises(DataError, match="file is empty") as info:
        load_sequence(path, "MOT17", "train")
    assert info.value.path == str(path / "gt" / "gt.txt")


def test_missing_seqinfo_is_inferred_with_one_warning(tmp_path: Path) -> None:
    det = {"det.txt": "7,-1,600,400,39,79,0.9\n"}
    path = make_seq(tmp_path, "MOT15", "train", "A", length=None, det=det)
    with pytest.warns(InferredInfoWarning) as caught:
        seq = load_sequence(path, "MOT15", "train")
    assert len(caught) == 1 and "A: no seqinfo.ini" in str(caught[0].message)
    assert (seq.info.length, seq.info.size, seq.info.fps) == (7, (640, 480), 30.0)
    assert "length" in seq.info.inferred


def test_missing_seqinfo_with_images(tmp_path: Path) -> None:
    cv2 = pytest.importorskip("cv2")
    path = make_seq(tmp_path, "MOT15", "train", "A", length=None)
    (path / "img1").mkdir()
    for k in range(1, 10):
        cv2.imwrite(str(path / "img1" / f"{k:06d}.jpg"), np.zeros((20, 30, 3), np.uint8))
    with pytest.warns(InferredInfoWarning):
        seq = load_sequence(path, "MOT15", "train")
    assert (seq.info.length, seq.info.size) == (9, (30, 20))
    assert [p.name for p in seq.images][:2] == ["000001.jpg", "000002.jpg"]
    assert len(seq.images) == 9


def test_bad_seqinfo_is_reported(tmp_path: Path) -> None:
    path = make_seq(tmp_path, "MOT15", "train", "A")
    (path / "seqinfo.ini").write_text(SEQINFO.format(name="A", length="many"))
    with pytest.raises(DataError, match="seqLength = 'many' is not an integer") as info:
        load_sequence(path, "MOT15", "train")
    assert info.value.line == 5


def test_missing_folders(tmp_path: Path) -> None:
    with pytest.raises(DataError, match="no such folder") as info:
        list_sequences(tmp_path, "MOT15", "train")
    assert info.value.path == str(tmp_path / "MOT15" / "train")
    with pytest.raises(DataError, match="sequence folder not found"):
        load_sequence(tmp_path / "nope", "MOT15", "train")
    make_seq(tmp_path, "MOT15", "train", "A")
    make_seq(tmp_path, "MOT15", "train", "B")
    assert list_sequences(tmp_path, "MOT15", "train") == ["A", "B"]
    with pytest.raises(DataError, match="MOT15 train has: A, B"):
        find_sequence(tmp_path, "MOT15", "train", "C")
    with pytest.raises(ValueError, match="unknown split"):
        list_sequences(tmp_path, "MOT15", "val")
    with pytest.raises(ValueError, match="unknown benchmark"):
        load_sequence(tmp_path / "MOT15" / "train" / "A", "MOT99", "train")


def test_known_test_sequences() -> None:
    mot15 = known_test_sequences("MOT15")
    assert len(mot15) == 11 and {"KITTI-16", "KITTI-19", "Venice-1"} <= mot15
    assert is_known_test_sequence("MOT17", "MOT17-01-FRCNN")
    assert not is_known_test_sequence("MOT17", "MOT17-02-FRCNN")
    assert not is_known_test_sequence("MOT15", "KITTI-13")


def test_kitti16_is_a_test_sequence(tmp_path: Path) -> None:
    make_seq(tmp_path, "MOT15", "train", "KITTI-13")
    with pytest.raises(DataError, match="KITTI-16 is a MOT15 test sequence: its gt is not public"):
        find_sequence(tmp_path, "MOT15", "train", "KITTI-16")
    path = make_seq(tmp_path, "MOT15", "test", "KITTI-16", gt=None)
    with pytest.raises(DataError, match="server only.*its folder is at"):
        find_sequence(tmp_path, "MOT15", "train", "KITTI-16")
    seq = load_sequence(find_sequence(tmp_path, "MOT15", "test", "KITTI-16"), "MOT15", "test")
    assert seq.path == path and seq.gt is None and seq.server_only


# --------------------------------------------------------------------------- real data

# Official MOT15 train statistics (motchallenge.net; frames and ids as in shared/data/README.md):
# frames, scored gt boxes (conf != 0), ids of scored boxes.
MOT15_OFFICIAL = {
    "KITTI-13": (340, 762, 42),
    "KITTI-17": (145, 683, 9),
    "TUD-Campus": (71, 359, 8),
    "TUD-Stadtmitte": (179, 1156, 10),
    "Venice-2": (600, 7141, 26),
    "ETH-Sunnyday": (354, 1858, 30),
    "ETH-Pedcross2": (837, 6263, 133),
    "PETS09-S2L1": (795, 4476, 19),
}
# Official MOT17 train statistics: frames, pedestrian boxes (class 1, conf != 0), their ids.
MOT17_OFFICIAL = {
    "MOT17-02-FRCNN": (600, 18581, 62),
    "MOT17-04-FRCNN": (1050, 47557, 83),
    "MOT17-05-FRCNN": (837, 6917, 133),
    "MOT17-09-FRCNN": (525, 5325, 26),
    "MOT17-10-FRCNN": (654, 12839, 57),
    "MOT17-11-FRCNN": (900, 9436, 75),
    "MOT17-13-FRCNN": (750, 11642, 110),
}
MOT17_IMAGES = {"02": 4, "04": 8, "05": 6, "09": 4, "10": 5, "11": 7, "13": 5}


@pytest.mark.parametrize("name", sorted(MOT15_OFFICIAL))
def test_mot15_counts_match_official(shared_data: Path, name: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # these have a seqinfo.ini: nothing to infer
        seq = load_sequence(shared_data / "MOT15" / "train" / name, "MOT15", "train")
    scored = seq.gt.select(seq.gt.conf != 0)
    assert (seq.info.length, len(scored), len(np.unique(scored.id))) == MOT15_OFFICIAL[name]
    assert len(seq.detections()) > 0 and len(seq.detections("det_frcnn.txt")) > 0


def test_mot15_lists_all_train_sequences(shared_data: Path) -> None:
    names = list_sequences(shared_data, "MOT15", "train")
    assert set(MOT15_OFFICIAL) | {"ADL-Rundle-6", "ADL-Rundle-8", "ETH-Bahnhof"} == set(names)


def test_adl_rundle_6_infers_seqinfo(shared_data: Path) -> None:
    path = shared_data / "MOT15" / "train" / "ADL-Rundle-6"
    with pytest.warns(InferredInfoWarning, match="ADL-Rundle-6") as caught:
        seq = load_sequence(path, "MOT15", "train")
    assert len([w for w in caught if w.category is InferredInfoWarning]) == 1
    assert seq.info.length == 525 and seq.info.size == (1920, 1080)
    assert seq.gt is None and seq.server_only
    with pytest.raises(DataError, match="det files present: det_frcnn.txt"):
        seq.detections()
    assert len(seq.detections("det_frcnn.txt")) == 4325


def test_kitti16_under_real_mot15_train(shared_data: Path) -> None:
    with pytest.raises(DataError, match="KITTI-16 is a MOT15 test sequence"):
        find_sequence(shared_data, "MOT15", "train", "KITTI-16")


@pytest.mark.parametrize("name", sorted(MOT17_OFFICIAL))
def test_mot17_counts_images_and_sorted_dets(shared_data: Path, name: str) -> None:
    seq = load_sequence(shared_data / "MOT17" / "train" / name, "MOT17", "train")
    rules = seq.rules
    scored = seq.gt.select((seq.gt.conf != 0) & np.isin(seq.gt.cls, rules.eval_classes))
    assert (seq.info.length, len(scored), len(np.unique(scored.id))) == MOT17_OFFICIAL[name]
    assert len(seq.images) == MOT17_IMAGES[name[6:8]]
    assert seq.images[0].name == "000001.jpg"
    det_path = seq.path / "det" / "det.txt"
    file_frames = np.loadtxt(det_path, delimiter=",", usecols=0)
    assert (np.diff(file_frames) < 0).any()  # the file is not sorted...
    det = seq.detections()
    assert (np.diff(det.frame) >= 0).all()  # ...the boxes are
    assert len(det) == len(file_frames)
    assert np.array_equal(np.sort(file_frames), det.frame)
