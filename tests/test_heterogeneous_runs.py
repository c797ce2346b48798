"""The how-to's promise, end to end on generated UA-DETRAC and KITTI files: the four motion
models' table per class, without writing code, and `harness render` showing the classes."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest

from roadtrack.harness.cli import main
from tests.traffic_files import write_detrac, write_kitti

MODELS = ["Const. Vel", "SF", "RVO", "RoadTrack (SimCAI)"]
REGION = (0.0, 0.0, 400.0, 200.0)  # an ignored region (DETRAC) / DontCare (KITTI), top left


@pytest.fixture(scope="module")
def root(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("data")
    write_detrac(root / "DETRAC" / "train", "MVI_1", REGION, frames=40, images=40)
    write_kitti(root / "KITTI" / "training", "0000", REGION, frames=40, images=40)
    return root


def _compare(root: Path, out: Path, dataset: str, capsys) -> tuple[Path, str]:
    assert main(["compare", "--dataset", dataset, "--data-root", str(root), "--out", str(out),
                 "--no-progress", "--json", str(out / "run.json")]) == 0
    (folder,) = out.glob(f"{dataset}-*")
    return folder, capsys.readouterr().out


@pytest.mark.parametrize("dataset, classes", [
    ("detrac", ["car", "van", "bus", "others"]), ("kitti", ["car", "pedestrian"])])
def test_four_models_per_class_and_render(root: Path, tmp_path: Path, capsys, dataset: str,
                                          classes: list[str]) -> None:
    folder, printed = _compare(root, tmp_path, dataset, capsys)
    table = pd.read_csv(folder / "tables" / f"classes-{dataset}.csv")
    blocks = [*classes, "class average", "detection average"]
    assert list(table["block"].drop_duplicates()) == blocks
    for block in blocks:
        assert list(table.loc[table["block"] == block, "tracker"]) == MODELS
    assert f"Per class: motion models on {dataset.upper()}" in printed
    variant = json.loads((tmp_path / "run.json").read_text())["experiments"][dataset][
        "variants"]["simcai"]
    assert list(variant["classes"]) == classes
    assert set(variant["class_averages"]) == {"cls_comb_cls_av", "cls_comb_det_av"}
    assert "TRAF" not in (folder / "tables" / f"classes-{dataset}.md").read_text()
    # the main rows are the detection-averaged class-wise ones (ignored regions applied)
    metrics = pd.read_csv(folder / "metrics.csv")
    by_class = pd.read_csv(folder / "metrics_by_class.csv")
    main_row = metrics[(metrics.variant == "simcai") & (metrics.sequence == "COMBINED")]
    det_av = by_class[(by_class.variant == "simcai") & (by_class["class"] == "cls_comb_det_av")]
    assert main_row.MOTA.iloc[0] == det_av.MOTA.iloc[0]
    # render draws each track's class on the tag and shades the ignored region
    seq = "MVI_1" if dataset == "detrac" else "0000"
    assert main(["render", str(folder), "--sequences", seq]) == 0
    frames = sorted((folder / "render" / dataset / "simcai" / seq).glob("*.png"))
    assert len(frames) == 40
    image = cv2.imread(str(frames[10]))
    assert image[50, 50].tolist() != [90, 90, 90] and image[600, 1200].tolist() == [90, 90, 90]


def test_kitti_outputs_are_kitti_results_that_trackeval_scores_alike(root: Path,
                                                                     tmp_path: Path,
                                                                     capsys) -> None:
    """A KITTI run writes KITTI's own result format, and TrackEval's Kitti2DBox scores those
    files exactly as the run's metrics_by_class.csv says."""
    reference = pytest.importorskip("roadtrack.harness.scoring.reference")
    pytest.importorskip("trackeval")
    folder, _ = _compare(root, tmp_path, "kitti", capsys)
    (outputs,) = folder.glob("outputs/kitti/simcai/*/roadtrack/data")
    first = (outputs / "0000.txt").read_text().splitlines()[0].split()
    assert len(first) == 18 and first[2] in {"Car", "Van", "Truck", "Pedestrian", "Cyclist"}
    theirs = reference.summarize_trackeval_kitti(reference.trackeval_kitti_folder(
        root / "KITTI" / "training", outputs, ("car", "pedestrian"), {"0000": 40}))
    by_class = pd.read_csv(folder / "metrics_by_class.csv")
    for cls in ("car", "pedestrian"):
        ours = by_class[(by_class.variant == "simcai") & (by_class["class"] == cls)
                        & (by_class.sequence == "COMBINED")].iloc[0]
        for key in ("MOTA", "IDF1", "HOTA", "FP", "FN", "IDSW"):
            assert ours[key] == pytest.approx(theirs["classes"][cls]["combined"][key],
                                              abs=1e-9), (cls, key)
    # and `harness score` on the run's own files says the same
    out = tmp_path / "score.json"
    assert main(["score", "--benchmark", "KITTI", "--gt-root", str(root / "KITTI/training"),
                 "--tracker-dir", str(outputs), "--json", str(out), "--quiet"]) == 0
    scored = json.loads(out.read_text())["classes"]
    for cls in ("car", "pedestrian"):
        expected = theirs["classes"][cls]["combined"]
        assert {k: scored[cls]["combined"][k] for k in expected} == expected, cls


def test_detrac_agent_types_come_from_vehicle_types(root: Path) -> None:
    """No fallback to the box-shape rule where a DETRAC vehicle type exists."""
    from roadtrack.datasets.registry import get_dataset
    from roadtrack.trackers.agents import AgentType, agent_types, agent_types_from_boxes

    seq = get_dataset("detrac").load(root, "MVI_1", "train")
    types = agent_types(seq.gt.cls, seq.gt.xywh, mapping=seq.classes.agent_of())
    want = {1: AgentType.CAR, 2: AgentType.CAR, 3: AgentType.BUS_TRUCK, 4: AgentType.UNKNOWN}
    assert np.array_equal(types, [int(want[int(c)]) for c in seq.gt.cls])
    # the shape rule would have typed many of these otherwise
    assert (agent_types_from_boxes(seq.gt.xywh) != types).sum() > 0.1 * len(types)
