"""`harness score`: the interface other tools rely on (flags, JSON schema, exit codes)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest

from roadtrack.harness.cli import main

JSON_METRICS = {
    "HOTA", "DetA", "AssA", "LocA", "MOTA", "MOTP", "IDF1", "IDP", "IDR", "MT", "PT", "ML",
    "FP", "FN", "IDSW", "Frag", "GT_Dets", "GT_IDs", "MOTA_noFP",
}
COUNTS = {"MT", "PT", "ML", "FP", "FN", "IDSW", "Frag", "GT_Dets", "GT_IDs"}


def _score(shared_data: Path, tmp_path: Path, tracker_dir: Path, *extra: str) -> int:
    return main([
        "score", "--benchmark", "MOT15", "--gt-root", str(shared_data / "MOT15/train"),
        "--tracker-dir", str(tracker_dir), "--sequences", "TUD-Campus,TUD-Stadtmitte", *extra,
    ])


def test_score_writes_json_csv_and_table(shared_data: Path, tmp_path: Path, capsys) -> None:
    out_json, out_csv = tmp_path / "s.json", tmp_path / "s.csv"
    rc = _score(shared_data, tmp_path, shared_data / "reference/CEM",
                "--json", str(out_json), "--csv", str(out_csv))
    assert rc == 0
    table = capsys.readouterr().out
    assert "TUD-Campus" in table and "COMBINED" in table and "52.6" in table
    data = json.loads(out_json.read_text())
    assert set(data) == {"sequences", "combined"}
    assert set(data["sequences"]) == {"TUD-Campus", "TUD-Stadtmitte"}
    for metrics in [*data["sequences"].values(), data["combined"]]:
        assert JSON_METRICS <= set(metrics)
        assert all(isinstance(metrics[k], int) for k in COUNTS)
    assert data["sequences"]["TUD-Campus"]["FP"] == 13
    assert round(data["sequences"]["TUD-Campus"]["MOTA"], 1) == 52.6  # percent, not a fraction
    frame = pd.read_csv(out_csv, index_col=0)
    assert list(frame.index) == ["TUD-Campus", "TUD-Stadtmitte", "COMBINED"]
    assert frame.loc["TUD-Stadtmitte", "IDSW"] == 7


def _copy_tracker(shared_data: Path, tmp_path: Path) -> Path:
    folder = tmp_path / "CEM"
    folder.mkdir()
    for name in ("TUD-Campus", "TUD-Stadtmitte"):
        shutil.copy(shared_data / "reference/CEM" / f"{name}.txt", folder)
    return folder


@pytest.mark.parametrize(
    "corrupt, message",
    [
        (lambda lines: lines[:4] + ["5,3,1,2,abc,7,-1,-1,-1,-1"] + lines[4:], ":5: column 5"),
        (lambda lines: lines + [lines[-1]], "twice in frame"),
        (lambda lines: lines[:2] + ["999,1,10,10,5,5,1,-1,-1,-1"] + lines[2:], "past the sequence"),
        (lambda lines: lines[:1] + ["1,77,10,10,0,5,1,-1,-1,-1"] + lines[1:], ":2: box width"),
        (lambda lines: lines[:3] + ["1,2,3"] + lines[3:], ":4: expected 6 to 10 values"),
    ],
    ids=["not-a-number", "duplicate-id", "frame-out-of-range", "zero-width", "short-row"],
)
def test_bad_tracker_output_exit_2_names_file_and_line(
    shared_data: Path, tmp_path: Path, capsys, corrupt, message: str
) -> None:
    folder = _copy_tracker(shared_data, tmp_path)
    bad = folder / "TUD-Campus.txt"
    lines = bad.read_text().splitlines()
    bad.write_text("\n".join(corrupt(lines)) + "\n")
    out_json = tmp_path / "never.json"
    rc = _score(shared_data, tmp_path, folder, "--json", str(out_json))
    err = capsys.readouterr().err
    assert rc == 2
    assert str(bad) in err and message in err, err
    assert "Traceback" not in err
    assert not out_json.exists()  # nothing half-written


def test_missing_tracker_file_and_folders(shared_data: Path, tmp_path: Path, capsys) -> None:
    folder = _copy_tracker(shared_data, tmp_path)
    (folder / "TUD-Stadtmitte.txt").unlink()
    assert _score(shared_data, tmp_path, folder) == 2
    assert "no tracker output for sequence TUD-Stadtmitte" in capsys.readouterr().err
    assert _score(shared_data, tmp_path, tmp_path / "nope") == 2
    assert "tracker folder not found" in capsys.readouterr().err
    rc = main(["score", "--benchmark", "MOT15", "--gt-root", str(tmp_path / "nogt"),
               "--tracker-dir", str(folder)])
    assert rc == 2 and "gt root not found" in capsys.readouterr().err


def test_empty_tracker_file_is_valid_and_scores_all_fn(shared_data: Path, tmp_path: Path) -> None:
    folder = _copy_tracker(shared_data, tmp_path)
    (folder / "TUD-Campus.txt").write_text("")
    out_json = tmp_path / "s.json"
    assert _score(shared_data, tmp_path, folder, "--json", str(out_json)) == 0
    campus = json.loads(out_json.read_text())["sequences"]["TUD-Campus"]
    assert (campus["FN"], campus["FP"], campus["MOTA"], campus["ML"]) == (359, 0, 0.0, 8)


def test_help_lists_subcommands(capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for command in ("datasets", "score", "bench"):
        assert command in out
