"""Fault-injection findings on inputs (datasets/, harness/scoring/): each test names its item.

1. large track ids merged (float64 parse, int64 key overflow); 2. a train sequence without gt;
3. an absurd seqLength; 4. a huge sparse tracker file; 5. `../` in sequence names;
6. messages about the wrong number of columns name the columns expected.
"""

from __future__ import annotations

import shutil
import time
from pathlib import Path

import numpy as np
import pytest

from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.motfiles import read_detections, read_gt, read_results, write_results
from roadtrack.datasets.registry import dataset_names, get_dataset
from roadtrack.datasets.rules import rules_for
from roadtrack.datasets.sequence import SequenceNameError, check_sequence_name
from roadtrack.datasets.textio import DataError
from roadtrack.datasets.traf import read_traf_raw
from roadtrack.harness.cli import main
from roadtrack.harness.scoring.evaldata import prepare
from roadtrack.harness.scoring.score import load_folder_inputs, score

GT_ROW = "{f},{i},10,20,30,60,1,-1,-1,-1"  # MOT15 10-column gt (and a valid tracker row)
CEM_CAMPUS = {"IDF1": 55.8, "IDSW": 7, "MOTA": 52.6, "FP": 13, "FN": 150}  # official devkit


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def make_sequence(split_dir: Path, name: str, length: int = 5, gt: bool = True,
                  seq_length: int | None = None) -> Path:
    """A small MOTChallenge sequence folder: seqinfo.ini, det/det.txt and (if `gt`) gt/gt.txt."""
    folder = split_dir / name
    write(folder / "seqinfo.ini", f"[Sequence]\nname={name}\nimDir=img1\nframeRate=30\n"
          f"seqLength={seq_length or length}\nimWidth=640\nimHeight=480\nimExt=.jpg\n")
    write(folder / "det" / "det.txt",
          "".join(f"{f},-1,10,20,30,60,0.9,-1,-1,-1\n" for f in range(1, length + 1)))
    if gt:
        write(folder / "gt" / "gt.txt",
              "".join(GT_ROW.format(f=f, i=1) + "\n" for f in range(1, length + 1)))
    return folder


def write_tracker(tracker_dir: Path, names: list[str], length: int = 5) -> Path:
    for name in names:
        write(tracker_dir / f"{name}.txt",
              "".join(GT_ROW.format(f=f, i=7) + "\n" for f in range(1, length + 1)))
    return tracker_dir


# -- 1. large ids ------------------------------------------------------------------------------

@pytest.mark.parametrize("first, second", [
    (9007199254740992, 9007199254740993),
    (123456789012345678, 123456789012345679),
    (2**63 - 2, 2**63 - 1),
])
@pytest.mark.parametrize("reader", [read_gt, read_results])
def test_large_ids_stay_distinct_and_exact(tmp_path: Path, reader, first: int,
                                           second: int) -> None:
    """Item 1: ids above 2**53 are read exactly as int64, never merged through float64."""
    path = write(tmp_path / "f.txt", f"{GT_ROW.format(f=1, i=first)}\n"
                                     f"{GT_ROW.format(f=1, i=second)}\n"
                                     f"{GT_ROW.format(f=2, i=f'{second}.000')}\n")
    boxes = reader(path)
    assert boxes.id.dtype == np.int64
    assert boxes.id.tolist() == [first, second, second]


@pytest.mark.parametrize("value, line, words", [
    ("1e20", 2, "id 1e20 does not fit in a 64-bit integer"),
    ("9223372036854775808", 2, "id 9223372036854775808 does not fit in a 64-bit integer"),
    ("-9223372036854775809", 2, "does not fit in a 64-bit integer"),
    ("9007199254740993.5", 2, "id 9007199254740993.5 is not an integer"),
])
def test_id_that_is_no_int64_is_refused_with_file_and_line(tmp_path: Path, value: str,
                                                           line: int, words: str) -> None:
    """Item 1: an id that is not an integer, or does not fit int64, names the file and line."""
    for reader in (read_gt, read_results):
        path = write(tmp_path / "f.txt", f"{GT_ROW.format(f=1, i=1)}\n"
                                         f"{GT_ROW.format(f=2, i=value)}\n")
        with pytest.raises(DataError) as info:
            reader(path)
        assert info.value.line == line and f"{path}:{line}:" in str(info.value)
        assert words in str(info.value), str(info.value)


