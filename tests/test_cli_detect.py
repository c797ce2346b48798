"""`harness detect`, `harness cache ls|clear` and `run --detections NAME[:preset]`."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from roadtrack.harness.cli import main


def test_detect_computes_then_reuses(shared_data: Path, tmp_path: Path, capsys) -> None:
    args = ["detect", "--dataset", "traf", "--detections", "gt-noise:maskrcnn-like",
            "--sequences", "TRAF53_5", "--data-root", str(shared_data),
            "--cache-dir", str(tmp_path / "cache")]
    assert main(args) == 0
    first = capsys.readouterr().out
    assert "gt-noise maskrcnn-like seed 0" in first and "computed in" in first
    assert main(args) == 0
    assert "reused cache entry" in capsys.readouterr().out
    listing = tmp_path / "ls.json"
    assert main(["cache", "ls", "--json", str(listing), "--cache-dir",
                 str(tmp_path / "cache")]) == 0
    assert "1 entries in" in capsys.readouterr().out
    (entry,) = json.loads(listing.read_text())
    assert entry["kind"] == "detections" and entry["key"]["sequence"] == "TRAF53_5"
    assert entry["key"]["source"]["detector"] == "gt-noise"
    assert main(["cache", "clear", "--cache-dir", str(tmp_path / "cache")]) == 0
    assert "removed 1 entries" in capsys.readouterr().out


@pytest.mark.slow
def test_run_with_a_preset_and_an_embedder(shared_data: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "run.json"
    assert main(["run", "--motion", "constvel", "--dataset", "traf", "--data-root",
                 str(shared_data), "--sequences", "TRAF53_5", "--detections", "gt-noise:clean",
                 "--cache-dir", str(tmp_path / "c"), "--out", str(tmp_path / "o"),
                 "--json", str(out)]) == 0
    assert "detections: gt-noise clean seed 0" in capsys.readouterr().out
    data = json.loads(out.read_text())["experiments"]["traf"]["variants"]["constvel"]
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
    variants = json.loads(out.read_text())["experiments"]["mot17"]["variants"]
    assert variants["constvel"]["combined"]["MOTA"] > 40
    listing = tmp_path / "ls.json"
    assert main(["cache", "ls", "--json", str(listing), "--cache-dir", str(tmp_path / "c")]) == 0
    kinds = sorted(e["kind"] for e in json.loads(listing.read_text()))
    assert kinds.count("features") == 1


def test_detect_bad_source_exit_2(shared_data: Path, capsys) -> None:
    assert main(["detect", "--dataset", "traf", "--detections", "yolo", "--data-root",
                 str(shared_data)]) == 2
    assert "unknown detection source 'yolo'" in capsys.readouterr().err


def test_one_flag_name_for_the_detection_source(capsys) -> None:
    """`--detections` in every command that takes a source; the old `--detector` is gone."""
    import pytest

    for command in (["detect", "--dataset", "traf", "--detections", "public"],
                    ["bench", "--dataset", "traf"]):
        with pytest.raises(SystemExit):
            main([*command, "--detector", "hog"])
        assert "unrecognized arguments: --detector" in capsys.readouterr().err
