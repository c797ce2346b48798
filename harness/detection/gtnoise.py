"""`gt-noise`: detections simulated from ground truth, for datasets without images or detections
(TRAF), and for controlled experiments (how a tracker degrades with detector quality).

Only the gt boxes that count (conf != 0; MOT17's ignored rows and distractors are neither
detected nor occluders) are used. Per frame:

- **Occlusion.** Scenes are seen from the front and above, so a box whose bottom edge (y + h) is
  lower in the image is closer to the camera and in front. A box's occlusion is the fraction of
  its area covered by the boxes in front of it. The union of those boxes is approximated by the
  sum of the pairwise intersections, capped: occlusion = min(1, sum_j inter(i, j) / area(i)) over
  j in front of i (an overestimate where occluders overlap each other). Computed per frame as a
  vectorised pairwise intersection matrix.
- **Misses.** Each box is missed with probability
  base_miss + occlusion_miss * occlusion^2 + small_miss * (h < small_height), clipped to [0, 1].
- **Localisation.** Kept boxes get Gaussian jitter, sigma = jitter * (w, h, w, h) on (x, y, w,
  h); widths and heights are kept >= 1 px.
- **False positives.** Poisson(fp_per_frame) per frame, over every frame of the sequence. A false
  box takes the size (and class) of a random gt box of the frame and sits near another random
  one, shifted by 1 to 3 box sizes in a uniformly random direction. In frames without gt it
  takes the size of a random gt box of the sequence (1/20 x 1/10 of the frame without any) and
  a uniform position (over the frame, or the gt's extent where the frame size is unknown).
  False boxes are kept inside the frame where its size is known.
- **Scores.** True detections: Beta(tp_score_a, tp_score_b) (default Beta(5, 1.5), mean 0.77)
  times (1 - occlusion_score * occlusion); false positives: Beta(fp_score_a, fp_score_b)
  (default Beta(1.5, 4), mean 0.27). Detections are listed by frame, then by descending score.
- **Classes.** MOT17's 9-column gt: MOT class 1 (pedestrian) -> COCO 1 (person); every other
  class, and gt without classes (TRAF, MOT15), -> -1. Synthetic scenes (benchmark SYNTH) carry
  agent types, mapped to the COCO classes of those agents (`SYNTH_TO_COCO`).

Presets (`PRESETS`; `preset=` picks one, any parameter given explicitly overrides it):
- `maskrcnn-like`: base_miss 0.05, occlusion_miss 0.6, small_miss 0.2 below 20 px, jitter 0.04,
  0.5 false positives a frame. Roughly what a COCO-trained Mask/Faster R-CNN gives on dense
  street scenes at its usual 0.5 score threshold: about 95% recall on unoccluded, medium-to-large
  objects, recall falling steeply once more than half a box is hidden (miss probability 0.2 at
  half hidden, 0.39 at three quarters), weak on objects of a few tens of pixels (COCO AP_small
  is about half of AP_large for an R50-FPN), boxes within a few percent of the object's size
  (jitter 0.04 gives a mean IoU with the gt of 0.86), and a false alarm every other frame at
  that threshold, most of them low-scored.
- `clean`: no misses, jitter 0.01 (mean IoU 0.96), no false positives: tests a tracker's
  association alone.
- `noisy`: base_miss 0.15, occlusion_miss 0.8, small_miss 0.35 below 30 px, jitter 0.08 (mean
  IoU 0.74), 2 false positives a frame, true scores Beta(3, 2): an older or smaller detector
  (HOG/DPM class).

The random numbers are seeded by (seed, zlib.crc32 of the sequence name), one independent stream
per part (misses, jitter, scores, false positives): the same inputs give the same detections,
bit for bit, and changing e.g. `fp_per_frame` leaves the true detections as they were.

`fingerprint()` holds the preset, the seed and every parameter as resolved (preset expanded,
overrides applied). `input_fingerprint(seq)` is the sha256 of the sequence name, its length and
frame size (false positives depend on them) and its gt arrays. `describe()` is a one-line
caption for tables ("gt-noise maskrcnn-like seed 0", overrides appended).
"""

