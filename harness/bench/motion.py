"""`harness bench --motion`: tracker-only speed per variant, from a run's unit records.

The units ran through the same plan, executor and timing as `harness run` (warm-up,
round-robin passes, one thread); this only adds them up per (experiment, variant): FPS over
all frames (median passes), FPS_floor (each frame's fastest pass), per-stage ms per frame
(frame-weighted), and the ratio of both to the experiment's constvel.
"""

from __future__ import annotations

from typing import Any

from roadtrack.harness.runs.collect import frame_rate
from roadtrack.trackers.tracker import STAGES

BASELINE_MOTION = "constvel"


def summarize(records: list[dict[str, Any]]) -> dict[str, Any]:
    """One variant's units added up; pass i of every unit makes the variant's pass i."""
    frames = sum(r["frames"] for r in records)
    repeats = min(len(r["fps_runs"]) for r in records)
    return {
        "frames": frames,
        "agents_per_frame": sum(r["detections"] for r in records) / max(frames, 1),
        "fps": frame_rate(frames, sum(r["tracker_s"] for r in records)),
        "fps_floor": frame_rate(frames, sum(r["tracker_floor_s"] for r in records)),
        "fps_runs": [frame_rate(frames, sum(r["frames"] / r["fps_runs"][i] for r in records))
                     for i in range(repeats)],
        "stages_ms": {s: sum(r["stages_ms"][s] * r["frames"] for r in records) / max(frames, 1)
                      for s in STAGES},
        "sequences": [{k: r[k] for k in ("sequence", "frames", "fps", "fps_floor", "latency_ms",
                                         "stages_ms")} for r in records],
    }


def motion_results(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (experiment, variant), in run order, with the FPS ratios to constvel."""
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in records:
        groups.setdefault((r["experiment"], r["variant"]), []).append(r)
    out = [{"experiment": e, "variant": v, "motion": own[0]["motion"],
            "dataset": own[0]["dataset"], **summarize(own)} for (e, v), own in groups.items()]
    for row in out:
        base = next((b for b in out if b["experiment"] == row["experiment"]
                     and b["variant"] == BASELINE_MOTION), None)
        if base is not None and row is not base:
            row["fps_ratio_to_constvel"] = row["fps"] / base["fps"]
            row["fps_floor_ratio_to_constvel"] = row["fps_floor"] / base["fps_floor"]
    return out


def format_motion(results: list[dict[str, Any]]) -> str:
    lines = []
    for r in results:
        ratio = r.get("fps_floor_ratio_to_constvel")
        lines.append(
            f"{r['variant']:<14} {r['dataset']:<6} {r['frames']:>6} frames "
            f"{r['agents_per_frame']:6.1f} det/frame {r['fps']:9.0f} FPS "
            f"(floor {r['fps_floor']:.0f})"
            + (f"  x{ratio:.2f} constvel" if ratio is not None else "")
            + "  stages ms: " + " ".join(f"{k} {v:.3f}" for k, v in r["stages_ms"].items()))
    return "\n".join(lines)
