"""CI regression: a run against a committed baseline.

Accuracy must match to 1e-6 (runs are deterministic, so any change is a change of behaviour).
Speed is judged only by ratios measured in the same run, each variant's FPS over `constvel`'s
(conventions.md, "Timing"): absolute FPS on shared machines is noise. An experiment run with
several seeds is compared seed by seed (`.../seed3/...` keys, as its units'); one seed keeps
the keys it always had.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from roadtrack.datasets.atomic import write_text_atomic
from roadtrack.datasets.textio import DataError
from roadtrack.harness.runs.experiments import seed_tag
from roadtrack.harness.scoring.score import COLUMNS, COMBINED

ACCURACY_TOLERANCE = 1e-6
SPEED_FLOOR = 0.8  # a ratio may fall to 0.8 of the baseline's before it fails
BASELINE_MOTION = "constvel"


def _tags(metrics: pd.DataFrame) -> list[str]:
    """Each row's seed as unit keys show it: `seed3` where its experiment ran several seeds
    (compared per seed), nothing with one (so single-seed baselines keep their keys)."""
    if "seed" not in metrics:
        return [""] * len(metrics)
    counts = metrics.groupby("experiment")["seed"].nunique()
    return [seed_tag(int(s), int(counts[e]))
            for e, s in zip(metrics["experiment"], metrics["seed"], strict=True)]


def _key(*parts: str) -> str:
    return "/".join(p for p in parts if p)


def accuracy(metrics: pd.DataFrame) -> dict[str, dict[str, float]]:
    """`experiment/variant[/seedN]/sequence` -> every scorer column."""
    return {_key(r.experiment, r.variant, tag, r.sequence): {c: float(getattr(r, c))
                                                             for c in COLUMNS}
            for r, tag in zip(metrics.itertuples(index=False), _tags(metrics), strict=True)}


def speed_ratios(metrics: pd.DataFrame) -> dict[str, float]:
    """`experiment/variant[/seedN]` -> COMBINED FPS over the experiment's constvel COMBINED
    FPS (of the same seed).

    From `FPS_floor` (each frame's fastest timed pass): measured here on a quiet machine, the
    median pass's ratios moved by up to 30 % between identical runs, the floor's by 1-2 %."""
    out = {}
    combined = metrics.assign(tag=_tags(metrics))
    combined = combined[combined["sequence"] == COMBINED]
    for (experiment, tag), rows in combined.groupby(["experiment", "tag"], sort=False):
        base = rows[(rows["motion"] == BASELINE_MOTION) & (rows["params"] == "{}")]
        if base.empty:
            continue
        for r in rows.itertuples(index=False):
            out[_key(experiment, r.variant, tag)] = (float(r.FPS_floor)
                                                     / float(base["FPS_floor"].iloc[0]))
    return out


def make_baseline(metrics: pd.DataFrame, config: str | list[str], fingerprint: dict[str, Any]
                  ) -> dict[str, Any]:
    return {"config": config, "fingerprint": fingerprint,
            "tolerance": {"accuracy": ACCURACY_TOLERANCE, "speed_floor": SPEED_FLOOR},
            "accuracy": accuracy(metrics), "speed": speed_ratios(metrics)}


def write_baseline(path: str | Path, baseline: dict[str, Any]) -> None:
    write_text_atomic(path, json.dumps(baseline, indent=1, sort_keys=True) + "\n")


def read_baseline(path: str | Path) -> dict[str, Any]:
    path = Path(path)
    if not path.is_file():
        raise DataError(path, "baseline not found; make one with harness regress --update")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except ValueError as exc:
        raise DataError(path, f"not valid JSON: {exc}", getattr(exc, "lineno", None)) from None
    missing = {"config", "accuracy", "speed"} - set(data)
    if missing:
        raise DataError(path, f"not a baseline: no {', '.join(sorted(missing))}")
    return data


@dataclass
class Report:
    failures: list[str] = field(default_factory=list)
    speed: list[tuple[str, float, float]] = field(default_factory=list)  # key, baseline, now

    @property
    def ok(self) -> bool:
        return not self.failures

    def text(self) -> str:
        lines = ["speed, FPS ratio to constvel in the same run (fails below "
                 f"{SPEED_FLOOR} x baseline):"]
        lines += [f"  {key}: baseline {b:.3f}, now {n:.3f} ({n / b:.2f} x)"
                  for key, b, n in self.speed]
        if self.failures:
            lines += [f"{len(self.failures)} out of bounds:"] + [f"  {f}" for f in self.failures]
        else:
            lines.append("all metrics within bounds")
        return "\n".join(lines)


def compare(baseline: dict[str, Any], metrics: pd.DataFrame) -> Report:
    report = Report()
    tol = float(baseline.get("tolerance", {}).get("accuracy", ACCURACY_TOLERANCE))
    floor = float(baseline.get("tolerance", {}).get("speed_floor", SPEED_FLOOR))
    now = accuracy(metrics)
    for key in sorted(set(baseline["accuracy"]) | set(now)):
        if key not in now:
            report.failures.append(f"{key}: in the baseline, not in this run")
            continue
        if key not in baseline["accuracy"]:
            report.failures.append(f"{key}: in this run, not in the baseline")
            continue
        for metric, expected in baseline["accuracy"][key].items():
            got = now[key].get(metric, math.nan)
            if not abs(got - expected) <= tol:
                report.failures.append(f"{key} {metric}: baseline {expected!r}, now {got!r}")
    ratios = speed_ratios(metrics)
    for key, expected in sorted(baseline["speed"].items()):
        if key not in ratios:
            report.failures.append(f"{key} speed ratio: in the baseline, not in this run")
            continue
        report.speed.append((key, expected, ratios[key]))
        if ratios[key] < floor * expected:
            report.failures.append(f"{key} FPS/constvel: baseline {expected:.3f}, now "
                                   f"{ratios[key]:.3f} (below {floor} x baseline)")
    return report
