"""`harness datasets list|verify|export-traf` and the config file behind them."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from roadtrack.datasets.textio import DataError
from roadtrack.harness.cli import main
from roadtrack.harness.runs.config import load_config


def test_list_marks_what_is_under_the_data_root(shared_data: Path, capsys) -> None:
    assert main(["datasets", "list", "--data-root", str(shared_data)]) == 0
    lines = {line.split()[0]: line for line in capsys.readouterr().out.splitlines() if line}
    assert "found" in lines["mot17"].split()[1] and lines["mot16"].split()[1:3] == ["not", "found"]
    assert lines["traf"].split()[1] == "found"


def test_verify_reports_every_sequence_and_problem(shared_data: Path, tmp_path: Path,
                                                   capsys) -> None:
    out = tmp_path / "verify.json"
    assert main(["datasets", "verify", "traf", "--data-root", str(shared_data), "--fps", "25",
                 "--json", str(out)]) == 0  # only notices: every repair is deterministic
    text = capsys.readouterr().out
    assert "TRAF53_7" in text and "relabelled 259" in text and "dropped 1 double" in text
    reports = {r["name"]: r for r in json.loads(out.read_text())}
    assert len(reports) == 6 and reports["TRAF53_1"]["fps"] == 25.0
    assert reports["TRAF29"]["frames"] == 3099


def test_verify_exits_1_when_a_sequence_has_a_problem(shared_data: Path, capsys) -> None:
    """MOT17-04's copy here has 8 of its 1050 frames: a detector could not see the others."""
    assert main(["datasets", "verify", "mot17", "--data-root", str(shared_data),
                 "--sequences", "MOT17-04-FRCNN"]) == 1
    out = capsys.readouterr().out
    assert "img1/ has 8 of 1050 frames" in out and "1 of 1 sequences have problems" in out


def test_verify_unknown_dataset_and_missing_root(tmp_path: Path, capsys) -> None:
    assert main(["datasets", "verify", "kitti99", "--data-root", str(tmp_path)]) == 2
    assert "unknown dataset 'kitti99'" in capsys.readouterr().err
    assert main(["datasets", "verify", "mot17", "--data-root", str(tmp_path / "none")]) == 2
    err = capsys.readouterr().err
    assert "data root does not exist (taken from --data-root)" in err


def test_config_supplies_data_root_and_fps(shared_data: Path, tmp_path: Path, capsys,
                                           monkeypatch) -> None:
    monkeypatch.delenv("ROADTRACK_DATA", raising=False)
    config = tmp_path / "c.yaml"
    config.write_text(f"data_root: {shared_data}\ndatasets:\n  traf:\n    fps: 12\n")
    out = tmp_path / "v.json"
    assert main(["datasets", "verify", "traf", "--config", str(config), "--sequences",
                 "TRAF53_5", "--json", str(out)]) == 0
    (report,) = json.loads(out.read_text())
    assert report["fps"] == 12.0


@pytest.mark.parametrize("text, message, line", [
    ("data_rot: x\n", "unknown key 'data_rot'", 1),
    ("datasets:\n  traf:\n    fsp: 3\n", "unknown key 'fsp' in datasets.traf", 3),
    ("datasets:\n  nope: {}\n", "unknown dataset 'nope'", 2),
    ("datasets:\n  traf:\n    fps: fast\n", "datasets.traf.fps: expected a number", 3),
    ("data_root: [1, 2]\n", "data_root: expected a folder path", 1),
    ("data_root: x\n  bad: [\n", "not valid YAML", 2),
    ("experiments:\n  a:\n    dataset: traf\n    motion: [constvel, simcia]\n",
     "unknown motion model 'simcia'", 4),
    ("experiments:\n  a:\n    dataset: traf\n    params: {simcai: {phi: [30, -1]}}\n",
     "experiments.a.params.simcai", 4),
    ("experiments:\n  a:\n    dataset: traf\n    tracker:\n      max_age: [3]\n"
     "      n_int: 1\n", "unknown key 'n_int' in experiments.a.tracker", 6),
    ("experiments:\n  a: {dataset: traf}\ntables:\n  1: {experiments: [b]}\n",
     "no experiment 'b'", 4),
    ("experiments:\n  a: {dataset: traf, repeats: 0}\n", "repeats: must be at least 1", 2),
])
def test_config_errors_name_the_file_key_and_line(tmp_path: Path, text: str, message: str,
                                                  line: int) -> None:
    config = tmp_path / "bad.yaml"
    config.write_text(text)
    with pytest.raises(DataError) as exc:
        load_config(config)
    assert message in str(exc.value)
    assert str(exc.value).startswith(f"{config}:{line}: ")


def test_shipped_config_is_valid() -> None:
    config = load_config(Path(__file__).resolve().parents[1] / "configs/default.yaml")
    assert config.fps("traf") == 30.0 and config.data_root.endswith("data")


def test_export_traf_then_score_from_mot_layout(shared_data: Path, tmp_path: Path,
                                                capsys) -> None:
    assert main(["datasets", "export-traf", "--data-root", str(shared_data),
                 "--out", str(tmp_path)]) == 0
    assert "wrote 6 sequences" in capsys.readouterr().out
    gt_root = tmp_path / "TRAF/train"
    tracker = tmp_path / "perfect"
    tracker.mkdir()
    (tracker / "TRAF53_2.txt").write_text((gt_root / "TRAF53_2/gt/gt.txt").read_text())
    out = tmp_path / "s.json"
    assert main(["score", "--benchmark", "TRAF", "--gt-root", str(gt_root), "--tracker-dir",
                 str(tracker), "--sequences", "TRAF53_2", "--json", str(out), "--quiet"]) == 0
    combined = json.loads(out.read_text())["combined"]
    assert combined["MOTA"] == 100.0 and combined["HOTA"] == pytest.approx(100.0)
    assert combined["GT_Dets"] == 21746
