"""TrackEval 1.3.0 as a reference scorer, for exactness tests and the scorer benchmark.

TrackEval is a test-only extra (installed --no-deps: it hard-requires opencv-python, which
clashes with our headless build). Nothing in the harness proper depends on it.
"""

from __future__ import annotations

import contextlib
import io
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from roadtrack.datasets.rules import EvalRules
from roadtrack.harness.scoring.score import SequenceInput

TRACKER = "tracker"


def _te_benchmark(rules: EvalRules) -> str:
    """TrackEval knows MOTChallenge names only: MOT15 means "no preprocessing"."""
    if not rules.uses_classes:
        return "MOT15"
    return "MOT20" if 6 in rules.distractor_classes else "MOT17"


def summarize_trackeval(res: dict) -> dict[str, float | int]:
    """TrackEval's result dict of one sequence (or COMBINED_SEQ) in `harness score`'s terms."""
    c, i, h, n = res["CLEAR"], res["Identity"], res["HOTA"], res["Count"]
    return {
        "HOTA": 100 * float(np.mean(h["HOTA"])), "DetA": 100 * float(np.mean(h["DetA"])),
        "AssA": 100 * float(np.mean(h["AssA"])), "LocA": 100 * float(np.mean(h["LocA"])),
        "MOTA": 100 * float(c["MOTA"]), "MOTP": 100 * float(c["MOTP"]),
        "IDF1": 100 * float(i["IDF1"]), "IDP": 100 * float(i["IDP"]), "IDR": 100 * float(i["IDR"]),
        "MT": int(c["MT"]), "PT": int(c["PT"]), "ML": int(c["ML"]), "FP": int(c["CLR_FP"]),
        "FN": int(c["CLR_FN"]), "IDSW": int(c["IDSW"]), "Frag": int(c["Frag"]),
        "GT_Dets": int(n["GT_Dets"]), "GT_IDs": int(n["GT_IDs"]),
    }


def _quiet_evaluator() -> Any:
    """TrackEval's Evaluator, single process, printing and writing nothing."""
    import trackeval  # noqa: PLC0415 - optional test extra

    return trackeval.Evaluator({
        "USE_PARALLEL": False, "PRINT_RESULTS": False, "PRINT_CONFIG": False,
        "TIME_PROGRESS": False, "OUTPUT_SUMMARY": False, "OUTPUT_DETAILED": False,
        "PLOT_CURVES": False, "OUTPUT_EMPTY_CLASSES": False,
    })


def _evaluate(evaluator: Any, dataset: Any, dataset_name: str, tracker: str) -> dict:
    """HOTA, CLEAR, Identity (and Count) of one tracker, quietly; TrackEval's failure raised."""
    import trackeval  # noqa: PLC0415 - optional test extra

    quiet = {"PRINT_CONFIG": False}
    metrics = [trackeval.metrics.HOTA(), trackeval.metrics.CLEAR(quiet),
               trackeval.metrics.Identity(quiet)]
    with contextlib.redirect_stdout(io.StringIO()):
        results, messages = evaluator.evaluate([dataset], metrics)
    if messages[dataset_name][tracker] != "Success":
        raise RuntimeError(f"TrackEval failed: {messages[dataset_name][tracker]}")
    return results[dataset_name][tracker]


def trackeval_folder(
    rules: EvalRules, gt_root: Path, tracker_dir: Path, lengths: dict[str, int]
) -> dict[str, dict]:
    """Run TrackEval (single process) on `<gt_root>/<SEQ>/gt/gt.txt` and `<tracker_dir>/<SEQ>.txt`.

    Returns TrackEval's raw per-sequence results, keys = sequences and "COMBINED_SEQ".
    """
    import trackeval  # noqa: PLC0415 - optional test extra

    quiet = {"PRINT_CONFIG": False}
    evaluator = _quiet_evaluator()
    tracker_dir = Path(tracker_dir)
    with tempfile.TemporaryDirectory() as out:
        dataset = trackeval.datasets.MotChallenge2DBox({
            "GT_FOLDER": str(gt_root), "TRACKERS_FOLDER": str(tracker_dir.parent),
            "TRACKERS_TO_EVAL": [tracker_dir.name], "TRACKER_SUB_FOLDER": "",
            "OUTPUT_FOLDER": out, "BENCHMARK": _te_benchmark(rules), "SKIP_SPLIT_FOL": True,
            "SEQ_INFO": dict(lengths), **quiet,
        })
        per_tracker = _evaluate(evaluator, dataset, "MotChallenge2DBox", tracker_dir.name)
    return {seq: value["pedestrian"] for seq, value in per_tracker.items()}


