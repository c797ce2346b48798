"""Per-stage scaling profile of the tracker (issue 6): ms/frame against agents per frame.

Not a test (pytest does not collect it): run it by hand, single-threaded, e.g.

    OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 .venv/bin/python -m tests.scaling_profile \
        --models constvel,socialforce,rvo,simcai --sizes 100,300,1000,3000 --frames 100

The scene (`synthetic_scene`) is a crowd on a grid: n agents 1.5 box heights apart, each
drifting with a small random velocity, detected every frame as its true box plus pixel noise,
one in ten detections low-scored (so the ByteTrack round runs). The density is the same at
every n, so a linear tracker costs the same per agent at every n. Each stage's time is the
median over the frames after the first `warmup` (all tracks confirmed by then) of
`RoadTrack.timings`, the smallest of `--repeats` runs (the machine is shared); the exponent is
the least-squares slope of log(time) on log(n).
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from roadtrack.trackers.motion import get_motion_model
from roadtrack.trackers.tracker import STAGES, RoadTrack, TrackerConfig

SPACING = 60.0  # px between grid neighbours (1.5 box heights)
BOX = (20.0, 40.0)  # px, width and height


def synthetic_scene(n: int, frames: int, seed: int = 0, noise: float = 1.0,
                    speed: float = 0.3) -> list[tuple[np.ndarray, np.ndarray]]:
    """(boxes (n, 4) xywh, scores (n,)) per frame for n agents on a grid (see module doc)."""
    rng = np.random.default_rng(seed)
    side = math.ceil(math.sqrt(n))
    grid = np.stack(np.meshgrid(np.arange(side), np.arange(side)), -1).reshape(-1, 2)[:n]
    start = grid * SPACING + rng.uniform(-5, 5, (n, 2))
    velocity = rng.normal(0, speed, (n, 2))
    size = np.array(BOX) * rng.uniform(0.9, 1.1, (n, 1))
    out = []
    for f in range(frames):
        centre = start + f * velocity
        boxes = np.column_stack([centre - size / 2, size]) + rng.normal(0, noise, (n, 4))
        boxes[:, 2:] = np.maximum(boxes[:, 2:], 1.0)
        scores = np.where(rng.random(n) < 0.1, rng.uniform(0.2, 0.5, n), rng.uniform(0.6, 1, n))
        out.append((boxes, scores))
    return out


def profile_config(**overrides: object) -> TrackerConfig:
    """ByteTrack-style rounds (all three association rounds run)."""
    return TrackerConfig(**{"high_score": 0.5, "confirmed_first": True, **overrides})


def run_scene(model: str, scene: list[tuple[np.ndarray, np.ndarray]],
              config: TrackerConfig) -> RoadTrack:
    tracker = RoadTrack(get_motion_model(model), config)
    for boxes, scores in scene:
        tracker.update(boxes, scores)
    return tracker


def stage_ms(tracker: RoadTrack, warmup: int) -> dict[str, float]:
    return {s: float(np.median(tracker.timings[s][warmup:])) / 1e6 for s in STAGES}


def exponent(sizes: list[int], times: list[float]) -> float:
    return float(np.polyfit(np.log(sizes), np.log(times), 1)[0])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", default="constvel,socialforce,rvo,simcai")
    ap.add_argument("--sizes", default="100,300,1000,3000")
    ap.add_argument("--frames", type=int, default=100)
    ap.add_argument("--warmup", type=int, default=10)
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--association", default="auto")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]
    extra = {} if args.association == "auto" else {"association": args.association}
    config = profile_config(**extra)
    scenes = {n: synthetic_scene(n, args.frames) for n in sizes}
    for model in args.models.split(","):  # load every kernel (small- and large-n paths)
        for n in (100, 200):
            run_scene(model, synthetic_scene(n, 5), config)
    result: dict[str, dict] = {}
    for model in args.models.split(","):
        per = {}
        for n in sizes:
            start = time.perf_counter()
            runs = [stage_ms(run_scene(model, scenes[n], config), args.warmup)
                    for _ in range(args.repeats)]
            per[n] = {s: min(r[s] for r in runs) for s in STAGES}
            total = sum(per[n].values())
            print(f"{model:12s} n={n:5d} " + " ".join(f"{s}={per[n][s]:8.3f}" for s in STAGES)
                  + f"  total={total:8.3f} ms  fps={1e3 / total:7.1f}"
                  f"  ({time.perf_counter() - start:.1f} s)", flush=True)
        fits = {s: exponent(sizes, [per[n][s] for n in sizes]) for s in STAGES}
        fits["total"] = exponent(sizes, [sum(per[n].values()) for n in sizes])
        print(f"{model:12s} exponents " + " ".join(f"{s}={v:.2f}" for s, v in fits.items()))
        result[model] = {"ms": {str(n): per[n] for n in sizes}, "exponent": fits}
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=1)


if __name__ == "__main__":
    main()
