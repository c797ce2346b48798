"""Test splits (KITTI-16 among them): outputs and a submission are written, scores are not."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np
import pytest

from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.motfiles import read_results
from roadtrack.datasets.registry import get_dataset
from roadtrack.datasets.textio import DataError
from roadtrack.harness.cli import main
from roadtrack.harness.runs.submission import write_submission

SEQINFO = ("[Sequence]\nname=KITTI-16\nimDir=img1\nframeRate=10\nseqLength=209\n"
           "imWidth=1224\nimHeight=370\nimExt=.png\n")


@pytest.fixture
def mot15_test(tmp_path: Path) -> Path:
    folder = tmp_path / "MOT15" / "test" / "KITTI-16"
    (folder / "det").mkdir(parents=True)
    (folder / "seqinfo.ini").write_text(SEQINFO)
    (folder / "det" / "det.txt").write_text("1,-1,10,20,30,60,0.9,-1,-1,-1\n")
    return tmp_path


def _outputs() -> dict[str, Boxes]:
    return {"KITTI-16": Boxes.sorted_by_frame(
        frame=np.array([2, 1]), id=np.array([4, 4]),
        xywh=np.array([[11.5, 20, 30, 60], [10, 20, 30, 60]]), conf=np.ones(2))}


def test_kitti16_loads_without_gt_and_is_server_only(mot15_test: Path) -> None:
    seq = get_dataset("mot15").load(mot15_test, "KITTI-16", "test")
    assert seq.gt is None and seq.server_only and seq.info.length == 209
    assert len(seq.detections()) == 1
    with pytest.raises(DataError, match="test sequence.*server only"):
        get_dataset("mot15").load(mot15_test, "KITTI-16", "train")


def test_submission_zip_holds_flat_sequence_files(tmp_path: Path) -> None:
    archive = write_submission(_outputs(), tmp_path / "results", "MOT15", "test", "roadtrack")
    assert archive == tmp_path / "results/MOT15-test/roadtrack/roadtrack-MOT15-test.zip"
    with zipfile.ZipFile(archive) as zf:
        assert zf.namelist() == ["KITTI-16.txt"]
    written = read_results(tmp_path / "results/MOT15-test/roadtrack/data/KITTI-16.txt")
    assert written.frame.tolist() == [1, 2] and written.xywh[1, 0] == 11.5


def test_score_marks_test_sequences_server_only(mot15_test: Path, tmp_path: Path,
                                                capsys) -> None:
    folder = write_submission(_outputs(), tmp_path / "r", "MOT15", "test", "rt").parent / "data"
    out = tmp_path / "s.json"
    rc = main(["score", "--benchmark", "MOT15", "--gt-root", str(mot15_test / "MOT15/test"),
               "--tracker-dir", str(folder), "--json", str(out)])
    assert rc == 0
    assert "server only" in capsys.readouterr().out
    data = json.loads(out.read_text())
    assert data == {"sequences": {}, "combined": {}, "server_only": ["KITTI-16"]}
