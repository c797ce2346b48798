"""`verify`: one report per sequence, every problem listed, bad files never crash the run."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import pytest

from roadtrack.datasets.textio import DataError
from roadtrack.datasets.verify import format_reports, reports_to_dicts, verify

SEQINFO = "[Sequence]\nname={name}\nframeRate=25\nseqLength=4\nimWidth=640\nimHeight=480\n"


def make(root: Path, name: str, gt: str | None, det: str | None, seqinfo: bool = True) -> Path:
    folder = root / "MOT15" / "train" / name
    folder.mkdir(parents=True)
    if seqinfo:
        (folder / "seqinfo.ini").write_text(SEQINFO.format(name=name))
    if gt is not None:
        (folder / "gt").mkdir()
        (folder / "gt" / "gt.txt").write_text(gt)
    if det is not None:
        (folder / "det").mkdir()
        (folder / "det" / "det.txt").write_text(det)
    return folder


def test_bad_files_are_problems_not_crashes(tmp_path: Path) -> None:
    gt = "1,1,1,1,5,5,1,-1,-1,-1\n2,1,1,1,5,5,1,-1,-1,-1\n2,2,1,1,5,5,0,-1,-1,-1\n"
    make(tmp_path, "A-good", gt, "1,-1,1,1,5,5,0.5\n")
    bad = make(tmp_path, "B-badgt", "1,1,1,1,5,5,1,-1,-1,-1\n1,2,1,1,x,5,1,-1,-1,-1\n", None)
    make(tmp_path, "C-baddet", gt, "1,-1,1,1,5,5,0.5\n9,-1,1,1,5,5,0.5\n")
    make(tmp_path, "D-noinfo", None, "3,-1,1,1,5,5,0.5\n", seqinfo=False)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # verify collects the data warnings itself
        reports = verify(tmp_path, "MOT15")
    by_name = {r.name: r for r in reports}
    assert list(by_name) == ["A-good", "B-badgt", "C-baddet", "D-noinfo"]

    good = by_name["A-good"]
    assert good.ok and (good.frames, good.width, good.height) == (4, 640, 480)
    assert (good.gt_rows, good.gt_boxes, good.gt_ids) == (3, 2, 1)  # conf 0 not scored
    assert good.density_mean == 0.5 and good.density_max == 1
    assert good.detections == {"det.txt": 1} and good.images == 0

    (problem,) = by_name["B-badgt"].problems
    assert f"{bad / 'gt' / 'gt.txt'}:2:" in problem and "'x' is not a number" in problem

    baddet = by_name["C-baddet"]
    assert baddet.gt_boxes == 2 and baddet.detections == {}
    assert len(baddet.problems) == 1 and "det.txt:2: frame 9 is past" in baddet.problems[0]

    noinfo = by_name["D-noinfo"]
    assert noinfo.notices[0].startswith("no seqinfo.ini; inferred length 3")  # handled
    assert noinfo.problems == ["no gt/gt.txt on a train split: cannot be scored here"]

    text = format_reports(reports)
    header = text.splitlines()[0].split()
    assert header[:3] == ["sequence", "split", "frames"] and "problems" in header
    assert "Problems:" in text and "B-badgt:" in text and "D-noinfo: no seqinfo.ini" in text
    assert text.index("D-noinfo: no seqinfo.ini") > text.index("Notices")
    dicts = reports_to_dicts(reports)
    assert json.loads(json.dumps(dicts))[0]["name"] == "A-good"


def test_missing_det_and_selected_sequences(tmp_path: Path) -> None:
    make(tmp_path, "A", "1,1,1,1,5,5,1,-1,-1,-1\n", None)
    make(tmp_path, "B", "1,1,1,1,5,5,1,-1,-1,-1\n", None)
    (report,) = verify(tmp_path, "mot15", sequences=["B"])
    assert report.name == "B" and report.problems == ["no detections (det/*.txt)"]
    (missing,) = verify(tmp_path, "mot15", sequences=["Z"])
    assert "no such sequence folder" in missing.problems[0]


def test_missing_dataset_folder_raises(tmp_path: Path) -> None:
    with pytest.raises(DataError, match="no such folder"):
        verify(tmp_path, "mot17")


def test_verify_real_data(shared_data: Path) -> None:
    mot15 = {r.name: r for r in verify(shared_data, "mot15")}
    assert (mot15["TUD-Campus"].frames, mot15["TUD-Campus"].gt_ids) == (71, 8)
    assert mot15["TUD-Campus"].ok and mot15["Venice-2"].gt_boxes == 7141
    adl = mot15["ADL-Rundle-6"]
    assert adl.frames == 525 and adl.gt_boxes is None
    assert any(p.startswith("no seqinfo.ini") for p in adl.notices)
    assert "no gt/gt.txt on a train split: cannot be scored here" in adl.problems

    mot17 = verify(shared_data, "mot17", sequences=["MOT17-04-FRCNN"])
    assert mot17[0].images == 8 and mot17[0].problems == ["img1/ has 8 of 1050 frames"]

    traf = {r.name: r for r in verify(shared_data, "traf")}
    assert len(traf) == 6
    assert any("relabelled 259" in p for p in traf["TRAF53_7"].notices)
    assert any("dropped 1 double annotation" in p for p in traf["TRAF53_1"].notices)
    assert not any("repeated" in p for p in traf["TRAF53_5"].notices)
    assert all(r.ok for r in traf.values())  # repaired as documented: nothing left unusable
    assert traf["TRAF53_1"].density_max == 31
    assert "TRAF53_7" in format_reports(list(traf.values()))
