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
- **Classes.** A sequence with a class map (`Sequence.classes`: MOT16/17/20, SYNTH, DETRAC,
  KITTI, a described dataset) keeps its own class ids: detections, and the tracks made of
  them, carry the gt's class, and the tracker's agent types come from the class map
  (`class_map`). Without one (TRAF, MOT15: gt has no classes) the class is -1.

This is the original, memoryless model (misses independent frame to frame, fresh jitter every
frame, no recurring false positives). It is now a special case of the model of noise_model.py
(simulate.py runs both), kept bit for bit so that earlier results stay reproducible. The fitted
presets (`mot17-frcnn`, `mot15-acf`, `paper-traf`, or a file `harness detect fit` wrote) use
the temporal model: docs/detections.md.

Parameter presets (`PRESETS`; `preset=` picks one, any parameter given explicitly overrides it;
on a fitted preset only `jitter` (all four box sigmas) and `fp_per_frame` apply):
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
from dataclasses import replace
from typing import Any

import numpy as np

from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.classes import ClassMap
from roadtrack.datasets.sequence import Sequence
from roadtrack.harness.detection.base import Detector
from roadtrack.harness.detection.noise_model import (
    BetaScores,
    IndependentMisses,
    NoiseModel,
    ScatteredFalsePositives,
)
from roadtrack.harness.detection.presets import (
    MISS_PARAMS,
    PARAMETER_PRESETS,
    PARAMS,
    SCORE_PARAMS,
    load_preset,
    preset_names,
)
from roadtrack.harness.detection.simulate import MOT_TO_COCO, map_classes, occlusion, simulate

PRESETS = PARAMETER_PRESETS
PROBABILITIES = ("base_miss", "occlusion_miss", "small_miss", "occlusion_score")
__all__ = ["GTNoise", "PRESETS", "MOT_TO_COCO", "map_classes", "occlusion", "preset_names"]


def _check(name: str, value: Any) -> float:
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
    return value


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
        if not isinstance(preset, str) or not preset:
            raise ValueError(f"gt-noise preset must be a name or a file, got {preset!r}; "
                             f"known: {', '.join(preset_names())}")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed must be a whole number >= 0, got {seed!r}")
        self.preset = preset
        self.seed = int(seed)
        self.preset_name, model, self.preset_file = load_preset(preset)
        given = {"base_miss": base_miss, "occlusion_miss": occlusion_miss,
                 "small_miss": small_miss, "small_height": small_height, "jitter": jitter,
                 "fp_per_frame": fp_per_frame, "tp_score_a": tp_score_a,
                 "tp_score_b": tp_score_b, "fp_score_a": fp_score_a, "fp_score_b": fp_score_b,
                 "occlusion_score": occlusion_score}
        given = {k: _check(k, v) for k, v in given.items() if v is not None}
        self.overrides = given
        self.model = self._apply(model, given)
        # The original presets keep their flat parameters (captions, fingerprints, cache keys).
        self.flat = preset in PARAMETER_PRESETS
        if self.flat:
            for name in PARAMS:
                setattr(self, name, given.get(name, PARAMETER_PRESETS[preset][name]))

    def _apply(self, model: NoiseModel, given: dict[str, float]) -> NoiseModel:
        misses = {k: v for k, v in given.items() if k in MISS_PARAMS}
        scores = {SCORE_PARAMS[k]: v for k, v in given.items() if k in SCORE_PARAMS}
        if misses and not isinstance(model.misses, IndependentMisses):
            raise ValueError(f"gt-noise {sorted(misses)[0]} applies to the independent-miss "
                             f"presets ({', '.join(PARAMETER_PRESETS)}), not {self.preset!r}")
        if scores and not isinstance(model.scores, BetaScores):
            raise ValueError(f"gt-noise {sorted(given.keys() & SCORE_PARAMS.keys())[0]} "
                             f"applies to Beta scores, and {self.preset!r} has fitted ones")
        if misses:
            model = replace(model, misses=replace(model.misses, **misses))
        if scores:
            model = replace(model, scores=replace(model.scores, **scores))
        if "jitter" in given:
            model = replace(model, box=replace(model.box, sigma=(given["jitter"],) * 4))
        if "fp_per_frame" in given:
            model = replace(model, false_positives=ScatteredFalsePositives(given["fp_per_frame"]))
        return model

    def params(self) -> dict[str, float]:
        """The original presets' flat parameters, as resolved."""
        if not self.flat:
            raise ValueError(f"gt-noise preset {self.preset!r} is a fitted model, not flat "
                             "parameters: see .model")
        return {name: getattr(self, name) for name in PARAMS}

    def fingerprint(self) -> dict[str, Any]:
        if self.flat:  # as before the temporal model existed, so cache entries stay valid
            return {"detector": self.name, "preset": self.preset, "seed": self.seed,
                    **self.params()}
        return {"detector": self.name, "preset": self.preset_name, "seed": self.seed,
                "model": self.model.to_dict()}

    def describe(self) -> str:
        if self.flat:
            preset = PRESETS[self.preset]
            changed = [f"{n} {v:g}" for n, v in self.params().items() if v != preset[n]]
        else:
            changed = [f"{n} {v:g}" for n, v in self.overrides.items()]
        extra = f" ({', '.join(changed)})" if changed else ""
        return f"{self.name} {self.preset_name} seed {self.seed}{extra}"

    def input_fingerprint(self, seq: Sequence) -> str:
        """sha256 of the name, length, frame size and gt arrays (what the output depends on)."""
        if seq.gt is None:
            raise ValueError(f"{seq.name}: {self.name} needs ground truth, and it has none")
        digest = hashlib.sha256()
        info = seq.info
        digest.update(f"{seq.benchmark}\0{seq.name}\0{info.length}\0{info.width}\0"
                      f"{info.height}\0".encode())
        if seq.classes is not None:  # the detections carry the dataset's classes
            digest.update(f"classes {seq.classes.fingerprint()}\0".encode())
        gt = seq.gt
        arrays = (gt.frame, gt.id, gt.xywh, gt.conf, gt.cls)
        if not self.flat:  # the fitted models also read the visibility column
            arrays = (*arrays, gt.vis)
        for array in arrays:
            array = np.ascontiguousarray(array)
            digest.update(f"{array.dtype.str}{array.shape}".encode())
            digest.update(array.tobytes())
        return digest.hexdigest()

    def detect_sequence(self, seq: Sequence) -> Boxes:
        if seq.gt is None:
            raise ValueError(f"{seq.name}: {self.name} needs ground truth, and it has none")
        length = max(int(seq.info.length or 0), int(seq.gt.frame.max(initial=0)))
        return self.simulate(seq.gt, seq.name, length, seq.info.width, seq.info.height,
                             self._classes(seq))

    @staticmethod
    def _classes(seq: Sequence) -> dict[int, int] | None:
        """gt class -> detection class: the dataset's own ids where it has a class map (the
        detections then carry its classes, `class_map`); without one (TRAF, MOT15: no class
        column) MOT's default mapping, which gives -1."""
        if seq.classes is not None:
            return {c.id: c.id for c in seq.classes.classes}
        return None

    def class_map(self, seq: Sequence) -> ClassMap | None:
        return seq.classes

    def simulate(self, gt: Boxes, name: str, length: int, width: int = 0,
                 height: int = 0, classes: dict[int, int] | None = None) -> Boxes:
        """Detections for gt boxes of frames 1..length in a width x height frame (0: unknown)."""
        return simulate(self.model, gt, name, self.seed, length, width, height, classes)



