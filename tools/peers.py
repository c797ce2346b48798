"""Peer trackers on the same detections: roboflow `trackers` (SORT, ByteTrack, ...).

A standalone script for a *separate* venv (`make peers` makes `.venv-peers`): roboflow's
`trackers` hard-requires opencv-python, which clashes with our headless OpenCV, and must never
be a dependency. It imports nothing of ours: it reads MOTChallenge det files with numpy,
times only the trackers' `update` calls (perf_counter_ns, after a warm-up sequence, median of
repeats), and writes MOTChallenge outputs that `harness score` then scores, so both sides are
judged by the same scorer.

    python tools/peers.py --data-root DATA --dataset MOT17 --out results/peers
"""

from __future__ import annotations

import argparse
import configparser
import json
import statistics
import time
from pathlib import Path

import numpy as np

SETS = {
    "MOT15": (["KITTI-13", "KITTI-17", "TUD-Campus", "TUD-Stadtmitte", "Venice-2"],
              "det_frcnn.txt", 0.0),
    "MOT17": ([f"MOT17-{n}-FRCNN" for n in ("02", "04", "05", "09", "10", "11", "13")],
              "det.txt", 0.1),
}


def _length(folder: Path, dets: np.ndarray) -> int:
    ini = folder / "seqinfo.ini"
    if ini.is_file():
        parser = configparser.ConfigParser()
        parser.read(ini)
        return int(parser["Sequence"]["seqLength"])
    return int(dets[:, 0].max())


def _load(folder: Path, det_file: str, min_score: float):
    dets = np.loadtxt(folder / "det" / det_file, delimiter=",", ndmin=2)
    dets = dets[dets[:, 6] > min_score]
    dets = dets[np.argsort(dets[:, 0], kind="stable")]
    length = _length(folder, dets)
    cuts = np.searchsorted(dets[:, 0], np.arange(1, length + 2))
    return [dets[cuts[f]:cuts[f + 1]] for f in range(length)]


def _run(make, frames, sv):
    tracker = make()
    rows, elapsed = [], 0
    for f, det in enumerate(frames, start=1):
        xyxy = det[:, 2:6].copy()
        xyxy[:, 2:] += xyxy[:, :2]
        detections = sv.Detections(xyxy=xyxy, confidence=det[:, 6].copy(),
                                   class_id=np.zeros(len(det), int))
        start = time.perf_counter_ns()
        out = tracker.update(detections)
        elapsed += time.perf_counter_ns() - start
        for (x1, y1, x2, y2), tid in zip(out.xyxy, out.tracker_id, strict=True):
            if tid is not None and tid >= 0:
                rows.append(f"{f},{int(tid) + 1},{x1:.3f},{y1:.3f},{x2 - x1:.3f},{y2 - y1:.3f},"
                            "1,-1,-1,-1")
    return rows, elapsed


def main() -> None:
    import supervision as sv

    import trackers

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data-root", required=True)
    parser.add_argument("--dataset", choices=sorted(SETS), required=True)
    parser.add_argument("--out", default="results/peers")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--trackers", default="SORTTracker,ByteTrackTracker")
    args = parser.parse_args()
    names, det_file, min_score = SETS[args.dataset]
    root = Path(args.data_root) / args.dataset / "train"
    sequences = {n: _load(root / n, det_file, min_score) for n in names}
    report = {}
    for tracker_name in args.trackers.split(","):
        make = getattr(trackers, tracker_name)
        _run(make, next(iter(sequences.values())), sv)  # warm-up
        fps_runs, outputs = [], {}
        for _ in range(args.repeats):
            total_ns, frames = 0, 0
            for name, seq in sequences.items():
                rows, ns = _run(make, seq, sv)
                outputs[name] = rows
                total_ns += ns
                frames += len(seq)
            fps_runs.append(frames / (total_ns / 1e9))
        folder = Path(args.out) / f"{args.dataset}-train" / tracker_name / "data"
        folder.mkdir(parents=True, exist_ok=True)
        for name, rows in outputs.items():
            (folder / f"{name}.txt").write_text("\n".join(rows) + ("\n" if rows else ""))
        report[tracker_name] = {"fps": statistics.median(fps_runs), "fps_runs": fps_runs,
                                "outputs": str(folder), "trackers": trackers.__version__
                                if hasattr(trackers, "__version__") else "2.6.1"}
        print(f"{tracker_name:<18} {args.dataset} {report[tracker_name]['fps']:8.0f} FPS  "
              f"outputs: {folder}")
    out = Path(args.out) / f"{args.dataset}.json"
    out.write_text(json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    main()
