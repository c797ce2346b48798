"""`harness bench --scaling`: tracker cost against agents per frame, and its growth exponent.

The paper's claim is about density: cost linear in the number of agents. Synthetic scenes
(datasets/synth, driven by their own model, not SimCAI) give any density with exact gt; the
detections are the `gt-noise` simulation of them. Per density and motion model: tracker-only
FPS, per-stage ms per frame, latency median and p95. The scenes are the synth dataset's
density names (`synth-top-300-f100`) and run as units of one experiment, through the same
plan, executor and timing as `harness run` (conventions.md, "Timing": one thread, a warm-up
pass, round-robin repeats, the median pass). The exponent is the slope of log(ms per frame) against
log(agents per frame), fitted where the per-agent work dominates (>= FIT_FROM agents; below,
the fixed per-frame overhead of a Python call flattens the curve and would flatter the fit).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from roadtrack.datasets.synth.generate import density_name
from roadtrack.trackers.tracker import STAGES

DEFAULT_AGENTS = (10, 30, 100, 300, 1000, 3000)
DEFAULT_MOTIONS = ("constvel", "socialforce", "rvo", "simcai")
FIT_FROM = 100
VIEW = "top"
DEFAULT_DETECTIONS = "gt-noise:maskrcnn-like"


def fit_exponent(agents: list[float], ms: list[float], fit_from: float = FIT_FROM) -> float:
    """Least-squares slope of log(ms) on log(agents), over the points at or above `fit_from`
    (all points if fewer than two are)."""
    a, m = np.asarray(agents, float), np.asarray(ms, float)
    keep = (a >= fit_from) & (m > 0)
    if keep.sum() < 2:
        keep = m > 0
    if keep.sum() < 2:
        return float("nan")
    return float(np.polyfit(np.log(a[keep]), np.log(m[keep]), 1)[0])


def scene_names(agents: list[int] | tuple[int, ...], frames: int, seed: int) -> list[str]:
    """The synth dataset's names of the scenes, one a density, all seen from the top: the
    front view's perspective packs boxes differently, and a change of geometry at some
    density would bend the curve the fit reads."""
    return [density_name(int(n), frames, VIEW, seed) for n in agents]


def scaling_results(records: list[dict[str, Any]], agents: list[int] | tuple[int, ...],
                    names: list[str], gt_per_frame: dict[str, float]) -> dict[str, Any]:
    """One result per (motion, density) from the run's unit records, and the fitted exponents
    per motion and stage."""
    target = dict(zip(names, agents, strict=True))
    results = []
    for r in sorted(records, key=lambda r: names.index(r["sequence"])):
        results.append({
            "motion": r["variant"], "dataset": "synth", "sequence": r["sequence"],
            "agents": int(target[r["sequence"]]), "frames": r["frames"],
            "gt_per_frame": gt_per_frame[r["sequence"]],
            "agents_per_frame": r["detections"] / max(r["frames"], 1),
            **{k: r[k] for k in ("fps", "fps_runs", "fps_floor", "latency_ms", "stages_ms")},
            "ms_per_frame": 1e3 * r["tracker_s"] / max(r["frames"], 1),
        })
    exponent, stages = {}, {}
    for motion in dict.fromkeys(r["motion"] for r in results):
        own = [r for r in results if r["motion"] == motion]
        xs = [r["agents_per_frame"] for r in own]
        exponent[motion] = fit_exponent(xs, [r["ms_per_frame"] for r in own])
        stages[motion] = {s: fit_exponent(xs, [r["stages_ms"][s] for r in own]) for s in STAGES}
    return {"results": results, "exponent": exponent, "exponent_stages": stages,
            "fit_from_agents": FIT_FROM}


def format_scaling(result: dict[str, Any]) -> str:
    lines = [f"{'motion':<12} {'agents':>7} {'det/frame':>9} {'FPS':>9} {'ms/frame':>9}  "
             + " ".join(f"{s:>10}" for s in STAGES)]
    for r in result["results"]:
        lines.append(f"{r['motion']:<12} {r['agents']:>7} {r['agents_per_frame']:>9.1f} "
                     f"{r['fps']:>9.1f} {r['ms_per_frame']:>9.3f}  "
                     + " ".join(f"{r['stages_ms'][s]:>10.3f}" for s in STAGES))
    lines.append(f"growth exponent of ms/frame against agents/frame (fit from "
                 f"{result['fit_from_agents']} agents):")
    for motion, value in result["exponent"].items():
        own = result["exponent_stages"][motion]
        lines.append(f"  {motion:<12} {value:.2f}   " + " ".join(f"{s} {own[s]:.2f}"
                                                             for s in STAGES))
    return "\n".join(lines)
