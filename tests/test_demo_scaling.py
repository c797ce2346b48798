"""The embedded default (`harness demo`) and `harness bench --scaling`: no data root needed."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from roadtrack.harness.bench.scaling import fit_exponent
from roadtrack.harness.cli import main


def test_fit_exponent_recovers_a_power_law() -> None:
    agents = [10, 30, 100, 300, 1000, 3000]
    ms = [0.05 + 2e-4 * a**1.5 for a in agents]  # a fixed overhead, then a^1.5
    assert fit_exponent(agents, ms, fit_from=300) == pytest.approx(1.5, abs=0.02)
    assert fit_exponent(agents, ms, fit_from=1) < 1.4  # the overhead flattens a fit from 10
    assert np.isnan(fit_exponent([10], [1.0]))


@pytest.mark.slow
def test_demo_runs_without_any_data(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                    capsys) -> None:
    monkeypatch.chdir(tmp_path)  # no ./data here
    monkeypatch.delenv("ROADTRACK_DATA", raising=False)
    assert main(["demo", "--executor", "serial", "--no-progress"]) == 0
    out = capsys.readouterr().out
    for motion in ("constvel", "socialforce", "rvo", "simcai"):
        assert motion in out
    assert "FPS" in out and "gt-noise maskrcnn-like seed 0" in out
    (folder,) = (tmp_path / "results/runs").iterdir()
    assert (folder / "plots/fps_vs_agents.png").is_file()


def test_synth_preset_in_the_short_form(tmp_path: Path, capsys) -> None:
    base = ["run", "--motion", "constvel", "--dataset", "synth", "--executor", "serial",
            "--no-progress", "--out", str(tmp_path), "--data-root", str(tmp_path / "none")]
    assert main([*base, "--preset", "sparse-10"]) == 0
    assert "sparse-10" in capsys.readouterr().out
    assert main([*base, "--preset", "nope"]) == 2
    err = capsys.readouterr().err
    assert "nope not under the data root" in err and "sparse-10, urban-30" in err
    assert main(["run", "--motion", "constvel", "--dataset", "traf", "--preset", "x"]) == 2
    assert "--preset is for --dataset synth" in capsys.readouterr().err


def test_bench_scaling_json_schema(tmp_path: Path) -> None:
    out = tmp_path / "scaling.json"
    assert main(["bench", "--scaling", "--motion", "constvel,simcai", "--agents", "10,40",
                 "--frames", "20", "--repeats", "1", "--json", str(out), "--no-cache",
                 "--out", str(tmp_path / "runs"), "--no-progress"]) == 0
    data = json.loads(out.read_text())
    # planned and run as units of a run, like every other tracking command
    units = sorted(p.stem for p in (Path(data["run"]) / "units").glob("*.json"))
    assert units == ["synth__constvel__synth-top-10-f20", "synth__constvel__synth-top-40-f20",
                     "synth__simcai__synth-top-10-f20", "synth__simcai__synth-top-40-f20"]
    assert len(data["results"]) == 4 and set(data["exponent"]) == {"constvel", "simcai"}
    first = data["results"][0]
    assert {"motion", "agents", "agents_per_frame", "fps", "latency_ms", "stages_ms",
            "frames"} <= set(first)
    assert set(first["stages_ms"]) == {"predict", "cost", "assignment", "update"}
    assert sum(first["stages_ms"].values()) == pytest.approx(1e3 / first["fps"], rel=1e-6)
    assert set(data["exponent_stages"]["simcai"]) == set(first["stages_ms"])
    assert "git_sha" in data["fingerprint"] and out.with_suffix(".png").is_file()
    assert main(["bench", "--scaling", "--agents", "ten"]) == 2


def test_export_synth_then_load_the_export(tmp_path: Path, capsys) -> None:
    from roadtrack.datasets.registry import get_dataset

    assert main(["datasets", "export-synth", "--preset", "sparse-10-seed3", "--out",
                 str(tmp_path)]) == 0
    folder = tmp_path / "SYNTH/train/sparse-10-seed3"
    assert (folder / "gt/gt.txt").is_file() and (folder / "seqinfo.ini").is_file()
    generated = get_dataset("synth").load(tmp_path / "none", "sparse-10-seed3")
    exported = get_dataset("synth").load(tmp_path, "sparse-10-seed3")
    assert exported.folder == folder
    assert np.array_equal(generated.gt.xywh, exported.gt.xywh)
    assert main(["datasets", "export-synth", "--preset", "nope", "--out", str(tmp_path)]) == 2


def test_score_an_export_against_itself(tmp_path: Path) -> None:
    """gt as the tracker output scores perfectly under the SYNTH rules, hidden boxes ignored."""
    from roadtrack.datasets.registry import get_dataset

    assert main(["datasets", "export-synth", "--preset", "urban-30", "--out", str(tmp_path)]) == 0
    seq = get_dataset("synth").load(tmp_path, "urban-30")
    assert seq.benchmark == "SYNTH" and (seq.gt.conf == 0).any()
    tracker = tmp_path / "trk"
    tracker.mkdir()
    lines = (seq.folder / "gt/gt.txt").read_text().splitlines()
    (tracker / "urban-30.txt").write_text(
        "".join(",".join(line.split(",")[:6]) + ",1,-1,-1,-1\n" for line in lines
                if line.split(",")[6] != "0"))
    out = tmp_path / "s.json"
    assert main(["score", "--benchmark", "SYNTH", "--gt-root", str(tmp_path / "SYNTH/train"),
                 "--tracker-dir", str(tracker), "--json", str(out), "--quiet"]) == 0
    combined = json.loads(out.read_text())["combined"]
    assert combined["MOTA"] == 100.0 and combined["IDF1"] == 100.0
