"""`harness run`, `compare` and `bench --motion`: one tracking path, one vocabulary.

Each regression test below names the bug of issue 10 it pins down; all of them failed on the
main before it.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pandas as pd
import pytest

from roadtrack.datasets.motfiles import read_results
from roadtrack.harness.cli import main


def _variants(path: Path, experiment: str) -> dict:
    return json.loads(path.read_text())["experiments"][experiment]["variants"]


def test_run_writes_outputs_scores_and_fps(shared_data: Path, tmp_path: Path, capsys) -> None:
    out_json = tmp_path / "run.json"
    rc = main(["run", "--motion", "constvel", "--dataset", "mot15", "--data-root",
               str(shared_data), "--sequences", "TUD-Campus,KITTI-17", "--detections",
               "public:det_frcnn.txt", "--min-score", "0.5", "--out", str(tmp_path / "runs"),
               "--json", str(out_json), "--executor", "serial"])
    assert rc == 0
    table = capsys.readouterr().out
    assert "FPS" in table and "TUD-Campus" in table
    payload = json.loads(out_json.read_text())
    data = payload["experiments"]["mot15"]["variants"]["constvel"]
    assert set(data) >= {"sequences", "combined", "fps", "detections"}
    assert set(data["fps"]) == {"TUD-Campus", "KITTI-17", "combined"}
    assert all(v > 0 for v in data["fps"].values())
    campus = data["sequences"]["TUD-Campus"]
    assert 0 < campus["MOTA"] <= 100 and campus["GT_Dets"] == 359
    assert isinstance(campus["IDSW"], int) and isinstance(campus["MOTA"], float)
    run = Path(payload["run"])
    assert run.parent == tmp_path / "runs"
    written = run / "outputs/mot15/constvel/MOT15-train/roadtrack/data/TUD-Campus.txt"
    assert len(read_results(written, length=71)) == campus["GT_Dets"] - campus["FN"] + campus["FP"]


@pytest.mark.slow
def test_run_traf_with_simulated_detections_is_deterministic(shared_data: Path,
                                                              tmp_path: Path) -> None:
    results = []
    for k in range(2):
        out = tmp_path / f"r{k}.json"
        assert main(["run", "--motion", "constvel", "--dataset", "traf", "--data-root",
                     str(shared_data), "--sequences", "TRAF53_5", "--out", str(tmp_path / f"o{k}"),
                     "--json", str(out), "--executor", "serial"]) == 0
        data = _variants(out, "traf")["constvel"]
        data.pop("fps")
        for row in [*data["sequences"].values(), data["combined"]]:
            row.pop("FPS")
        results.append(data)
    assert results[0] == results[1]  # same seed, same numbers, bit for bit
    assert 50 < results[0]["combined"]["MOTA"] < 100


def test_run_json_keeps_one_shape_for_experiments_and_variants(shared_data: Path,
                                                               tmp_path: Path) -> None:
    """Bug: with several experiments their COMBINED rows overwrote each other in --json."""
    config = tmp_path / "two.yaml"
    config.write_text(
        f"data_root: {shared_data}\nexperiments:\n"
        "  low: {dataset: mot15, sequences: [TUD-Campus], detections: public:det_frcnn.txt,\n"
        "        min_score: 0.2, motion: [constvel, simcai]}\n"
        "  high: {dataset: mot15, sequences: [TUD-Campus], detections: public:det_frcnn.txt,\n"
        "         min_score: 0.9, motion: [constvel, simcai]}\n")
    out = tmp_path / "run.json"
    assert main(["run", "--config", str(config), "--executor", "serial", "--no-progress",
                 "--out", str(tmp_path / "runs"), "--json", str(out)]) == 0
    experiments = json.loads(out.read_text())["experiments"]
    assert set(experiments) == {"low", "high"}
    for exp in experiments.values():
        assert set(exp["variants"]) == {"constvel", "simcai"}
    low, high = (experiments[e]["variants"]["constvel"]["combined"] for e in ("low", "high"))
    assert low["FN"] < high["FN"]  # each experiment kept its own numbers
    metrics = pd.read_csv(next((tmp_path / "runs").iterdir()) / "metrics.csv")
    row = metrics[(metrics.experiment == "high") & (metrics.variant == "simcai")
                  & (metrics.sequence == "COMBINED")].iloc[0]
    assert experiments["high"]["variants"]["simcai"]["combined"]["MOTA"] == row.MOTA


def test_compare_a_synth_preset(tmp_path: Path, capsys) -> None:
    """Bug: the preset was applied again per model, so the second model failed."""
    assert main(["compare", "--dataset", "synth", "--preset", "sparse-10", "--motion",
                 "constvel,rvo", "--executor", "serial", "--no-progress", "--out",
                 str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "constvel" in out and "rvo" in out and "2 of 2 units run now" in out


def test_compare_pins_threads(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Bug: compare was not thread-pinned (only run, bench, table, regress, demo were)."""
    from threadpoolctl import threadpool_info

    for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        monkeypatch.delenv(name, raising=False)
    assert main(["compare", "--dataset", "synth", "--preset", "sparse-10", "--motion",
                 "constvel", "--executor", "serial", "--no-progress", "--out",
                 str(tmp_path)]) == 0
    assert os.environ["OMP_NUM_THREADS"] == "1"  # processes started from here inherit it
    assert all(pool["num_threads"] == 1 for pool in threadpool_info())  # and this one holds


