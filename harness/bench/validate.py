"""`harness detect validate`: how far simulated detections are from a real detector's.

Fit the detection-error model on some sequences (`--fit-sequences`), simulate the others
(`--test-sequences`) with it, and put side by side, per test sequence and combined:

- detection statistics (statistics.py) of the real and the simulated detections against gt;
- tracking on each: MOTA, IDF1, HOTA, IDSW of constvel and simcai, through the one run path
  (a config of two experiments, `real` and `simulated`, same sequences, same min_score and the
  same tracker thresholds, those of the real detections' score scale).

Simulated numbers are the mean over `seeds` (with their standard error). The goals of issue 12
are checked and reported, not assumed: recall, precision, mean IoU within 0.05 per sequence;
median miss run within a factor 1.5; MOTA, IDF1, HOTA within 3 points combined, 6 per sequence.
"""

from __future__ import annotations

import datetime
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

STAT_KEYS = ("recall", "precision", "mean_iou", "median_miss_run", "mean_miss_run",
             "p90_miss_run", "fp_per_frame")
TRACK_KEYS = ("MOTA", "IDF1", "HOTA", "IDSW")
GOALS = {"recall": 0.05, "precision": 0.05, "mean_iou": 0.05}
MISS_RUN_FACTOR = 1.5
TRACK_GOAL = {"combined": 3.0, "sequence": 6.0}


def provenance(dataset: str, detections: str, min_score: float | None, names: list[str],
               command: str) -> dict[str, Any]:
    return {"data": f"{dataset} train: {', '.join(names)}", "detector": detections,
            "min_score": min_score, "sequences": list(names), "command": command,
            "date": datetime.date.today().isoformat()}


def _mean(values: list[float | None]) -> tuple[float | None, float | None]:
    """seeds.mean_se over the values that exist, None (not NaN) where there is none: JSON."""
    from roadtrack.harness.report.seeds import mean_se

    kept = [v for v in values if v is not None]
    if not kept:
        return None, None
    mean, se = mean_se(kept)
    return mean, None if math.isnan(se) else se


def detection_comparison(seq, real, simulated: list, eval_classes) -> dict[str, Any]:
    """Real vs simulated detection statistics of one sequence (simulated: mean over seeds)."""
    from roadtrack.harness.detection.statistics import detection_statistics

    length = max(int(seq.info.length or 0), int(seq.gt.frame.max(initial=0)))
    r = detection_statistics(seq.gt, real, length, eval_classes=eval_classes)
    s = [detection_statistics(seq.gt, d, length, eval_classes=eval_classes) for d in simulated]
    out: dict[str, Any] = {"real": {k: r[k] for k in STAT_KEYS}, "simulated": {},
                           "simulated_se": {}}
    for k in STAT_KEYS:
        out["simulated"][k], out["simulated_se"][k] = _mean([x[k] for x in s])
    for name in ("recall_by_visibility",):
        out["real"][name] = r[name]
        out["simulated"][name] = [_mean([x[name][b] for x in s])[0] for b in range(4)]
    out["real"]["miss_run_histogram"] = r["miss_run_histogram"]
    return out


def check_detection_goals(row: dict[str, Any]) -> dict[str, bool | None]:
    real, sim = row["real"], row["simulated"]
    out: dict[str, bool | None] = {}
    for k, tol in GOALS.items():
        out[k] = None if real[k] is None or sim[k] is None else abs(real[k] - sim[k]) <= tol
    a, b = real["median_miss_run"], sim["median_miss_run"]
    out["median_miss_run"] = None if not a or not b else max(a, b) / min(a, b) <= MISS_RUN_FACTOR
    return out


