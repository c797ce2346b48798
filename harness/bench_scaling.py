"""`harness bench --scaling`: tracker cost against agents per frame, and its growth exponent.

The paper's claim is about density: cost linear in the number of agents. Synthetic scenes
(datasets/synth, driven by their own model, not SimCAI) give any density with exact gt; the
detections are the `gt-noise` simulation of them. Per density and motion model: tracker-only
FPS, per-stage ms per frame, latency median and p95 (conventions.md, "Timing": one thread,
warm-up, median of the repeats). The exponent is the slope of log(ms per frame) against
log(agents per frame), fitted where the per-agent work dominates (>= FIT_FROM agents; below,
the fixed per-frame overhead of a Python call flattens the curve and would flatter the fit).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from roadtrack.datasets.synth import make_scene
from roadtrack.trackers.tracker import STAGES

from .experiment import detector_for, make_tracker
from .runner import run_sequence

DEFAULT_AGENTS = (10, 30, 100, 300, 1000, 3000)
DEFAULT_MOTIONS = ("constvel", "socialforce", "rvo", "simcai")
FIT_FROM = 100
VIEW = "top"
WARMUP_FRAMES = 10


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


def _scene(agents: int, frames: int, seed: int, detections: str) -> tuple[Any, Any]:
    # One view for every density: the front view's perspective packs boxes differently, and a
    # change of geometry at some density would bend the curve the fit reads.
    seq = make_scene(agents, frames=frames, seed=seed, view=VIEW).sequence()
    return seq, detector_for(detections, seed).detect_sequence(seq)


def _summary(runs: list[Any]) -> dict[str, Any]:
    run = sorted(runs, key=lambda r: r.fps)[len(runs) // 2]
    frame_ns = run.frame_ns
    return {
        "fps": float(run.fps), "fps_runs": [float(r.fps) for r in runs],
        "latency_ms": {"median": float(np.median(frame_ns)) / 1e6,
                       "p95": float(np.percentile(frame_ns, 95)) / 1e6},
        "ms_per_frame": float(frame_ns.mean()) / 1e6,
        "stages_ms": {s: float(run.stage_ns[s].mean()) / 1e6 for s in STAGES},
    }


def _time(motions: list[str] | tuple[str, ...], seq: Any, dets: Any, repeats: int,
          tracker_params: dict[str, Any] | None) -> dict[str, dict[str, Any]]:
    """Every model on the same scene, round-robin over the repeats (as a run's units are), so
    a slow spell of the machine falls on all models alike."""
    trackers = {m: make_tracker(m, None, tracker_params) for m in motions}
    length = seq.info.length
    for tracker in trackers.values():
        run_sequence(tracker, seq.name, dets.select(dets.frame <= WARMUP_FRAMES),
                     min(WARMUP_FRAMES, length))  # numba's cached kernels load
    runs: dict[str, list[Any]] = {m: [] for m in motions}
    for _ in range(repeats):
        for m, tracker in trackers.items():
            runs[m].append(run_sequence(tracker, seq.name, dets, length))
    return {m: _summary(r) for m, r in runs.items()}


def scaling_bench(motions: list[str] | tuple[str, ...] = DEFAULT_MOTIONS,
                  agents: list[int] | tuple[int, ...] = DEFAULT_AGENTS, *, frames: int = 100,
                  seed: int = 0, repeats: int = 3, detections: str = "gt-noise:maskrcnn-like",
                  tracker_params: dict[str, Any] | None = None) -> dict[str, Any]:
    """One result per (motion, density), and the fitted exponents per motion and stage."""
    results = []
    for n in agents:
        seq, dets = _scene(int(n), frames, seed, detections)
        gt_per_frame = len(seq.gt) / max(seq.info.length, 1)
        timings = _time(motions, seq, dets, repeats, tracker_params)
        for motion in motions:
            timing = timings[motion]
            results.append({"motion": motion, "dataset": "synth", "sequence": seq.name,
                            "agents": int(n), "frames": int(seq.info.length),
                            "gt_per_frame": gt_per_frame,
                            "agents_per_frame": len(dets) / max(seq.info.length, 1),
                            **timing})
    exponent, stages = {}, {}
    for motion in motions:
        own = [r for r in results if r["motion"] == motion]
        xs = [r["agents_per_frame"] for r in own]
        exponent[motion] = fit_exponent(xs, [r["ms_per_frame"] for r in own])
        stages[motion] = {s: fit_exponent(xs, [r["stages_ms"][s] for r in own]) for s in STAGES}
    return {"results": results, "exponent": exponent, "exponent_stages": stages,
            "fit_from_agents": FIT_FROM, "detections": detections, "seed": seed}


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
