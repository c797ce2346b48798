"""Scorer benchmark: our scorer against TrackEval 1.3.0, same inputs, same numbers, one thread.

Both sides are timed end to end (reading the files, preprocessing, CLEAR + Identity + HOTA),
after one warm-up run each (numba compilation excluded). The two alternate, repeat by repeat,
so that the machine's noise hits both alike; the speed-up is the median of the per-repeat
ratios, measured in the same run.
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path

from roadtrack.datasets.rules import rules_for
from roadtrack.harness.runs.fingerprint import fingerprint
from roadtrack.harness.scoring.score import load_folder_inputs, score

TRACKER = "Lif_T"


def _seconds(fn) -> float:
    start = time.perf_counter_ns()
    fn()
    return (time.perf_counter_ns() - start) / 1e9


def bench_scorer(data_root: Path, repeats: int = 3) -> dict:
    """Time both scorers on the seven MOT17 train sequences with Lif_T's published outputs."""
    gt_root = Path(data_root) / "MOT17" / "train"
    tracker_dir = Path(data_root) / "reference" / TRACKER
    rules = rules_for("MOT17")

    def ours():
        inputs = load_folder_inputs("MOT17", gt_root, tracker_dir)
        return score(inputs.sequences, rules)

    result = ours()  # warm-up: numba kernels load from cache, files enter the page cache
    out = {
        "task": f"score {TRACKER} on MOT17 train (CLEAR + Identity + HOTA)",
        "sequences": len(result.sequences),
        "repeats": repeats,
        "fingerprint": fingerprint(),
    }
    try:
        from roadtrack.harness.scoring.reference import summarize_trackeval, trackeval_folder
    except ImportError:  # pragma: no cover
        return out | {"trackeval_s": None, "note": "trackeval not installed"}
    lengths = {s: None for s in result.sequences}

    def theirs():
        return trackeval_folder(rules, gt_root, tracker_dir, dict(lengths))

    try:
        reference = theirs()  # warm-up
    except ModuleNotFoundError:
        note = "trackeval not installed (pip install --no-deps trackeval==1.3.0)"
        ours_s = statistics.median(_seconds(ours) for _ in range(repeats))
        return out | {"ours_s": ours_s, "trackeval_s": None, "note": note}
    expected = summarize_trackeval(reference["COMBINED_SEQ"])
    same = expected == {k: result.combined[k] for k in expected}
    ours_s, theirs_s = [], []
    for _ in range(repeats):
        ours_s.append(_seconds(ours))
        theirs_s.append(_seconds(theirs))
    out["ours_s"] = statistics.median(ours_s)
    out["trackeval_s"] = statistics.median(theirs_s)
    out["speedup"] = statistics.median(t / o for t, o in zip(theirs_s, ours_s, strict=True))
    out["same_numbers"] = bool(same)
    return out


def format_bench(result: dict) -> str:
    lines = [result["task"],
             f"  sequences: {result['sequences']}, median of {result['repeats']} alternating runs"]
    lines.append(f"  ours:      {result['ours_s']:.3f} s")
    if result.get("trackeval_s"):
        lines.append(f"  TrackEval: {result['trackeval_s']:.3f} s")
        same = result["same_numbers"]
        lines.append(f"  speed-up:  {result['speedup']:.1f}x, same numbers: {same}")
    else:
        lines.append(f"  TrackEval: {result.get('note')}")
    return "\n".join(lines)
