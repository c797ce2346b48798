"""Config -> run folder: grids, executors (serial, process, Dask), resuming, tables, regress."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest

from roadtrack.datasets.motfiles import read_results
from roadtrack.harness.cli import main
from roadtrack.harness.runs.collect import KEY_COLUMNS
from roadtrack.harness.runs.config import load_config
from roadtrack.harness.runs.experiments import variants
from roadtrack.harness.scoring.score import COLUMNS

CONFIG = """
data_root: {root}
cache_dir: {cache}
tracker: {{max_age: 60}}
motion: {{simcai: {{tau: 8}}}}
datasets:
  mot15: {{detections: "public:det_frcnn.txt", min_score: 0.5, tracker: {{n_init: 2}}}}
experiments:
  small:
    dataset: mot15
    label: MOT15 small
    sequences: [TUD-Campus, KITTI-17]
    motion: [constvel, simcai]
    params: {{simcai: {{phi: [30, 60]}}}}
  test:
    dataset: mot15
    split: test
    sequences: [KITTI-17, KITTI-16]
    missing: skip
    motion: constvel
tables:
  4: {{experiments: [small]}}
"""


@pytest.fixture
def data_root(shared_data: Path, tmp_path: Path) -> Path:
    """The real MOT15 train, plus a test split: KITTI-17 without its gt (server only)."""
    root = tmp_path / "data"
    (root / "MOT15").mkdir(parents=True)
    (root / "MOT15" / "train").symlink_to(shared_data / "MOT15" / "train")
    test = root / "MOT15" / "test" / "KITTI-17"
    shutil.copytree(shared_data / "MOT15" / "train" / "KITTI-17", test,
                    ignore=shutil.ignore_patterns("gt"))
    return root


@pytest.fixture
def config(data_root: Path, tmp_path: Path) -> Path:
    path = tmp_path / "small.yaml"
    path.write_text(CONFIG.format(root=data_root, cache=tmp_path / "cache"))
    return path


def _run(config: Path, out: Path, *extra: str) -> Path:
    assert main(["run", "--config", str(config), "--out", str(out), "--no-progress",
                 *extra]) == 0
    (folder,) = [p for p in out.iterdir() if p.is_dir()]
    return folder


def _accuracy(folder: Path) -> pd.DataFrame:
    return pd.read_csv(folder / "metrics.csv").drop(columns=["FPS", "FPS_floor"])


def test_grid_expands_into_named_variants_with_precedence(config: Path) -> None:
    cfg = load_config(config)
    names = [v.name for v in variants(cfg, cfg.experiments["small"])]
    assert names == ["constvel", "simcai phi=30", "simcai phi=60"]
    phi30 = variants(cfg, cfg.experiments["small"])[1]
    assert phi30.motion_params == {"tau": 8, "phi": 30} and phi30.grid == {"phi": 30}
    # built-in < config tracker < datasets.mot15.tracker
    assert phi30.tracker_params["max_age"] == 60 and phi30.tracker_params["n_init"] == 2


def test_run_folder_contents_and_scores_match_harness_score(config: Path, tmp_path: Path,
                                                            data_root: Path, capsys) -> None:
    folder = _run(config, tmp_path / "runs", "--executor", "serial")
    for name in ("config.yaml", "fingerprint.json", "metrics.csv", "timings.csv", "README.md",
                 "tables/table4.md", "tables/table4.csv", "tables/table4.tex",
                 "plots/fps_vs_agents.png", "plots/metrics_small.png"):
        assert (folder / name).is_file(), name
    assert "git_sha" in json.loads((folder / "fingerprint.json").read_text())
    metrics = pd.read_csv(folder / "metrics.csv")
    assert len(metrics) == 3 * 3  # 3 variants x (2 sequences + COMBINED)
    keys = len(KEY_COLUMNS)
    assert list(metrics.columns[keys:keys + len(COLUMNS)]) == list(COLUMNS)
    # the metrics are what the standalone scorer gives on the written outputs
    data = folder / "outputs/small/simcai_phi=30/MOT15-train/roadtrack/data"
    out_json = tmp_path / "score.json"
    assert main(["score", "--benchmark", "MOT15", "--gt-root", str(data_root / "MOT15/train"),
                 "--tracker-dir", str(data), "--json", str(out_json), "--quiet",
                 "--sequences", "TUD-Campus,KITTI-17"]) == 0
    scored = json.loads(out_json.read_text())
    row = metrics[(metrics.variant == "simcai phi=30") & (metrics.sequence == "COMBINED")].iloc[0]
    for column in ("MOTA", "IDF1", "HOTA", "MOTA_noFP", "FP", "FN", "IDSW"):
        assert row[column] == pytest.approx(scored["combined"][column], abs=1e-9), column
    # FPS is tracker-only: frames over the summed tracker time of the units
    timings = pd.read_csv(folder / "timings.csv")
    own = timings[timings.variant == "simcai phi=30"]
    assert row["FPS"] == pytest.approx(own.frames.sum() / own.tracker_s.sum(), rel=1e-6)
    # the test split: tracked, zipped for the server, never scored; the missing one noted
    assert not (metrics.experiment == "test").any()
    zips = list((folder / "outputs/test/constvel/MOT15-test/roadtrack").glob("*.zip"))
    assert len(zips) == 1
    out = capsys.readouterr().out
    assert "KITTI-16 not under the data root" in out and "submission" in out


@pytest.mark.slow
def test_executors_give_identical_results(config: Path, tmp_path: Path) -> None:
    serial = _run(config, tmp_path / "serial", "--executor", "serial")
    process = _run(config, tmp_path / "process", "--executor", "process", "--workers", "2")
    pd.testing.assert_frame_equal(_accuracy(serial), _accuracy(process))
    for path in sorted((serial / "outputs").rglob("*.txt")):
        assert path.read_bytes() == (process / path.relative_to(serial)).read_bytes()


@pytest.mark.slow
def test_dask_local_cluster_gives_identical_results(config: Path, tmp_path: Path) -> None:
    pytest.importorskip("dask.distributed")
    serial = _run(config, tmp_path / "serial", "--executor", "serial")
    dask = _run(config, tmp_path / "dask", "--executor", "dask", "--workers", "2")
    pd.testing.assert_frame_equal(_accuracy(serial), _accuracy(dask))
    outputs = sorted((serial / "outputs").rglob("*.txt"))
    assert outputs
    for path in outputs:
        assert path.read_bytes() == (dask / path.relative_to(serial)).read_bytes()


@pytest.mark.slow
def test_resume_runs_only_what_is_missing(config: Path, tmp_path: Path, capsys) -> None:
    folder = _run(config, tmp_path / "runs", "--executor", "serial")
    first = _accuracy(folder)
    capsys.readouterr()
    assert _run(config, tmp_path / "runs", "--executor", "serial") == folder
    assert "(0 of 7 units run now)" in capsys.readouterr().out
    # an interrupted unit: its record never written, its output half there
    record = folder / "units" / "small__simcai_phi=60__KITTI-17.json"
    record.unlink()
    output = folder / "outputs/small/simcai_phi=60/MOT15-train/roadtrack/data/KITTI-17.txt"
    output.write_text(output.read_text()[:100])
    _run(config, tmp_path / "runs", "--executor", "serial")
    assert "(1 of 7 units run now)" in capsys.readouterr().out
    pd.testing.assert_frame_equal(first, _accuracy(folder))
    # an output changed behind the record's back is redone, not trusted
    output.write_text("1,1,0,0,10,10,1,-1,-1,-1\n")
    _run(config, tmp_path / "runs", "--executor", "serial")
    assert "(1 of 7 units run now)" in capsys.readouterr().out
    assert len(read_results(output, length=145)) > 1


def test_a_changed_config_gets_its_own_folder(config: Path, tmp_path: Path) -> None:
    first = _run(config, tmp_path / "a", "--executor", "serial", "--experiments", "test")
    config.write_text(config.read_text().replace("tau: 8", "tau: 9"))
    second = _run(config, tmp_path / "b", "--executor", "serial", "--experiments", "test")
    assert first.name != second.name


def test_table_command_writes_results_tables(config: Path, tmp_path: Path, capsys) -> None:
    tables = tmp_path / "tables"
    assert main(["table", "4", "--config", str(config), "--out", str(tmp_path / "runs"),
                 "--tables-dir", str(tables), "--executor", "serial", "--no-progress"]) == 0
    printed = capsys.readouterr().out
    # Table IV's shape on MOT15, not the paper's TRAF: ours only, and the caption says why
    assert "Table IV: Motion-model ablation on MOT15" in printed
    assert "nothing is compared" in printed and "TRAF" in printed
    csv = pd.read_csv(tables / "table4.csv")
    assert set(csv["source"]) == {"ours"}
    assert (tables / "table4.md").read_text().strip() in printed
    assert "\\caption" in (tables / "table4.tex").read_text()
    assert main(["table", "1", "--config", str(config)]) == 2  # the config has no table 1


def test_regress_passes_on_itself_and_fails_on_a_changed_metric(config: Path,
                                                                tmp_path: Path, capsys) -> None:
    baseline = tmp_path / "base.json"
    common = ["--config", str(config), "--out", str(tmp_path / "runs"), "--no-progress"]
    assert main(["regress", "--baseline", str(baseline), "--update", *common]) == 0
    data = json.loads(baseline.read_text())
    assert "small/simcai phi=30/COMBINED" in data["accuracy"]
    assert data["speed"]["small/constvel"] == 1.0
    assert main(["regress", "--baseline", str(baseline), *common]) == 0
    assert "all metrics within bounds" in capsys.readouterr().out
    data["accuracy"]["small/constvel/TUD-Campus"]["MOTA"] += 2e-6
    data["speed"]["small/simcai phi=60"] *= 10  # ten times faster than it is: too slow now
    baseline.write_text(json.dumps(data))
    assert main(["regress", "--baseline", str(baseline), *common]) == 1
    report = capsys.readouterr().out
    assert "small/constvel/TUD-Campus MOTA" in report
    assert "small/simcai phi=60 FPS/constvel" in report
    assert "small/simcai phi=30 FPS" not in report


def test_render_draws_frames_of_a_run(shared_data: Path, tmp_path: Path) -> None:
    out_json = tmp_path / "r.json"
    assert main(["run", "--motion", "constvel", "--dataset", "mot17", "--data-root",
                 str(shared_data), "--sequences", "MOT17-09-FRCNN", "--out", str(tmp_path / "runs"),
                 "--executor", "serial", "--no-progress", "--json", str(out_json)]) == 0
    run = json.loads(out_json.read_text())["run"]
    frames = tmp_path / "frames"
    assert main(["render", run, "--sequences", "MOT17-09-FRCNN", "--out", str(frames)]) == 0
    images = sorted((shared_data / "MOT17/train/MOT17-09-FRCNN/img1").glob("*.jpg"))
    drawn = sorted(p.name for p in (frames / "MOT17-09-FRCNN").glob("*.png"))
    assert drawn == [f"{p.stem}.png" for p in images]
    # --sequences as everywhere else: a bad name anywhere in the list, nothing drawn
    assert main(["render", run, "--sequences", "MOT17-09-FRCNN,nope", "--out",
                 str(tmp_path / "none")]) == 2
    assert not (tmp_path / "none").exists()


def test_a_train_sequence_without_gt_is_noted_not_run(shared_data: Path, tmp_path: Path,
                                                      capsys) -> None:
    config = tmp_path / "c.yaml"
    config.write_text(f"data_root: {shared_data}\nexperiments:\n  m:\n    dataset: mot15\n"
                      "    detections: public:det_frcnn.txt\n"
                      "    sequences: [TUD-Campus, ADL-Rundle-6]\n    motion: constvel\n")
    folder = _run(config, tmp_path / "runs", "--executor", "serial")
    assert set(pd.read_csv(folder / "metrics.csv")["sequence"]) == {"TUD-Campus", "COMBINED"}
    assert "ADL-Rundle-6: no gt in a train split, nothing to score" in capsys.readouterr().out


def test_a_list_anywhere_in_the_precedence_chain_is_a_grid(shared_data: Path, tmp_path: Path,
                                                           capsys) -> None:
    path = tmp_path / "g.yaml"
    path.write_text("motion: {simcai: {phi: [30, 60]}}\n"
                    "datasets: {mot15: {tracker: {max_age: [30, 60]}}}\n"
                    "experiments:\n  e: {dataset: mot15, motion: [constvel, simcai]}\n"
                    "  f: {dataset: mot15, motion: simcai, params: {simcai: {phi: 45}}}\n")
    cfg = load_config(path)
    names = [v.name for v in variants(cfg, cfg.experiments["e"])]
    assert names == ["constvel max_age=30", "constvel max_age=60",
                     "simcai phi=30 max_age=30", "simcai phi=30 max_age=60",
                     "simcai phi=60 max_age=30", "simcai phi=60 max_age=60"]
    # an experiment's own value overrides the config's grid: no grid left for phi
    assert [v.name for v in variants(cfg, cfg.experiments["f"])] == [
        "simcai max_age=30", "simcai max_age=60"]
    # every tracking command plans the same way: compare's short form takes the config's grid
    assert main(["compare", "--dataset", "mot15", "--config", str(path), "--motion",
                 "constvel,simcai", "--data-root", str(shared_data), "--sequences", "TUD-Campus",
                 "--detections", "public:det_frcnn.txt", "--executor", "serial",
                 "--no-progress", "--out", str(tmp_path / "runs")]) == 0
    out = capsys.readouterr().out
    assert all(name in out for name in names) and "6 of 6 units run now" in out
