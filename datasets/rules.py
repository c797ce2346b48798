"""Per-benchmark evaluation rules: which gt boxes count, which tracker boxes are forgiven.

These follow the MOTChallenge devkit and TrackEval (`MotChallenge2DBox.get_preprocessed_seq_data`):
MOT15 has no classes and only drops gt marked 0 in the conf column; MOT16/17/20 evaluate the
pedestrian class and first remove tracker boxes matched (IoU >= 0.5, Hungarian) to distractor gt.
"""

from __future__ import annotations

from dataclasses import dataclass

from .classes import DETRAC_CLASS_MAP, KITTI_CLASS_MAP, SYNTH_CLASS_MAP, ClassMap

# MOTChallenge class ids (MOT16 paper, Table 2).
MOT_CLASSES = {
    "pedestrian": 1, "person_on_vehicle": 2, "car": 3, "bicycle": 4, "motorbike": 5,
    "non_mot_vehicle": 6, "static_person": 7, "distractor": 8, "occluder": 9,
    "occluder_on_ground": 10, "occluder_full": 11, "reflection": 12, "crowd": 13,
}


@dataclass(frozen=True)
class EvalRules:
    """How a benchmark's gt is filtered before CLEAR / Identity / HOTA are computed."""

    name: str
    eval_classes: tuple[int, ...] | None  # gt classes that are scored; None: every gt box
    distractor_classes: tuple[int, ...] = ()  # tracker boxes matched to these are removed
    drop_zero_marked: bool = True  # gt with conf == 0 is "ignore"

    @property
    def uses_classes(self) -> bool:
        return self.eval_classes is not None


_MOT16_DISTRACTORS = tuple(
    MOT_CLASSES[c] for c in ("person_on_vehicle", "static_person", "distractor", "reflection")
)

RULES: dict[str, EvalRules] = {
    "MOT15": EvalRules("MOT15", None),
    "MOT16": EvalRules("MOT16", (1,), _MOT16_DISTRACTORS),
    "MOT17": EvalRules("MOT17", (1,), _MOT16_DISTRACTORS),
    "MOT20": EvalRules("MOT20", (1,), _MOT16_DISTRACTORS + (MOT_CLASSES["non_mot_vehicle"],)),
    # TRAF gt has no classes and no ignore flags: every annotated agent counts.
    "TRAF": EvalRules("TRAF", None),
    # Synthetic scenes (datasets/synth): every agent type counts; gt of conf 0 (under 10 %
    # visible) is ignored, as everywhere.
    "SYNTH": EvalRules("SYNTH", None),
    # Vehicle benchmarks scored over all classes at once (their class-wise rules are below).
    "KITTI": EvalRules("KITTI", None),
    "DETRAC": EvalRules("DETRAC", None),
}


def rules_for(benchmark: str) -> EvalRules:
    try:
        return RULES[benchmark.upper()]
    except KeyError:
        known = ", ".join(RULES)
        raise ValueError(f"unknown benchmark {benchmark!r}; known: {known}") from None


@dataclass(frozen=True)
class ClasswiseRules:
    """How a dataset with classes is scored class by class (TrackEval's `Kitti2DBox` rules).

    For each scored class c, per frame: gt of c and of c's distractor classes are matched
    (Hungarian, IoU >= 0.5) to tracker boxes of class c; tracker boxes matched to a distractor
    gt box, or to a gt box marked 0 in the conf column (KITTI: occluded > 2 or truncated > 0),
    are removed; unmatched tracker boxes at most `min_height` tall, or more than `ignore_ioa`
    inside one ignored region (intersection over the tracker box's area, TrackEval's rule for
    KITTI's DontCare and, here, DETRAC's ignored regions), are removed; then only gt of c not
    marked 0 is scored.
    """

    name: str
    classes: ClassMap
    min_height: float = 0.0
    ignore_ioa: float = 0.5
    # The detection-averaged combination over the classes is the dataset's main score (its
    # ignored regions count only class-wise). False (SYNTH): the main score stays the
    # class-agnostic one of RULES, and per-class scores come beside it.
    primary: bool = True


# KITTI's minimum height (25 px, unmatched tracker boxes) is TrackEval's Kitti2DBox.min_height.
CLASSWISE_RULES: dict[str, ClasswiseRules] = {
    "SYNTH": ClasswiseRules("SYNTH", SYNTH_CLASS_MAP, primary=False),
    "KITTI": ClasswiseRules("KITTI", KITTI_CLASS_MAP, min_height=25.0),
    "DETRAC": ClasswiseRules("DETRAC", DETRAC_CLASS_MAP),
}


def register_rules(rules: EvalRules) -> None:
    """Add (or, for a re-read dataset description, replace) a benchmark's rules."""
    RULES[rules.name.upper()] = rules


def register_classwise(rules: ClasswiseRules) -> None:
    """Add (or, for a re-read dataset description, replace) a benchmark's class-wise rules."""
    CLASSWISE_RULES[rules.name.upper()] = rules


def classwise_rules_for(benchmark: str) -> ClasswiseRules:
    try:
        return CLASSWISE_RULES[benchmark.upper()]
    except KeyError:
        known = ", ".join(sorted(CLASSWISE_RULES))
        raise ValueError(f"{benchmark!r} has no classes to score class by class; benchmarks "
                         f"with classes: {known}") from None