KITTI_SPLIT = "training"
CLASS_AVERAGES = ("cls_comb_cls_av", "cls_comb_det_av")


def trackeval_kitti_folder(
    gt_root: Path, tracker_dir: Path, classes: list[str] | tuple[str, ...],
    lengths: dict[str, int],
) -> dict:
    """Run TrackEval's Kitti2DBox (single process) on `<gt_root>/label_02/<SEQ>.txt` and
    `<tracker_dir>/<SEQ>.txt` (tracker_dir: e.g. `<tracker>/data`), for `classes` in order.

    The seqmap (`evaluate_tracking.seqmap.training`, rows `SEQ empty 000000 LENGTH`) is
    written from `lengths` into a temporary GT folder beside a link to `label_02`, so
    `gt_root` is read only. `should_classes_combine` is set on the dataset, so TrackEval's
    own eval.py computes both class averages. Returns TrackEval's raw results:
    `{"classes": {CLASS: {SEQ: res, "COMBINED_SEQ": res}}, "class_averages": {name: res}}`.
    """
    import trackeval  # noqa: PLC0415 - optional test extra

    gt_root, tracker_dir = Path(gt_root).resolve(), Path(tracker_dir).resolve()
    evaluator = _quiet_evaluator()
    with tempfile.TemporaryDirectory() as tmp:
        gt_folder = Path(tmp) / "gt"
        gt_folder.mkdir()
        (gt_folder / "label_02").symlink_to(gt_root / "label_02", target_is_directory=True)
        (gt_folder / f"evaluate_tracking.seqmap.{KITTI_SPLIT}").write_text("".join(
            f"{seq} empty 000000 {length:06d}\n" for seq, length in lengths.items()))
        dataset = trackeval.datasets.Kitti2DBox({
            "GT_FOLDER": str(gt_folder), "TRACKERS_FOLDER": str(tracker_dir.parent),
            "TRACKERS_TO_EVAL": [tracker_dir.name], "TRACKER_SUB_FOLDER": "",
            "OUTPUT_FOLDER": str(Path(tmp) / "out"), "SPLIT_TO_EVAL": KITTI_SPLIT,
            "CLASSES_TO_EVAL": list(classes), "PRINT_CONFIG": False,
        })
        dataset.should_classes_combine = True  # eval.py then adds cls_comb_cls_av, _det_av
        res = _evaluate(evaluator, dataset, "Kitti2DBox", tracker_dir.name)
    return {
        "classes": {c: {seq: value[c] for seq, value in res.items()} for c in classes},
        "class_averages": {key: res["COMBINED_SEQ"][key] for key in CLASS_AVERAGES},
    }


def summarize_trackeval_kitti(result: dict) -> dict:
    """`trackeval_kitti_folder`'s result in `ClasswiseScores.to_json()`'s terms (TrackEval has
    no per-sequence rows over classes: no top-level "sequences")."""
    classes = {}
    for cls, per_seq in result["classes"].items():
        classes[cls] = {
            "sequences": {seq: summarize_trackeval(r) for seq, r in per_seq.items()
                          if seq != "COMBINED_SEQ"},
            "combined": summarize_trackeval(per_seq["COMBINED_SEQ"]),
        }
    averages = {k: summarize_trackeval(v) for k, v in result["class_averages"].items()}
    return {"combined": averages["cls_comb_det_av"], "classes": classes,
            "class_averages": averages}


def _write_boxes(path: Path, rows: np.ndarray) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savetxt(path, rows, fmt="%.17g", delimiter=",")


def trackeval_inputs(inputs: list[SequenceInput], rules: EvalRules) -> dict[str, dict]:
    """TrackEval on in-memory boxes: written losslessly to a temporary MOTChallenge layout."""
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        for seq in inputs:
            g, t = seq.gt, seq.tracker
            _write_boxes(root / "gt" / seq.name / "gt" / "gt.txt", np.column_stack(
                [g.frame, g.id, g.xywh, g.conf, g.cls, g.vis]))
            _write_boxes(root / TRACKER / f"{seq.name}.txt", np.column_stack(
                [t.frame, t.id, t.xywh, t.conf, -np.ones((len(t), 3))]))
        lengths = {seq.name: seq.length for seq in inputs}
        return trackeval_folder(rules, root / "gt", root / TRACKER, lengths)