def test_large_ids_survive_traf_raw_and_written_results(tmp_path: Path) -> None:
    """Item 1: raw TRAF ids and `write_results` keep ids above 2**53 exact as well."""
    big = 2**53
    raw = write(tmp_path / "T_gt.txt", f"1,2,10,20,30,40,{big},50,20,30,40,{big + 1}\n"
                                       f"2,1,10,20,30,40,{big + 1}\n")
    assert read_traf_raw(raw).id.tolist() == [big, big + 1, big + 1]
    boxes = _boxes([1, 1, 2], [big + 1, big + 3, 2**63 - 1])
    write_results(tmp_path / "out.txt", boxes)
    assert read_results(tmp_path / "out.txt").id.tolist() == [big + 1, big + 3, 2**63 - 1]


def test_huge_frame_is_refused_not_wrapped(tmp_path: Path) -> None:
    """Item 1: the frame column is exact int64 too: 1e20 is refused, not wrapped negative."""
    path = write(tmp_path / "det.txt", "1,-1,10,20,30,60,0.9\n1e20,-1,10,20,30,60,0.9\n")
    with pytest.raises(DataError, match=r":2: frame 1e20 does not fit in a 64-bit integer"):
        read_detections(path)


@pytest.mark.parametrize("base", [2**53, 123456789012345678])
def test_cem_relabelled_to_large_ids_scores_as_published(shared_data: Path, tmp_path: Path,
                                                         base: int) -> None:
    """Item 1: TUD-Campus with CEM's ids moved above 2**53 scores as the official devkit."""
    gt_root = shared_data / "MOT15/train"
    lines = (shared_data / "reference/CEM/TUD-Campus.txt").read_text().splitlines()
    moved = []
    for raw in lines:
        if raw.strip():
            f, i, rest = raw.split(",", 2)
            moved.append(f"{f},{base + int(float(i))},{rest}")
    write(tmp_path / "big" / "TUD-Campus.txt", "\n".join(moved) + "\n")
    rules = rules_for("MOT15")
    found = load_folder_inputs("MOT15", gt_root, tmp_path / "big", ["TUD-Campus"])
    big = score(found.sequences, rules).sequences["TUD-Campus"]
    plain = load_folder_inputs("MOT15", gt_root, shared_data / "reference/CEM", ["TUD-Campus"])
    assert big == score(plain.sequences, rules).sequences["TUD-Campus"]
    for key, value in CEM_CAMPUS.items():
        assert round(big[key], 1) == value, (key, big[key])


def _boxes(frames: list[int], ids: list[int]) -> Boxes:
    n = len(frames)
    return Boxes.sorted_by_frame(frame=np.array(frames, np.int64), id=np.array(ids, np.int64),
                                 xywh=np.tile([10.0, 20, 30, 60], (n, 1)), conf=np.ones(n),
                                 row=np.arange(n))


def test_uniqueness_check_does_not_overflow() -> None:
    """Item 1: evaldata's (frame, id) uniqueness check is right for ids near 2**62."""
    big = 4611686018427387904  # 2**62: frame * (max id + 1) + id overflowed int64
    rules = rules_for("MOT15")
    gt = _boxes([1, 2, 3, 4, 5], [1, 1, 1, 1, 1])
    with pytest.raises(ValueError) as info:
        prepare(gt, _boxes([1, 3, 3], [5, big, big]), rules, 5, "SEQ")
    message = str(info.value)
    assert f"id {big} more than once in frame 3" in message, message
    assert "data rows 2 and 3" in message, message
    # Distinct (frame, id) pairs whose packed keys collided: not a duplicate.
    prepared = prepare(gt, _boxes([5, 1, 2], [0, 4, big]), rules, 5, "SEQ")
    assert prepared.num_tracker_ids == 3


# -- 2. a train sequence without gt -------------------------------------------------------------

@pytest.mark.parametrize("split_name", ["train", "MOT15-train"])
@pytest.mark.parametrize("remove", ["gt/gt.txt", "gt"])
def test_train_sequence_without_gt_is_an_error_for_score(tmp_path: Path, capsys, remove: str,
                                                         split_name: str) -> None:
    """Item 2: a train sequence that lost gt/gt.txt (or gt/) fails `score`, exit 2."""
    split = tmp_path / "MOT15" / split_name
    for name in ("SEQ-A", "SEQ-B"):
        make_sequence(split, name)
    lost = split / "SEQ-B" / remove
    if lost.is_file():
        lost.unlink()
    else:
        shutil.rmtree(lost)
    tracker = write_tracker(tmp_path / "trk", ["SEQ-A", "SEQ-B"])
    out = tmp_path / "s.json"
    rc = main(["score", "--benchmark", "MOT15", "--gt-root", str(split),
               "--tracker-dir", str(tracker), "--json", str(out)])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert str(split / "SEQ-B" / "gt" / "gt.txt") in err
    assert "SEQ-B is a train sequence" in err and "must have ground truth" in err, err
    assert not out.exists()