def tracking_config(dataset: str, root: Path, cache: Path | None, names: list[str],
                    detections: str, preset_file: Path, min_score: float | None,
                    seeds: int, motions: tuple[str, ...]) -> dict[str, Any]:
    """The run config: the same sequences, min_score and tracker on real and simulated."""
    from roadtrack.harness.runs.config import builtin_tracker_defaults

    common = {"dataset": dataset, "sequences": list(names), "motion": list(motions),
              "tracker": builtin_tracker_defaults(dataset, detections)}
    if min_score is not None:
        common["min_score"] = float(min_score)
    simulated = {**common, "detections": f"gt-noise:{preset_file}"}
    simulated["seed" if seeds == 1 else "seeds"] = 0 if seeds == 1 else seeds
    config: dict[str, Any] = {
        "data_root": str(root),
        "experiments": {"real": {**common, "detections": detections}, "simulated": simulated},
    }
    if cache is not None:
        config["cache_dir"] = str(cache)
    return config


def tracking_comparison(metrics, names: list[str], motions: tuple[str, ...]
                        ) -> dict[str, dict[str, Any]]:
    """Per sequence (and COMBINED) and motion model: real and simulated MOTA/IDF1/HOTA/IDSW."""
    out: dict[str, dict[str, Any]] = {}
    for seq in [*names, "COMBINED"]:
        out[seq] = {}
        for motion in motions:
            cell: dict[str, Any] = {}
            for exp in ("real", "simulated"):
                rows = metrics[(metrics["experiment"] == exp) & (metrics["sequence"] == seq)
                               & (metrics["motion"] == motion)]
                cell[exp] = {k: _mean([float(v) for v in rows[k]])[0] for k in TRACK_KEYS}
                if exp == "simulated":
                    cell["simulated_se"] = {k: _mean([float(v) for v in rows[k]])[1]
                                            for k in TRACK_KEYS}
            out[seq][motion] = cell
    return out