from __future__ import annotations

import hashlib
import zlib

import numpy as np

from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.sequence import Sequence
from roadtrack.harness.detection.base import Detector

PRESETS: dict[str, dict[str, float]] = {
    "maskrcnn-like": {
        "base_miss": 0.05, "occlusion_miss": 0.6, "small_miss": 0.2, "small_height": 20.0,
        "jitter": 0.04, "fp_per_frame": 0.5, "tp_score_a": 5.0, "tp_score_b": 1.5,
        "fp_score_a": 1.5, "fp_score_b": 4.0, "occlusion_score": 0.5,
    },
    "clean": {
        "base_miss": 0.0, "occlusion_miss": 0.0, "small_miss": 0.0, "small_height": 20.0,
        "jitter": 0.01, "fp_per_frame": 0.0, "tp_score_a": 5.0, "tp_score_b": 1.5,
        "fp_score_a": 1.5, "fp_score_b": 4.0, "occlusion_score": 0.5,
    },
    "noisy": {
        "base_miss": 0.15, "occlusion_miss": 0.8, "small_miss": 0.35, "small_height": 30.0,
        "jitter": 0.08, "fp_per_frame": 2.0, "tp_score_a": 3.0, "tp_score_b": 2.0,
        "fp_score_a": 1.5, "fp_score_b": 4.0, "occlusion_score": 0.5,
    },
}
PARAMS = tuple(PRESETS["maskrcnn-like"])
PROBABILITIES = ("base_miss", "occlusion_miss", "small_miss", "occlusion_score")
MOT_TO_COCO = {1: 1}  # MOT17 pedestrian -> COCO person; everything else -1
# Synthetic scenes (datasets/synth) label gt with agent types: pedestrian, bicycle,
# two-wheeler, car, bus/truck -> COCO person, bicycle, motorcycle, car, bus; the three-wheeler
# (auto-rickshaw) has no COCO class, as a COCO-trained detector would not name it either.
SYNTH_TO_COCO = {1: 1, 2: 2, 3: 4, 5: 3, 6: 6}
CLASS_MAPS = {"SYNTH": SYNTH_TO_COCO}  # by benchmark; others: MOT_TO_COCO


def occlusion(xywh: np.ndarray) -> np.ndarray:
    """Per box of one frame: the fraction of its area covered by the boxes in front of it
    (bottom edge lower in the image), min(1, sum of pairwise intersections / area)."""
    x1, y1 = xywh[:, 0], xywh[:, 1]
    x2, y2 = x1 + xywh[:, 2], y1 + xywh[:, 3]
    iw = np.clip(np.minimum(x2[:, None], x2[None]) - np.maximum(x1[:, None], x1[None]), 0, None)
    ih = np.clip(np.minimum(y2[:, None], y2[None]) - np.maximum(y1[:, None], y1[None]), 0, None)
    in_front = y2[None, :] > y2[:, None]  # [i, j]: j is in front of i
    covered = (iw * ih * in_front).sum(axis=1)
    area = np.maximum(xywh[:, 2] * xywh[:, 3], 1e-9)
    return np.minimum(1.0, covered / area)


def map_classes(cls: np.ndarray, mapping: dict[int, int] | None = None) -> np.ndarray:
    """gt classes -> the COCO ids a detector would give (MOT's by default), else -1."""
    out = np.full(len(cls), -1, np.int64)
    for gt_class, coco in (MOT_TO_COCO if mapping is None else mapping).items():
        out[cls == gt_class] = coco
    return out