def test_motion_param_per_model(shared_data: Path, tmp_path: Path, capsys) -> None:
    """Bug: --motion-param went to every model, so constvel,simcai with tau=10 failed."""
    base = ["run", "--dataset", "mot15", "--data-root", str(shared_data), "--sequences",
            "TUD-Campus", "--detections", "public:det_frcnn.txt", "--motion", "constvel,simcai",
            "--executor", "serial", "--no-progress", "--out", str(tmp_path)]
    assert main([*base, "--motion-param", "tau=10"]) == 2
    assert "constvel has no parameter 'tau'; give it to one model, e.g. simcai.tau=10" in (
        capsys.readouterr().err)
    assert main([*base, "--motion-param", "simcai.tau=10"]) == 0
    capsys.readouterr()
    import yaml

    (folder,) = tmp_path.iterdir()
    variants = yaml.safe_load((folder / "config.yaml").read_text())["experiments"]["mot15"][
        "variants"]
    assert variants["simcai"]["motion_params"] == {"tau": 10}
    assert variants["constvel"]["motion_params"] == {}
    assert main([*base, "--motion-param", "rvo.tau=10"]) == 2
    assert "'rvo' is not among --motion" in capsys.readouterr().err


@pytest.mark.parametrize("flag", [["--detections", "gt-noise"], ["--sequences", "TRAF53_5"],
                                  ["--min-score", "0.3"], ["--tracker-param", "max_age=3"],
                                  ["--motion-param", "tau=3"], ["--seed", "2"],
                                  ["--repeats", "2"], ["--split", "test"], ["--fps", "25"]])
def test_run_config_refuses_short_form_flags(tmp_path: Path, capsys, flag: list[str]) -> None:
    """Bug: `run --config FILE` silently dropped 12 tracking flags."""
    config = tmp_path / "c.yaml"
    config.write_text("experiments:\n  e: {dataset: synth, sequences: [sparse-10]}\n")
    assert main(["run", "--config", str(config), *flag]) == 2
    err = capsys.readouterr().err
    assert f"{flag[0]} applies to the short form" in err and "config's experiments" in err