def test_test_sequence_without_gt_stays_server_only(tmp_path: Path, capsys) -> None:
    """Item 2: under a test split folder a sequence without gt is still server only."""
    make_sequence(tmp_path / "MOT15" / "test", "SEQ-T", gt=False)
    make_sequence(tmp_path / "MOT15" / "test", "SEQ-G")
    tracker = write_tracker(tmp_path / "trk", ["SEQ-G"])
    found = load_folder_inputs("MOT15", tmp_path / "MOT15" / "test", tracker)
    assert found.server_only == ["SEQ-T"]
    assert [s.name for s in found.sequences] == ["SEQ-G"]


# -- 3. seqLength beyond the data ----------------------------------------------------------------

def test_absurd_seq_length_is_a_data_error_naming_seqinfo_and_line(tmp_path: Path) -> None:
    """Item 3: seqLength=1000000000 for 5 annotated frames fails at load, not in numpy."""
    make_sequence(tmp_path / "MOT15" / "train", "SEQ", seq_length=1_000_000_000)
    seqinfo = tmp_path / "MOT15" / "train" / "SEQ" / "seqinfo.ini"
    with pytest.raises(DataError) as info:
        get_dataset("mot15").load(tmp_path, "SEQ")
    err = info.value
    assert err.path == str(seqinfo) and err.line == 5, str(err)
    assert "seqLength = 1000000000 is far beyond the data" in str(err)
    assert "last frame with a box 5" in str(err)


def test_absurd_seq_length_exits_2_in_score(tmp_path: Path, capsys) -> None:
    """Item 3: `harness score` turns it into exit 2 with the message, no allocation error."""
    split = tmp_path / "MOT15" / "train"
    make_sequence(split, "SEQ", seq_length=1_000_000_000)
    rc = main(["score", "--benchmark", "MOT15", "--gt-root", str(split),
               "--tracker-dir", str(write_tracker(tmp_path / "trk", ["SEQ"]))])
    err = capsys.readouterr().err
    assert rc == 2 and "seqinfo.ini:5: seqLength = 1000000000" in err, err


def test_traf_frame_far_beyond_its_lines_is_a_data_error(tmp_path: Path) -> None:
    """Item 3: a raw TRAF file's length is its last frame: 300000 after 1 line is refused."""
    raw = write(tmp_path / "T_gt.txt", "1,1,10,20,30,40,0\n\n300000,1,10,20,30,40,0\n")
    with pytest.raises(DataError, match=r"T_gt.txt:3: frame 300000 is far beyond the file's 2 "):
        read_traf_raw(raw)


@pytest.mark.parametrize("seq_length", [100_000, 50])
def test_believable_seq_length_still_loads(tmp_path: Path, seq_length: int) -> None:
    """Item 3: the bound leaves room: up to 100,000 frames (or 10x the data) loads as written."""
    make_sequence(tmp_path / "MOT15" / "train", "SEQ", seq_length=seq_length)
    assert get_dataset("mot15").load(tmp_path, "SEQ").info.length == seq_length


# -- 4. a huge (sparse) tracker file ------------------------------------------------------------

@pytest.mark.parametrize("size, length, words", [
    (1 << 20, 10, "not a text file (NUL byte at offset 0)"),  # within the size bound
    (64 << 20, 1, "more than a tracker output of a 1-frame sequence can be"),
    (1 << 30, 71, "more than a tracker output of a 71-frame sequence can be"),
], ids=["1MiB", "64MiB", "1GiB"])
def test_sparse_tracker_file_is_refused_fast(tmp_path: Path, size: int, length: int,
                                             words: str) -> None:
    """Item 4: a sparse file (all NUL) is refused in well under a second, not after minutes."""
    path = tmp_path / "SEQ.txt"
    with open(path, "wb") as handle:
        handle.truncate(size)  # sparse: no disk blocks
    start = time.perf_counter()
    with pytest.raises(DataError) as info:
        read_results(path, length=length)
    assert time.perf_counter() - start < 5
    assert info.value.path == str(path) and words in str(info.value), str(info.value)