class GTNoise(Detector):
    name = "gt-noise"
    needs_images = False

    def __init__(self, preset: str = "maskrcnn-like", seed: int = 0,
                 base_miss: float | None = None, occlusion_miss: float | None = None,
                 small_miss: float | None = None, small_height: float | None = None,
                 jitter: float | None = None, fp_per_frame: float | None = None,
                 tp_score_a: float | None = None, tp_score_b: float | None = None,
                 fp_score_a: float | None = None, fp_score_b: float | None = None,
                 occlusion_score: float | None = None) -> None:
        if preset not in PRESETS:
            raise ValueError(f"unknown gt-noise preset {preset!r}; known: "
                             f"{', '.join(sorted(PRESETS))}")
        if isinstance(seed, bool) or int(seed) != seed:
            raise ValueError(f"seed must be an integer, got {seed!r}")
        self.preset = preset
        self.seed = int(seed)
        given = {"base_miss": base_miss, "occlusion_miss": occlusion_miss,
                 "small_miss": small_miss, "small_height": small_height, "jitter": jitter,
                 "fp_per_frame": fp_per_frame, "tp_score_a": tp_score_a,
                 "tp_score_b": tp_score_b, "fp_score_a": fp_score_a, "fp_score_b": fp_score_b,
                 "occlusion_score": occlusion_score}
        for name in PARAMS:
            value = PRESETS[preset][name] if given[name] is None else given[name]
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise ValueError(f"gt-noise {name} must be a number, got {value!r}") from None
            if not np.isfinite(value) or value < 0:
                raise ValueError(f"gt-noise {name} must be a finite number >= 0, got {value!r}")
            if name in PROBABILITIES and value > 1:
                raise ValueError(f"gt-noise {name} must be in [0, 1], got {value!r}")
            if name.endswith(("_score_a", "_score_b")) and value == 0:
                raise ValueError(f"gt-noise {name} (a Beta parameter) must be > 0")
            setattr(self, name, value)

    def params(self) -> dict[str, float]:
        return {name: getattr(self, name) for name in PARAMS}

    def describe(self) -> str:
        preset = PRESETS[self.preset]
        changed = [f"{n} {v:g}" for n, v in self.params().items() if v != preset[n]]
        extra = f" ({', '.join(changed)})" if changed else ""
        return f"{self.name} {self.preset} seed {self.seed}{extra}"

    def input_fingerprint(self, seq: Sequence) -> str:
        """sha256 of the name, length, frame size and gt arrays (what the output depends on)."""
        if seq.gt is None:
            raise ValueError(f"{seq.name}: {self.name} needs ground truth, and it has none")
        digest = hashlib.sha256()
        info = seq.info
        digest.update(f"{seq.benchmark}\0{seq.name}\0{info.length}\0{info.width}\0"
                      f"{info.height}\0".encode())
        gt = seq.gt
        for array in (gt.frame, gt.id, gt.xywh, gt.conf, gt.cls):
            array = np.ascontiguousarray(array)
            digest.update(f"{array.dtype.str}{array.shape}".encode())
            digest.update(array.tobytes())
        return digest.hexdigest()

    def detect_sequence(self, seq: Sequence) -> Boxes:
        if seq.gt is None:
            raise ValueError(f"{seq.name}: {self.name} needs ground truth, and it has none")
        length = max(int(seq.info.length or 0), int(seq.gt.frame.max(initial=0)))
        return self.simulate(seq.gt, seq.name, length, seq.info.width, seq.info.height,
                             CLASS_MAPS.get(seq.benchmark.upper()))

    def simulate(self, gt: Boxes, name: str, length: int, width: int = 0,
                 height: int = 0, classes: dict[int, int] | None = None) -> Boxes:
        """Detections for gt boxes of frames 1..length in a width x height frame (0: unknown)."""
        streams = np.random.SeedSequence([self.seed, zlib.crc32(name.encode())]).spawn(4)
        miss_rng, jitter_rng, score_rng, fp_rng = (np.random.default_rng(s) for s in streams)

        gt = gt.select(np.trunc(gt.conf) != 0)
        xywh = np.asarray(gt.xywh, np.float64)
        n = len(gt)
        occ = np.zeros(n)
        offsets = np.searchsorted(gt.frame, np.arange(length + 2), side="left")
        for f in np.unique(gt.frame):
            a, b = offsets[f], offsets[f + 1]
            occ[a:b] = occlusion(xywh[a:b])

        p_miss = (self.base_miss + self.occlusion_miss * occ ** 2
                  + self.small_miss * (xywh[:, 3] < self.small_height))
        kept = miss_rng.random(n) >= np.clip(p_miss, 0.0, 1.0)
        tp = xywh[kept].copy()
        size = np.column_stack([tp[:, 2], tp[:, 3], tp[:, 2], tp[:, 3]])
        tp += jitter_rng.normal(0.0, 1.0, tp.shape) * self.jitter * size
        tp[:, 2:] = np.maximum(tp[:, 2:], 1.0)
        tp_scores = (score_rng.beta(self.tp_score_a, self.tp_score_b, len(tp))
                     * (1.0 - self.occlusion_score * occ[kept]))

        fp_frames, fp_xywh, fp_cls = self._false_positives(fp_rng, gt, offsets, length,
                                                           width, height, classes)
        fp_scores = score_rng.beta(self.fp_score_a, self.fp_score_b, len(fp_frames))

        frames = np.concatenate([gt.frame[kept], fp_frames]).astype(np.int64)
        scores = np.concatenate([tp_scores, fp_scores])
        order = np.lexsort((-scores, frames))
        return Boxes(
            frame=frames[order], id=np.full(len(frames), -1, np.int64),
            xywh=np.vstack([tp, fp_xywh])[order], conf=scores[order],
            cls=np.concatenate([map_classes(gt.cls[kept], classes), fp_cls])[order],
        )

    def _false_positives(self, rng: np.random.Generator, gt: Boxes, offsets: np.ndarray,
                         length: int, width: int, height: int,
                         classes: dict[int, int] | None = None
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        counts = rng.poisson(self.fp_per_frame, length) if length else np.zeros(0, np.int64)
        frames = np.repeat(np.arange(1, length + 1), counts).astype(np.int64)
        k, n = len(frames), len(gt)
        if k == 0:
            return frames, np.zeros((0, 4)), np.zeros(0, np.int64)
        known = bool(width and height and width > 0 and height > 0)
        if known:
            span = np.array([width, height], np.float64)
        elif n:
            span = np.maximum((gt.xywh[:, :2] + gt.xywh[:, 2:4]).max(axis=0), 1.0)
        else:
            span = np.array([640.0, 480.0])
        first, count = offsets[frames], offsets[frames + 1] - offsets[frames]
        has_gt = count > 0
        pick = rng.random((k, 2))
        angle = rng.uniform(0.0, 2 * np.pi, k)
        distance = rng.uniform(1.0, 3.0, k)
        uniform = rng.random((k, 2)) * span
        if n:
            # Size and class from a random gt box of the frame (else of the sequence), position
            # near another random gt box of the frame (else uniform).
            source = np.where(has_gt, first + (pick[:, 0] * count).astype(np.int64),
                              (pick[:, 0] * n).astype(np.int64))
            source = np.minimum(source, n - 1)
            anchor = np.minimum(first + (pick[:, 1] * count).astype(np.int64), n - 1)
            wh = gt.xywh[source, 2:4].astype(np.float64)
            cls = map_classes(gt.cls[source], classes)
            anchor_wh = gt.xywh[anchor, 2:4]
            shift = np.column_stack([np.cos(angle), np.sin(angle)]) * distance[:, None] * anchor_wh
            near = gt.xywh[anchor, :2] + anchor_wh / 2 + shift
            centre = np.where(has_gt[:, None], near, uniform)
        else:
            wh = np.tile(span / [20.0, 10.0], (k, 1))
            cls = np.full(k, -1, np.int64)
            centre = uniform
        xy = centre - wh / 2
        if known:
            xy = np.clip(xy, 0.0, np.maximum(span - wh, 0.0))
        return frames, np.column_stack([xy, wh]), cls