def check_tracking_goals(tracking: dict[str, dict[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for seq, models in tracking.items():
        tol = TRACK_GOAL["combined" if seq == "COMBINED" else "sequence"]
        out[seq] = {m: {k: abs(c["real"][k] - c["simulated"][k]) <= tol
                        for k in ("MOTA", "IDF1", "HOTA")} for m, c in models.items()}
    return out


def _pair(a: float | None, b: float | None, digits: int) -> str:
    def one(x: float | None) -> str:
        return "-" if x is None else f"{x:.{digits}f}"

    return f"{one(a):>7}/{one(b):<7}"


def format_validation(result: dict[str, Any]) -> str:
    """A plain-text side-by-side table: real / simulated per sequence."""
    short = {"recall": "recall", "precision": "precision", "mean_iou": "mean IoU",
             "median_miss_run": "median run", "mean_miss_run": "mean run",
             "p90_miss_run": "p90 run", "fp_per_frame": "FP/frame"}
    lines = ["detections (real / simulated):",
             f"{'sequence':<18}" + "".join(f"{short[k]:>16}" for k in STAT_KEYS)]
    for seq, row in result["detection"].items():
        lines.append(f"{seq:<18}" + "".join(
            f"{_pair(row['real'][k], row['simulated'][k], 2):>16}" for k in STAT_KEYS))
    if result.get("tracking"):
        lines += ["", "tracking (real / simulated):",
                  f"{'sequence':<18}{'motion':<10}" + "".join(f"{k:>16}" for k in TRACK_KEYS)]
        for seq, models in result["tracking"].items():
            for motion, cell in models.items():
                lines.append(f"{seq:<18}{motion:<10}" + "".join(
                    f"{_pair(cell['real'][k], cell['simulated'][k], 1):>16}"
                    for k in TRACK_KEYS))
    return "\n".join(lines)


def fold_name(test: str) -> str:
    from roadtrack.harness.runs.experiments import slug

    return "simulated-" + slug(test).lower()


def validate(ds, root: Path, seqs: Mapping[str, Any], folds: list[tuple[list[str], list[str]]],
             detections: str, min_score: float | None, out: Path, cache: Path | None,
             seeds: int, motions: tuple[str, ...], track: bool, command: str) -> dict[str, Any]:
    """Fit per fold (fit sequences, test sequences), simulate the test sequences with `seeds`
    seeds, compare detection statistics and (if `track`) tracking. `seqs`: the loaded train
    sequences by name. Writes each fold's preset and the run config under `out`."""
    from roadtrack.harness.detection.fit import fit_input, fit_model
    from roadtrack.harness.detection.gtnoise import GTNoise
    from roadtrack.harness.detection.presets import write_preset
    from roadtrack.harness.detection.stage import detector_for

    detector = detector_for(detections)
    loaded: dict[str, Any] = {}

    def sequence(name: str) -> Any:
        if name not in loaded:
            seq = seqs[name]
            loaded[name] = (seq, fit_input(seq, detector.detect_sequence(seq), min_score))
        return loaded[name]

    out.mkdir(parents=True, exist_ok=True)
    result: dict[str, Any] = {"dataset": ds.name, "detections": detections,
                              "min_score": min_score, "seeds": seeds, "folds": [],
                              "detection": {}, "goals": {"detection": {}}}
    presets: dict[str, Path] = {}
    for fit_names, test_names in folds:
        model, uncertainty, summary = fit_model([sequence(n)[1] for n in fit_names])
        path = out / f"{fold_name('-'.join(test_names))}.yaml"
        write_preset(path, path.stem, model,
                     provenance(ds.name, detections, min_score, fit_names, command),
                     uncertainty, summary)
        result["folds"].append({"fit": fit_names, "test": test_names, "preset": str(path)})
        for test in test_names:
            presets[test] = path
            seq, real = sequence(test)
            simulated = [GTNoise(str(path), seed=s).detect_sequence(seq) for s in range(seeds)]
            if min_score is not None:
                simulated = [d.select(d.conf >= min_score) for d in simulated]
            row = detection_comparison(seq, real.detections, simulated,
                                       real.rules.eval_classes)
            result["detection"][test] = row
            result["goals"]["detection"][test] = check_detection_goals(row)
    if track:
        result["tracking"], result["run"] = _track(ds, root, presets, detections, min_score,
                                                   out, cache, seeds, motions)
        result["goals"]["tracking"] = check_tracking_goals(result["tracking"])
    return result


def _track(ds, root: Path, presets: dict[str, Path], detections: str,
           min_score: float | None, out: Path, cache: Path | None, seeds: int,
           motions: tuple[str, ...]) -> tuple[dict[str, Any], str]:
    """Track real and simulated detections through one run; score the simulated folds
    together so that COMBINED covers every test sequence."""
    import pandas as pd
    import yaml

    from roadtrack.datasets.motfiles import read_results
    from roadtrack.harness.runs.config import load_config
    from roadtrack.harness.runs.execute import RunOptions, execute_run
    from roadtrack.harness.runs.units import load_sequence
    from roadtrack.harness.scoring.score import COMBINED, SequenceInput, score

    names = list(presets)
    config = tracking_config(ds.name, root, cache, names, detections, Path("-"), min_score,
                             seeds, motions)
    simulated = config["experiments"].pop("simulated")
    for test, path in presets.items():
        config["experiments"][fold_name(test)] = {**simulated, "sequences": [test],
                                                  "detections": f"gt-noise:{path}"}
    config_path = out / "tracking.yaml"
    config_path.write_text(yaml.safe_dump(config, sort_keys=False))
    run = execute_run(load_config(config_path), root, out / "runs", cache,
                      RunOptions(executor="serial", progress=False))
    metrics = run.metrics
    rows = [metrics[metrics["experiment"] == "real"]]
    by_group: dict[tuple[str, int], list] = {}
    for u in run.units:
        if u.experiment != "real":
            by_group.setdefault((u.motion, u.seed), []).append(u)
    for (motion, seed), units in by_group.items():
        seqs = {u.sequence: load_sequence(u.dataset, u.root, u.sequence, u.split, u.fps)
                for u in units}
        inputs = [SequenceInput(u.sequence, seqs[u.sequence].gt,
                                read_results(u.outputs, length=u.frames), u.frames)
                  for u in units]
        scores = score(inputs, seqs[units[0].sequence].rules)
        for name, values in [*scores.sequences.items(), (COMBINED, scores.combined)]:
            rows.append(pd.DataFrame([{"experiment": "simulated", "motion": motion,
                                       "seed": seed, "sequence": name, **values}]))
    return tracking_comparison(pd.concat(rows, ignore_index=True), names, motions), \
        str(run.folder)
