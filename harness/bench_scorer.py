"""Scorer benchmark: our scorer against TrackEval 1.3.0, same inputs, same numbers, one thread.

Both sides are timed end to end (reading the files, preprocessing, CLEAR + Identity + HOTA),
after one warm-up run (numba compilation excluded), median of `repeats`.
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path

from roadtrack.datasets.rules import rules_for

from .fingerprint import fingerprint
from .scoring import load_folder_inputs, score

TRACKER = "Lif_T"


def _median_seconds(fn, repeats: int) -> float:
    fn()  # warm-up: numba kernels load from cache, files enter the page cache
    times = []
    for _ in range(repeats):
        start = time.perf_counter_ns()
        fn()
        times.append((time.perf_counter_ns() - start) / 1e9)
    return statistics.median(times)


def bench_scorer(data_root: Path, repeats: int = 3) -> dict:
    """Time both scorers on the seven MOT17 train sequences with Lif_T's published outputs."""
    gt_root = Path(data_root) / "MOT17" / "train"
    tracker_dir = Path(data_root) / "reference" / TRACKER
    rules = rules_for("MOT17")

    def ours():
        inputs = load_folder_inputs("MOT17", gt_root, tracker_dir)
        return score(inputs.sequences, rules)

    result = ours()
    out = {
        "task": f"score {TRACKER} on MOT17 train (CLEAR + Identity + HOTA)",
        "sequences": len(result.sequences),
        "ours_s": _median_seconds(ours, repeats),
        "repeats": repeats,
        "fingerprint": fingerprint(),
    }
    try:
        from .reference import summarize_trackeval, trackeval_folder
    except ImportError:  # pragma: no cover
        return out | {"trackeval_s": None, "note": "trackeval not installed"}
    lengths = {s: None for s in result.sequences}

    def theirs():
        return trackeval_folder(rules, gt_root, tracker_dir, dict(lengths))

    try:
        reference = theirs()
    except ModuleNotFoundError:
        note = "trackeval not installed (pip install --no-deps trackeval==1.3.0)"
        return out | {"trackeval_s": None, "note": note}
    same = summarize_trackeval(reference["COMBINED_SEQ"]) == {
        k: result.combined[k] for k in summarize_trackeval(reference["COMBINED_SEQ"])
    }
    out["trackeval_s"] = _median_seconds(theirs, repeats)
    out["speedup"] = out["trackeval_s"] / out["ours_s"]
    out["same_numbers"] = bool(same)
    return out


def format_bench(result: dict) -> str:
    lines = [result["task"], f"  sequences: {result['sequences']}, median of {result['repeats']}"]
    lines.append(f"  ours:      {result['ours_s']:.3f} s")
    if result.get("trackeval_s"):
        lines.append(f"  TrackEval: {result['trackeval_s']:.3f} s")
        same = result["same_numbers"]
        lines.append(f"  speed-up:  {result['speedup']:.1f}x, same numbers: {same}")
    else:
        lines.append(f"  TrackEval: {result.get('note')}")
    return "\n".join(lines)
