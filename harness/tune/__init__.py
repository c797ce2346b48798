"""`harness tune`: fit a motion model's (and the tracker's) parameters on train sequences,
report on held-out ones (docs/tuning.md).

    from roadtrack.harness.tune import tune
    result = tune("simcai", "synth", ["sparse-10"], ["urban-30"], "prediction:10", trials=20)

`tune` returns what `<folder>/tune.json` holds; `format_tune(result)` is the table the command
prints. optuna loads when `tune` runs, not on import.
"""

from roadtrack.harness.tune.objectives import (
    Objective,
    PredictionData,
    TrackingData,
    parse_objective,
)
from roadtrack.harness.tune.report import format_tune, fragment_text
from roadtrack.harness.tune.search import DEFAULT_TUNE_DIR, run_study, study_folder, tune
from roadtrack.harness.tune.space import Dimension, search_space, searchable

__all__ = [
    "DEFAULT_TUNE_DIR", "Dimension", "Objective", "PredictionData", "TrackingData",
    "format_tune", "fragment_text", "parse_objective", "run_study", "search_space",
    "searchable", "study_folder", "tune",
]
