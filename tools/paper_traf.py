"""Write the `paper-traf` gt-noise preset: the MOT17 FRCNN fit, recalibrated so that its
detection-level statistics on TRAF match what the paper reports for its Mask R-CNN detections.

The paper (Table I) gives, for every tracker on the same detections, FN 15-33 % (mean 29.2 %
over its 18 rows) and MOTP 59-70 (mean 64.5). Taking those as the detections' miss rate and
mean IoU (an estimate: a tracker adds little recall and smooths boxes a little), two scalars
are set by bisection over the six TRAF sequences (seed 0): a shift of the miss chain's three
intercepts (recall -> 1 - 0.292) and a systematic size difference s, boxes (1 - s) times the
gt's about the same centre (mean IoU of the matches -> 0.645). A larger random error cannot
do it: scaling the fitted sigma until the mean IoU is 0.645 leaves at most 51 % of the agents
matched at IoU 0.5 (whatever the miss rate), short of the paper's 71 %, so the paper's boxes
must differ from the TRAF annotation in a consistent way (its detector's box convention).
Everything else (the chain's shape and persistence, the AR(1) correlations, the clutter, the
scores) is the MOT17 FRCNN fit; TRAF has no visibility column and no distractor classes, so
occlusion is geometric.
Run: .venv/bin/python tools/paper_traf.py --data-root ../shared/data
"""

from __future__ import annotations

import argparse
import datetime
import warnings
from dataclasses import replace

from roadtrack.datasets import get_dataset
from roadtrack.harness.detection.noise_model import NoiseModel
from roadtrack.harness.detection.presets import load_preset, write_preset
from roadtrack.harness.detection.simulate import simulate
from roadtrack.harness.detection.statistics import detection_statistics

TARGET_RECALL = 1 - 0.292  # 1 - mean FN(%) of Table I's 18 rows
TARGET_IOU = 0.645  # mean MOTP(%) of Table I's 18 rows / 100


def adjusted(model: NoiseModel, delta: float, shrink: float) -> NoiseModel:
    """The model with `delta` added to the chain's intercepts and boxes `shrink` smaller."""
    def move(m):
        return replace(m, first=(m.first[0] + delta, *m.first[1:]),
                       stay=(m.stay[0] + delta, *m.stay[1:]),
                       recover=(m.recover[0] + delta, *m.recover[1:]))

    bx, by, bw, bh = model.box.bias
    box = replace(model.box, bias=(bx + shrink / 2, by + shrink / 2, bw - shrink, bh - shrink))
    return replace(model, misses=move(model.misses), box=box, distractors=(),
                   distractor_misses=None, visibility="geometric")


def statistics(model: NoiseModel, seqs: list) -> tuple[float, float]:
    """(recall, mean IoU of the matches) pooled over the sequences, seed 0."""
    matched = gt = 0
    iou_sum = 0.0
    for seq in seqs:
        length = int(seq.info.length)
        det = simulate(model, seq.gt, seq.name, 0, length, seq.info.width, seq.info.height)
        s = detection_statistics(seq.gt, det, length, eval_classes=None)
        matched += s["num_matches"]
        gt += s["num_gt"]
        iou_sum += (s["mean_iou"] or 0.0) * s["num_matches"]
    return matched / gt, iou_sum / matched


def bisect(f, lo: float, hi: float, target: float, steps: int = 16) -> float:
    """x in [lo, hi] with f(x) = target, f increasing."""
    for _ in range(steps):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if f(mid) < target else (lo, mid)
    return (lo + hi) / 2


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--data-root", required=True)
    p.add_argument("--out", default="harness/detection/presets/paper-traf.yaml")
    args = p.parse_args()
    warnings.simplefilter("ignore")  # TRAF's inferred seqinfo, said once per sequence
    ds = get_dataset("traf")
    seqs = [ds.load(args.data_root, n, "train", fps=30)
            for n in ds.sequences(args.data_root, "train")]
    _, base, _ = load_preset("mot17-frcnn")
    delta, shrink = 0.0, 0.0
    for _ in range(2):
        delta = bisect(lambda d, k=shrink: statistics(adjusted(base, d, k), seqs)[0], -6, 6,
                       TARGET_RECALL)
        shrink = bisect(lambda k, d=delta: -statistics(adjusted(base, d, k), seqs)[1], 0.0,
                        0.6, -TARGET_IOU)
    model = adjusted(base, delta, shrink)
    recall, iou = statistics(model, seqs)
    provenance = {
        "data": "TRAF gt (6 sequences) and the paper's Table I (published figures, not "
                "measured detections)",
        "detector": "Mask R-CNN as the paper reports it: FN 29.2 %, MOTP 64.5 (means of "
                    "Table I's rows); the model's structure from mot17-frcnn",
        "min_score": None, "sequences": [s.name for s in seqs],
        "command": "python tools/paper_traf.py --data-root DATA",
        "date": datetime.date.today().isoformat(),
    }
    fit = {"intercept_shift": round(delta, 4), "size_shrink": round(shrink, 4),
           "recall": round(recall, 4), "mean_iou": round(iou, 4),
           "targets": {"recall": round(TARGET_RECALL, 4), "mean_iou": TARGET_IOU}}
    write_preset(args.out, "paper-traf", model, provenance, {}, fit,
                 header="gt-noise preset paper-traf: an estimate from published figures "
                        "(tools/paper_traf.py, docs/detections.md)")
    print(f"intercept shift {delta:+.3f}, boxes {shrink:.3f} smaller: recall {recall:.3f} "
          f"(target {TARGET_RECALL:.3f}), mean IoU {iou:.3f} (target {TARGET_IOU})")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
