"""Per-benchmark evaluation rules: which gt boxes count, which tracker boxes are forgiven.

These follow the MOTChallenge devkit and TrackEval (`MotChallenge2DBox.get_preprocessed_seq_data`):
MOT15 has no classes and only drops gt marked 0 in the conf column; MOT16/17/20 evaluate the
pedestrian class and first remove tracker boxes matched (IoU >= 0.5, Hungarian) to distractor gt.
"""

from __future__ import annotations

from dataclasses import dataclass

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
}


def rules_for(benchmark: str) -> EvalRules:
    try:
        return RULES[benchmark.upper()]
    except KeyError:
        known = ", ".join(RULES)
        raise ValueError(f"unknown benchmark {benchmark!r}; known: {known}") from None
