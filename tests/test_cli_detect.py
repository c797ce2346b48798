"""`harness detect`, `harness cache ls|clear` and `run --detections NAME[:preset]`."""

from __future__ import annotations

import json
from pathlib import Path

from roadtrack.harness.cli import main


def test_detect_computes_then_reuses(shared_data: Path, tmp_path: Path, capsys) -> None:
    args = ["detect", "--dataset", "traf", "--detector", "gt-noise:maskrcnn-like",
            "--sequences", "TRAF53_5", "--data-root", str(shared_data),
            "--cache-dir", str(tmp_path / "cache")]
    assert main(args) == 0
    first = capsys.readouterr().out
    assert "gt-noise maskrcnn-like seed 0" in first and "computed in" in first
    assert main(args) == 0
    assert "reused cache entry" in capsys.readouterr().out
    assert main(["cache", "ls", "--json", "--cache-dir", str(tmp_path / "cache")]) == 0
    (entry,) = json.loads(capsys.readouterr().out)
    assert entry["kind"] == "detections" and entry["key"]["sequence"] == "TRAF53_5"
    assert entry["key"]["source"]["detector"] == "gt-noise"
    assert main(["cache", "clear", "--cache-dir", str(tmp_path / "cache")]) == 0
    assert "removed 1 entries" in capsys.readouterr().out


def test_run_with_a_preset_and_an_embedder(shared_data: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "run.json"
    assert main(["run", "--motion", "constvel", "--dataset", "traf", "--data-root",
                 str(shared_data), "--sequences", "TRAF53_5", "--detections", "gt-noise:clean",
                 "--cache-dir", str(tmp_path / "c"), "--out", str(tmp_path / "o"),
                 "--json", str(out)]) == 0
    assert "detections: gt-noise clean seed 0" in capsys.readouterr().out
    data = json.loads(out.read_text())
    assert data["combined"]["MOTA"] > 95  # clean: nearly perfect
    # the simulation's parameters are recorded with the result
    assert data["detections"]["caption"] == "gt-noise clean seed 0"
    assert data["detections"]["source"]["preset"] == "clean"
    assert data["detections"]["source"]["fp_per_frame"] == 0
    # appearance features from the real frames (MOT17 ships the first few) feed lambda1
    assert main(["run", "--motion", "constvel", "--dataset", "mot17", "--data-root",
                 str(shared_data), "--sequences", "MOT17-09-FRCNN", "--embedder", "hist",
                 "--tracker-param", "lambda_appearance=0.3", "--cache-dir", str(tmp_path / "c"),
                 "--out", str(tmp_path / "o"), "--json", str(out)]) == 0
    assert json.loads(out.read_text())["combined"]["MOTA"] > 40
    capsys.readouterr()
    assert main(["cache", "ls", "--json", "--cache-dir", str(tmp_path / "c")]) == 0
    kinds = sorted(e["kind"] for e in json.loads(capsys.readouterr().out))
    assert kinds.count("features") == 1


def test_detect_bad_source_exit_2(shared_data: Path, capsys) -> None:
    assert main(["detect", "--dataset", "traf", "--detector", "yolo", "--data-root",
                 str(shared_data)]) == 2
    assert "unknown detection source 'yolo'" in capsys.readouterr().err