def test_sparse_tracker_file_exits_2_in_score(tmp_path: Path, capsys) -> None:
    """Item 4: through `harness score`: exit 2 naming the file, before reading it."""
    split = tmp_path / "MOT15" / "train"
    make_sequence(split, "SEQ")
    tracker = tmp_path / "trk"
    tracker.mkdir()
    with open(tracker / "SEQ.txt", "wb") as handle:
        handle.seek((1 << 30) - 1)
        handle.write(b"\n")
    rc = main(["score", "--benchmark", "MOT15", "--gt-root", str(split),
               "--tracker-dir", str(tracker)])
    err = capsys.readouterr().err
    assert rc == 2 and str(tracker / "SEQ.txt") in err and "(not read)" in err, err


# -- 5. `../` in sequence names -----------------------------------------------------------------

@pytest.fixture
def escape_root(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A data root with MOT17/train/MOT17-02-FRCNN and, outside the split, MOT17/x."""
    monkeypatch.setenv("ROADTRACK_CACHE", str(tmp_path / "cache"))
    root = tmp_path / "data"
    for folder in (root / "MOT17" / "train", root / "MOT17"):
        name = "MOT17-02-FRCNN" if folder.name == "train" else "x"
        seq = make_sequence(folder, name)
        write(seq / "gt" / "gt.txt", "".join(f"{f},1,10,20,30,60,1,1,1\n" for f in range(1, 6)))
    return root


@pytest.mark.parametrize("command", ["verify", "detect", "compare"])
def test_path_as_sequence_name_exits_2(escape_root: Path, tmp_path: Path, capsys,
                                       command: str) -> None:
    """Item 5: verify, detect and compare refuse `--sequences ../x` instead of reading it."""
    common = ["--dataset", "mot17", "--data-root", str(escape_root), "--sequences", "../x"]
    argv = {
        "verify": ["datasets", "verify", "mot17", "--data-root", str(escape_root),
                   "--sequences", "../x"],
        "detect": ["detect", *common, "--detections", "public"],
        "compare": ["compare", *common, "--executor", "serial", "--no-progress",
                    "--out", str(tmp_path / "out")],
    }[command]
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc == 2, err
    assert "'../x' is not a sequence name" in err, err


BAD_NAMES = ["../x", "..", ".", "", "a/b", "a\\b", "/abs", "C:x"]


@pytest.mark.parametrize("dataset", dataset_names())
def test_every_adapter_refuses_a_path_as_name(escape_root: Path, dataset: str) -> None:
    """Item 5: one check, applied to every registered adapter's load and has_sequence."""
    ds = get_dataset(dataset)
    for name in BAD_NAMES:
        with pytest.raises(SequenceNameError, match="is not a sequence name"):
            ds.load(escape_root, name)
        with pytest.raises(SequenceNameError):
            ds.has_sequence(escape_root, name)
    assert check_sequence_name("MOT17-02-FRCNN") == "MOT17-02-FRCNN"
    assert check_sequence_name("a..b") == "a..b"  # dots inside a name are fine


# -- 6. column messages --------------------------------------------------------------------------

@pytest.mark.parametrize("reader, text, words", [
    (read_gt, "1,1,10,20,30\n", "expected 9 to 10 values, found 5; columns: frame, id, x, y, w, "
     "h, conf, class, visibility (9, MOT16/17/20) or frame, id, x, y, w, h, conf, -1, -1, -1"),
    (read_gt, "1,1,10,20,30,60,1,-1,-1,-1\n2,1,10,20,30,60,1,1,1\n",
     "row has 9 values, the first row 10; columns: frame, id, x, y, w, h, conf, class"),
    (read_detections, "1,-1,10,20,30\n",
     "expected 7 to 11 values, found 5; columns: frame, -1, x, y, w, h, score"),
    (read_results, "1,1,10,20,30\n",
     "expected 6 to 10 values, found 5; columns: frame, id, x, y, w, h[, conf, class, -1, -1]"),
    (read_results, "1,1,10,20,30,60\n2,1,10,20,30,60,1,-1,-1,-1,5,6\n", "found 12; columns:"),
], ids=["gt-short", "gt-mixed", "det-short", "results-short", "results-long"])
def test_wrong_column_count_names_the_columns(tmp_path: Path, reader, text: str,
                                              words: str) -> None:
    """Item 6: a row of the wrong width is told which columns the file should have."""
    path = write(tmp_path / "f.txt", text)
    with pytest.raises(DataError) as info:
        reader(path)
    assert words in str(info.value), str(info.value)