@pytest.mark.slow
def test_bench_motion_runs_like_run(shared_data: Path, tmp_path: Path) -> None:
    """Bugs: bench --motion ignored the config's motion parameters, the cache and the seed,
    and timed the models one after another instead of round-robin like run."""
    config = tmp_path / "c.yaml"
    config.write_text("motion: {simcai: {tau: 7}}\n")
    out = tmp_path / "bench.json"
    assert main(["bench", "--motion", "constvel,simcai", "--dataset", "traf", "--data-root",
                 str(shared_data), "--sequences", "TRAF53_5", "--config", str(config),
                 "--seed", "3", "--repeats", "2", "--cache-dir", str(tmp_path / "cache"),
                 "--out", str(tmp_path / "runs"), "--json", str(out), "--no-progress"]) == 0
    data = json.loads(out.read_text())
    constvel, simcai = data["results"]
    assert (constvel["variant"], simcai["variant"]) == ("constvel", "simcai")
    assert constvel["frames"] == 1450 and len(simcai["fps_runs"]) == 2
    assert set(simcai["stages_ms"]) == {"predict", "cost", "assignment", "update"}
    assert simcai["fps_floor_ratio_to_constvel"] == pytest.approx(
        simcai["fps_floor"] / constvel["fps_floor"])
    assert "fps_ratio_to_constvel" not in constvel  # no ratio of constvel to itself
    assert "git_sha" in data["fingerprint"]
    run = Path(data["run"])
    import yaml

    spec = yaml.safe_load((run / "config.yaml").read_text())["experiments"]["traf"]
    assert spec["variants"]["simcai"]["motion_params"] == {"tau": 7} and spec["seed"] == 3
    record = json.loads(next((run / "units").glob("*simcai*")).read_text())
    assert record["detections_caption"] == "gt-noise maskrcnn-like seed 3"
    assert any((tmp_path / "cache").rglob("*")), "detections went through the cache"
    # the same FPS method as run: frames over the units' median-pass tracker time, the
    # number run's COMBINED row holds; no scores (a benchmark times, run scores)
    timings = pd.read_csv(run / "timings.csv")
    own = timings[timings.variant == "simcai"]
    assert simcai["fps"] == pytest.approx(own.frames.sum() / own.tracker_s.sum(), rel=1e-12)
    assert not (run / "metrics.csv").exists()


def test_bench_motion_skips_train_sequences_without_gt(shared_data: Path,
                                                       tmp_path: Path) -> None:
    """Bug: skipping a train sequence without gt (MOT15's det-only copies) lived only in run."""
    out = tmp_path / "b.json"
    assert main(["bench", "--motion", "constvel", "--dataset", "mot15", "--data-root",
                 str(shared_data), "--sequences", "TUD-Campus,ADL-Rundle-6", "--detections",
                 "public:det_frcnn.txt", "--repeats", "1", "--out", str(tmp_path / "runs"),
                 "--json", str(out), "--no-progress"]) == 0
    (result,) = json.loads(out.read_text())["results"]
    assert [s["sequence"] for s in result["sequences"]] == ["TUD-Campus"]
    assert result["frames"] == 71


@pytest.mark.parametrize("argv, message", [
    (["bench", "--scorer", "--motion", "simcai"], "--motion does not apply to bench --scorer"),
    (["bench", "--scaling", "--dataset", "mot17"], "--dataset does not apply to bench --scaling"),
    (["bench", "--motion", "simcai", "--dataset", "traf", "--agents", "10"],
     "--agents does not apply to bench --motion"),
    (["bench", "--detections", "hog", "--dataset", "traf", "--tracker-param", "n_init=2"],
     "--tracker-param does not apply to bench --detections"),
    (["bench"], "say what to benchmark"),
])
def test_bench_refuses_flags_that_cannot_apply(argv: list[str], message: str, capsys) -> None:
    assert main(argv) == 2
    assert message in capsys.readouterr().err


def test_run_bad_inputs_exit_2(shared_data: Path, capsys) -> None:
    base = ["run", "--dataset", "mot15", "--data-root", str(shared_data), "--sequences",
            "TUD-Campus"]
    assert main([*base, "--motion", "warp"]) == 2
    assert "unknown motion model 'warp'" in capsys.readouterr().err
    assert main([*base, "--motion", "constvel", "--detections", "magic"]) == 2
    assert "unknown detection source 'magic'" in capsys.readouterr().err
    assert main([*base, "--motion", "constvel", "--tracker-param", "n_int=3"]) == 2
    assert "n_int" in capsys.readouterr().err
    assert main([*base]) == 2
    assert "--dataset needs --motion" in capsys.readouterr().err
