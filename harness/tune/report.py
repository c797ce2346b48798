"""What `harness tune` writes: the table, tune.json and the config fragment (best.yaml).

The fragment is a config with only `motion: {M: {...}}` (and `tracker: {...}` for a tracking
objective) and `tuned:`, the record of the fit (what it was fitted on: a run's `fitted:`
variants say from it whether the sequences they score were held out). Merged after a full
config (`harness run --config configs/paper.yaml --config best.yaml`) it changes the tuned
values and nothing else. Where the config tuned with sets a tuned tracker value per dataset
(`datasets.<name>.tracker`, which wins over `tracker`), the fragment sets it there too, so
the tuned value is the one a run uses.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import yaml

from roadtrack.harness.tune.objectives import BASELINE, TRACKING_METRICS

SET_LABELS = {"train": "train (tuned on)", "test": "test (held out)"}
CANDIDATES = ("tuned", "defaults", BASELINE)


def _cell(value: Any, digits: int) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def score_rows(result: dict[str, Any]) -> list[tuple[str, str, list[str]]]:
    """(set label, measure, one cell per candidate) for the table and the header."""
    rows = []
    tracking = result["direction"] == "maximize"
    for name, by in result["scores"].items():
        label = SET_LABELS[name]
        if tracking:
            for metric in TRACKING_METRICS:
                rows.append((label, metric, [_cell(by[c][metric], 2) for c in CANDIDATES]))
        else:
            rows.append((label, f"error k={result['objective'].split(':')[1]}",
                         [_cell(by[c]["error"], 4) for c in CANDIDATES]))
            rows.append((label, "ratio to constvel",
                         [_cell(by[c]["ratio_to_constvel"], 3) for c in CANDIDATES]))
    return rows


def format_tune(result: dict[str, Any]) -> str:
    """The best trial, its parameters, then tuned vs defaults vs constvel on each set."""
    better = "higher" if result["direction"] == "maximize" else "lower"
    unit = "" if result["direction"] == "maximize" else " (mean error in box heights)"
    lines = [f"best of {result['trials']} trials: trial {result['best_trial']}, "
             f"{result['objective']} {result['best_value']:.4f}{unit}, {better} is better"]
    for name, value in result["best_params"].items():
        lines.append(f"  {name} = {value}")
    lines.append("")
    head = f"{'':<18}{'':<19}" + "".join(f"{c:>11}" for c in CANDIDATES)
    lines.append(head)
    for label, measure, cells in score_rows(result):
        lines.append(f"{label:<18}{measure:<19}" + "".join(f"{c:>11}" for c in cells))
    if not result["split"]["test"]:
        lines.append("(no --test-sequences: every number above is on the sequences tuned on)")
    return "\n".join(lines)


def fragment_data(result: dict[str, Any], config: Any) -> dict[str, Any]:
    data: dict[str, Any] = {"motion": {result["motion"]: dict(result["motion_params"])}}
    tracker = result.get("tracker_params")
    if tracker is not None:
        data["tracker"] = dict(tracker)
        own = config.options(result["dataset"]).tracker if config is not None else {}
        shadowed = {k: v for k, v in tracker.items() if k in own}
        if shadowed:
            data["datasets"] = {result["dataset"]: {"tracker": shadowed}}
    data["tuned"] = tuned_record(result)
    return data


def tuned_record(result: dict[str, Any]) -> dict[str, Any]:
    """The fragment's `tuned:` block (runs/config.py TUNED_KEYS): what it was fitted on, so
    a run's `fitted:` variants can say whether the sequences they score were held out."""
    return {
        "motion": result["motion"], "dataset": result["dataset"],
        "split": result["data_split"], "objective": result["objective"],
        "train_sequences": list(result["split"]["train"]),
        "test_sequences": list(result["split"]["test"]),
        "trials": int(result["trials"]), "seed": int(result["seed"]),
        "value": float(result["best_value"]), "command": result["command"],
        "date": result["date"],
    }


def shadowed_by_experiments(result: dict[str, Any], config: Any) -> list[str]:
    """Tuned values the config's experiments on the dataset set themselves: those win over a
    fragment's `motion:` and `tracker:` (experiments.<name>.params / .tracker)."""
    out = []
    for name, exp in (config.experiments.items() if config is not None else ()):
        if exp.dataset != result["dataset"]:
            continue
        own = exp.params.get(result["motion"], {})
        out += [f"experiments.{name}.params.{result['motion']}.{k}"
                for k in result["motion_params"] if k in own]
        out += [f"experiments.{name}.tracker.{k}"
                for k in (result.get("tracker_params") or {}) if k in exp.tracker]
    return out


def fragment_text(result: dict[str, Any], config: Any) -> str:
    split = result["split"]
    header = [
        f"harness tune fragment: {result['motion']} on {result['dataset']}, objective "
        f"{result['objective']} ({'higher' if result['direction'] == 'maximize' else 'lower'}"
        " is better)",
        f"command: {result['command']}",
        f"date: {result['date']}",
        f"split: train (tuned on) {', '.join(split['train'])}; test (held out) "
        f"{', '.join(split['test']) or 'none'}",
        f"best of {result['trials']} trials: trial {result['best_trial']}, "
        f"{result['objective']} {result['best_value']:.6g}",
        "scores (tuned / defaults / constvel):",
    ]
    for label, measure, cells in score_rows(result):
        header.append(f"  {label} {measure}: {' / '.join(cells)}")
    header.append("use: harness run --config configs/paper.yaml --config THIS_FILE "
                  "(later files win key by key)")
    body = yaml.safe_dump(fragment_data(result, config), sort_keys=False,
                          default_flow_style=False)
    return "".join(f"# {line}\n" for line in header) + body


def check_fragment(path: Path, motion: str) -> None:
    """The fragment loads as a config and builds the model unchanged (else a bug here)."""
    from roadtrack.harness.runs.config import load_config
    from roadtrack.trackers.motion import get_motion_model

    cfg = load_config(path)
    get_motion_model(motion, **cfg.motion_params(motion))


def write_outputs(result: dict[str, Any], config: Any, folder: Path, out: Any,
                  json_path: Any) -> None:
    """best.yaml (always, in the folder; also `out`), tune.json (also `json_path`)."""
    from roadtrack.datasets.atomic import write_text_atomic

    folder.mkdir(parents=True, exist_ok=True)
    shadowed = shadowed_by_experiments(result, config)
    if shadowed:
        import warnings

        warnings.warn(f"the config sets {', '.join(shadowed)} itself: a run of it keeps those "
                      "values over the fragment's (docs/tuning.md)", stacklevel=3)
    targets = [folder / "best.yaml"] + ([Path(out)] if out is not None else [])
    result["fragment"] = str(targets[-1])
    text = fragment_text(result, config)
    for path in targets:
        write_text_atomic(path, text)
        check_fragment(path, result["motion"])
    payload = json.dumps(result, indent=1, default=str) + "\n"
    for path in [folder / "tune.json"] + ([Path(json_path)] if json_path is not None else []):
        write_text_atomic(path, payload)
