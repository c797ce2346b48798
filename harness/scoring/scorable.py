"""Refuse gt that the benchmark's rules empty completely: a score of nothing still looks like one.

MOT16/17/20 score pedestrians only, so vehicle gt (or TRAF exported with class -1) scored as
MOT17 keeps no box and MOTA comes out as -534300 instead of an error. Only the whole input
keeping nothing is refused: an empty sequence among others, or one whose boxes are all ignored,
is legitimate and scored as TrackEval scores it.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.rules import MOT_CLASSES, RULES, EvalRules
from roadtrack.datasets.textio import DataError
from roadtrack.harness.scoring.evaldata import scored_gt

CLASS_NAMES = {number: name for name, number in MOT_CLASSES.items()}
EVERY_CLASS = ("TRAF", "SYNTH")  # heterogeneous traffic: every agent class is scored


def _classes(gts: Sequence[Boxes]) -> str:
    """'3 (car) x 120, 4 (bicycle) x 8' for the classes found in the gt."""
    values, counts = np.unique(np.concatenate([g.cls for g in gts]), return_counts=True)
    named = [
        f"{v} ({CLASS_NAMES.get(int(v), 'none' if v == -1 else 'unknown')}) x {c}"
        for v, c in zip(values, counts, strict=True)
    ]
    return ", ".join(named)


def _keeps(rules: EvalRules) -> str:
    marked = " not marked 0 in the conf column" if rules.drop_zero_marked else ""
    if not rules.uses_classes:
        return f"every gt box{marked}"
    classes = ", ".join(f"{c} ({CLASS_NAMES.get(c, '?')})" for c in rules.eval_classes)
    return f"only class {classes}{marked}"


def _suggestion(rules: EvalRules, gts: Sequence[Boxes]) -> str:
    fitting = [
        name for name, other in RULES.items()
        if name != rules.name and any(scored_gt(g, other).any() for g in gts)
    ]
    every = [name for name in fitting if name in EVERY_CLASS]
    if every:
        return f"use --benchmark {' or '.join(every)}, which score every class"
    if fitting:
        return f"use --benchmark {' or '.join(fitting)}"
    return "every gt box is marked 0 (ignore) in the conf column (7th): check the gt files"


def check_scorable(rules: EvalRules, gts: Sequence[Boxes], where: str | Path) -> None:
    """Raise a DataError if the gt has boxes but `rules` keep none of them, in any sequence."""
    total = sum(len(g) for g in gts)
    if total == 0 or any(scored_gt(g, rules).any() for g in gts):
        return
    raise DataError(
        where,
        f"{rules.name} keeps no gt box here: it scores {_keeps(rules)}, and the gt ({total} "
        f"boxes in {len(gts)} sequences) holds classes {_classes(gts)}; every score would "
        f"count nothing: {_suggestion(rules, gts)}",
    )
