"""`harness run` and `harness bench --motion`: the interfaces other tools rely on."""

from __future__ import annotations

import json
from pathlib import Path

from roadtrack.datasets.motfiles import read_results
from roadtrack.harness.cli import main


def test_run_writes_outputs_scores_and_fps(shared_data: Path, tmp_path: Path, capsys) -> None:
    out_json = tmp_path / "run.json"
    rc = main(["run", "--motion", "constvel", "--dataset", "mot15", "--data-root",
               str(shared_data), "--sequences", "TUD-Campus,KITTI-17", "--detections",
               "public:det_frcnn.txt", "--min-score", "0.5", "--out", str(tmp_path / "runs"),
               "--json", str(out_json), "--executor", "serial"])
    assert rc == 0
    table = capsys.readouterr().out
    assert "FPS" in table and "TUD-Campus" in table
    data = json.loads(out_json.read_text())
    assert set(data) >= {"sequences", "combined", "fps"}
    assert set(data["fps"]) == {"TUD-Campus", "KITTI-17", "combined"}
    assert all(v > 0 for v in data["fps"].values())
    campus = data["sequences"]["TUD-Campus"]
    assert 0 < campus["MOTA"] <= 100 and campus["GT_Dets"] == 359
    run = Path(data["run"])
    assert run.parent == tmp_path / "runs"
    written = run / "outputs/mot15/constvel/MOT15-train/roadtrack/data/TUD-Campus.txt"
    assert len(read_results(written, length=71)) == campus["GT_Dets"] - campus["FN"] + campus["FP"]


def test_run_traf_with_simulated_detections_is_deterministic(shared_data: Path,
                                                              tmp_path: Path) -> None:
    results = []
    for k in range(2):
        out = tmp_path / f"r{k}.json"
        assert main(["run", "--motion", "constvel", "--dataset", "traf", "--data-root",
                     str(shared_data), "--sequences", "TRAF53_5", "--out", str(tmp_path / f"o{k}"),
                     "--json", str(out), "--executor", "serial"]) == 0
        data = json.loads(out.read_text())
        data.pop("fps")
        data.pop("run")
        for row in [*data["sequences"].values(), data["combined"]]:
            row.pop("FPS")
        results.append(data)
    assert results[0] == results[1]  # same seed, same numbers, bit for bit
    assert 50 < results[0]["combined"]["MOTA"] < 100


def test_bench_motion_json_schema(shared_data: Path, tmp_path: Path) -> None:
    out = tmp_path / "bench.json"
    assert main(["bench", "--motion", "constvel", "--dataset", "mot15", "--data-root",
                 str(shared_data), "--sequences", "TUD-Campus", "--detections",
                 "public:det_frcnn.txt", "--repeats", "2", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    (result,) = data["results"]
    assert {"motion", "dataset", "frames", "agents_per_frame", "fps", "latency_ms",
            "stages_ms"} <= set(result)
    assert result["frames"] == 71 and set(result["latency_ms"]) == {"median", "p95"}
    assert set(result["stages_ms"]) == {"predict", "cost", "assignment", "update"}
    assert result["fps_ratio_to_constvel"] == 1.0 and "git_sha" in data["fingerprint"]


def test_run_bad_inputs_exit_2(shared_data: Path, capsys) -> None:
    base = ["run", "--dataset", "mot15", "--data-root", str(shared_data), "--sequences",
            "TUD-Campus"]
    assert main([*base, "--motion", "warp"]) == 2
    assert "unknown motion model 'warp'" in capsys.readouterr().err
    assert main([*base, "--motion", "constvel", "--detections", "magic"]) == 2
    assert "unknown detection source 'magic'" in capsys.readouterr().err
    assert main([*base, "--motion", "constvel", "--tracker-param", "n_int=3"]) == 2
    assert "n_int" in capsys.readouterr().err
