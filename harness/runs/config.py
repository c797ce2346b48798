"""The harness config file (YAML): where the data is, and how each dataset is tracked.

```yaml
data_root: ../data            # relative to this file; --data-root and $ROADTRACK_DATA win
cache_dir: ../results/cache   # detection/feature cache; --cache-dir and $ROADTRACK_CACHE win
tracker: {max_age: 120}       # TrackerConfig fields for every dataset
motion:
  simcai: {tau: 10}           # constructor parameters of a motion model
datasets:
  traf: {fps: 30}
  mot17: {detections: public, min_score: 0.1, tracker: {high_score: 0.5}}
  mycam:                      # a dataset of one's own, described inline (docs/datasets.md)
    description: {classes: [{id: 1, name: car, agent: car}]}
```
Unknown keys and wrong types are errors naming the file and the key, never ignored. What is
not set falls back to the built-in thresholds below, then to `TrackerConfig`'s defaults.

Several files (`--config main.yaml --config fragment.yaml`) merge in order, later files
winning key by key (`merge_configs`): a *fragment* such as `motion: {simcai: {tau: 7}}`
changes what it names and nothing else. Each file is checked on its own, its errors naming
it and its line; a fragment's tables may name experiments of the files before it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from roadtrack.datasets import registry
from roadtrack.datasets.described import DescriptionError, parse_description
from roadtrack.datasets.registry import dataset_names
from roadtrack.datasets.textio import DataError
from roadtrack.datasets.yamlkeys import key_lines, line_of
from roadtrack.harness.runs.experiments import Experiment, parse_experiments, parse_tables
from roadtrack.harness.runs.schema import (
    ConfigError,
    DuplicateKeyError,
    UniqueKeyLoader,
    check_grid,
    duplicate_key_name,
    expect,
    no_unknown,
    tracker_section,
)
from roadtrack.trackers.motion import MOTION_MODELS, get_motion_model

# Detector score scales differ, so do the thresholds: MOT15's public ACF scores run -1 to 85
# (median 34); MOT17's FRCNN scores, MOT15's det_frcnn.txt and the simulated detections run
# 0-1. Tuned on the train sequences (closing note of issue 3): measured choices, not the paper's.
UNIT_SCORES = {"n_init": 1, "high_score": 0.5, "birth_score": 0.85}
ACF_SCORES = {"n_init": 3, "high_score": 9.0, "birth_score": 17.0}
# The protocol of the peer figures: MOT15 ACF "score > 0", MOT16/17/20 FRCNN "score > 0.1".
# min_score keeps scores >= it, so the bound is the next float above.
_ABOVE = float(np.nextafter(0.0, 1.0))
_ABOVE_TENTH = float(np.nextafter(0.1, 1.0))
MIN_SCORE = {"mot15": _ABOVE, "mot16": _ABOVE_TENTH, "mot17": _ABOVE_TENTH, "mot20": _ABOVE_TENTH}


def builtin_tracker_defaults(dataset: str, detections: str | None) -> dict[str, Any]:
    """Thresholds for the detector's score scale: ACF for MOT15's own det.txt, else 0-1."""
    acf = dataset.lower() == "mot15" and (detections or "public") in ("public", "public:det.txt")
    return dict(ACF_SCORES if acf else UNIT_SCORES)


DATASET_KEYS = {"fps", "detections", "min_score", "tracker", "description"}


@dataclass(frozen=True)
class DatasetOptions:
    fps: float | None = None  # frame rate where the files carry none (TRAF: 30 by default)
    detections: str | None = None  # public[:FILE] or gt-noise
    min_score: float | None = None
    tracker: dict[str, Any] = field(default_factory=dict)
    # A dataset of one's own described inline (datasets.described.Description), else None.
    description: Any = None


@dataclass(frozen=True)
class Config:
    data_root: str | None = None
    cache_dir: str | None = None
    datasets: dict[str, DatasetOptions] = field(default_factory=dict)
    tracker: dict[str, Any] = field(default_factory=dict)
    motion: dict[str, dict[str, Any]] = field(default_factory=dict)
    experiments: dict[str, Experiment] = field(default_factory=dict)
    tables: dict[int, tuple[str, ...]] = field(default_factory=dict)
    path: str | None = None  # the (first) file it came from: names the run folder
    paths: tuple[str, ...] = ()  # every file merged into it, in order
    tuned: dict[str, Any] | None = None  # a `harness tune` fragment's record of its fit

    def options(self, dataset: str) -> DatasetOptions:
        return self.datasets.get(dataset.lower(), DatasetOptions())

    def fps(self, dataset: str) -> float | None:
        return self.options(dataset).fps

    def min_score(self, dataset: str) -> float | None:
        own = self.options(dataset).min_score
        return own if own is not None else MIN_SCORE.get(dataset.lower())

    def tracker_params(self, dataset: str, detections: str | None = None) -> dict[str, Any]:
        """Built-in defaults < config `tracker` < config `datasets.<name>.tracker`."""
        base = builtin_tracker_defaults(dataset, detections or self.options(dataset).detections)
        return {**base, **self.tracker, **self.options(dataset).tracker}

    def motion_params(self, motion: str) -> dict[str, Any]:
        return dict(self.motion.get(motion.lower(), {}))


def _description(path: Path, name: str, value: Any) -> Any:
    """`datasets.<name>.description`: a dataset of one's own, registered under `name` so
    experiments and `--dataset` find it; its errors name the key inside it."""
    where = f"datasets.{name}.description"
    try:
        desc = parse_description(value, path, prefix=f"{where}.", name=name.lower(),
                                 kind="config")
        registry.register_description(desc)
    except DescriptionError as exc:
        raise ConfigError(path, exc.reason, exc.key) from None
    except DataError as exc:  # its benchmark is another described dataset's
        raise ConfigError(path, f"{where}: {exc.reason}", where) from None
    return desc


def _dataset_section(path: Path, name: str, options: Any) -> DatasetOptions:
    where = f"datasets.{name}"
    expect(path, where, options, (dict,), "a mapping")
    no_unknown(path, where, set(options), DATASET_KEYS)
    description = None
    if "description" in options:
        description = _description(path, name, options["description"])
    fps = options.get("fps")
    if fps is not None:
        expect(path, f"{where}.fps", fps, (int, float), "a number")
        if not 0 < fps < math.inf:  # NaN fails too
            raise ConfigError(path, f"{where}.fps: must be a finite number > 0, found {fps}",
                              f"{where}.fps")
    min_score = options.get("min_score")
    if min_score is not None:
        expect(path, f"{where}.min_score", min_score, (int, float), "a number")
        if math.isnan(min_score):  # every comparison with NaN is false: no detection kept
            raise ConfigError(path, f"{where}.min_score: must be a number, found NaN",
                              f"{where}.min_score")
    detections = options.get("detections")
    if detections is not None:
        expect(path, f"{where}.detections", detections, (str,), "public[:FILE] or gt-noise")
    tracker = tracker_section(path, f"{where}.tracker", options.get("tracker") or {})
    return DatasetOptions(
        None if fps is None else float(fps), detections,
        None if min_score is None else float(min_score), tracker, description,
    )


TOP_KEYS = {"data_root", "cache_dir", "datasets", "tracker", "motion", "experiments", "tables",
            "tuned"}

# What a `harness tune` fragment records of its fit (`tuned:`), so a table can say which
# sequences its parameters were fitted on: key -> (types, what).
TUNED_KEYS: dict[str, tuple[tuple[type, ...], str]] = {
    "motion": ((str,), "a motion model name"), "dataset": ((str,), "a dataset name"),
    "split": ((str,), "train or test"), "objective": ((str,), "an objective"),
    "train_sequences": ((list,), "a list of sequence names"),
    "test_sequences": ((list,), "a list of sequence names"),
    "trials": ((int,), "a whole number"), "seed": ((int,), "a whole number"),
    "value": ((int, float), "a number"), "command": ((str,), "text"), "date": ((str,), "text"),
}


def _tuned_section(path: Path, value: Any) -> dict[str, Any] | None:
    if value is None:
        return None
    expect(path, "tuned", value, (dict,), "a mapping (what harness tune fitted)")
    no_unknown(path, "tuned", set(value), set(TUNED_KEYS))
    for key in ("motion", "dataset", "train_sequences"):
        if key not in value:
            raise ConfigError(path, f"tuned: {key!r} is required", "tuned")
    for key, item in value.items():
        types, what = TUNED_KEYS[key]
        expect(path, f"tuned.{key}", item, types, what)
        if isinstance(item, list):
            for i, name in enumerate(item):
                expect(path, f"tuned.{key}.{i}", name, (str,), "a sequence name")
    return dict(value)


def _check_described(path: Path, experiments: Any) -> None:
    """An experiment's dataset described by a dataset.yaml that cannot be read: that file's
    error (its line), not "unknown dataset"."""
    for name, section in (experiments.items() if isinstance(experiments, dict) else ()):
        dataset = section.get("dataset") if isinstance(section, dict) else None
        if not isinstance(dataset, str) or dataset.lower() in dataset_names():
            continue
        try:
            registry.get_dataset(dataset)
        except DataError as exc:
            raise ConfigError(path, f"experiments.{name}.dataset: {exc}",
                              f"experiments.{name}.dataset") from None
        except ValueError:
            continue  # unknown: the experiment's own check says so, listing the known


ConfigPaths = str | Path | Sequence[str | Path] | None


def load_config(paths: ConfigPaths) -> Config:
    """Read and validate a config file, or several merged in order (later files win key by
    key, `merge_configs`); None or an empty list gives the defaults. Errors name the file
    and the key's line."""
    if paths is None or isinstance(paths, (str, Path)):
        paths = [] if paths is None else [paths]
    config = Config()
    for path in paths:
        config = merge_configs([config, _load_file(Path(path), config)])
    return config


def config_names(paths: ConfigPaths) -> str:
    """How messages name the config files given: `a.yaml + b.yaml`."""
    if paths is None or isinstance(paths, (str, Path)):
        return str(paths) if paths is not None else "no --config"
    return " + ".join(map(str, paths)) or "no --config"


def _load_file(path: Path, before: Config) -> Config:
    """One file, checked on its own; `before` (the files merged ahead of it) only lends its
    experiments to this file's tables and its datasets' `detections` to its experiments."""
    if not path.is_file():
        raise DataError(path, "config file not found")
    text = path.read_text(encoding="utf-8")
    try:
        data = yaml.load(text, Loader=UniqueKeyLoader) or {}  # a SafeLoader
    except DuplicateKeyError as exc:
        name = duplicate_key_name(key_lines(text), exc)
        raise DataError(path, f"duplicate key {name!r} (lines {exc.first} and {exc.second}): "
                              "YAML would silently keep only the later one", exc.second) from None
    except yaml.YAMLError as exc:
        line = getattr(getattr(exc, "problem_mark", None), "line", None)
        where = None if line is None else line + 1
        raise DataError(path, f"not valid YAML: {exc}", where) from None
    try:
        return _parse(path, data, before)
    except ConfigError as exc:
        raise DataError(path, exc.reason, line_of(key_lines(text), exc.key)) from None


def _merged_options(a: DatasetOptions, b: DatasetOptions) -> DatasetOptions:
    return DatasetOptions(
        b.fps if b.fps is not None else a.fps,
        b.detections if b.detections is not None else a.detections,
        b.min_score if b.min_score is not None else a.min_score,
        {**a.tracker, **b.tracker},
        b.description if b.description is not None else a.description,
    )


def merge_configs(configs: Sequence[Config]) -> Config:
    """Configs merged in order, later ones winning: `data_root`, `cache_dir` and each
    dataset's `fps`, `detections`, `min_score` where set; `tracker`, each dataset's `tracker`
    and each motion model's parameters key by key; an experiment of the same name replaced
    whole; tables by number. `path` stays the first's (it names the run folder), `paths`
    lists them all. Every table must still name experiments that exist."""
    if not configs:
        return Config()
    out = configs[0]
    for c in configs[1:]:
        datasets = dict(out.datasets)
        for name, options in c.datasets.items():
            datasets[name] = _merged_options(datasets.get(name, DatasetOptions()), options)
        motion = {m: dict(p) for m, p in out.motion.items()}
        for model, params in c.motion.items():
            motion[model] = {**motion.get(model, {}), **params}
        out = Config(
            data_root=c.data_root if c.data_root is not None else out.data_root,
            cache_dir=c.cache_dir if c.cache_dir is not None else out.cache_dir,
            datasets=datasets, tracker={**out.tracker, **c.tracker}, motion=motion,
            experiments={**out.experiments, **c.experiments},
            tables={**out.tables, **c.tables},
            path=out.path if out.path is not None else c.path,
            paths=(*out.paths, *c.paths),
            tuned=c.tuned if c.tuned is not None else out.tuned,
        )
    for number, names in out.tables.items():
        missing = [n for n in names if n not in out.experiments]
        if missing:
            raise ConfigError(config_names(out.paths), f"tables.{number}.experiments: no "
                              f"experiment {missing[0]!r} in the merged config; defined: "
                              f"{', '.join(out.experiments) or 'none'}",
                              f"tables.{number}.experiments")
    return out


def _parse(path: Path, data: Any, before: Config) -> Config:
    expect(path, "top level", data, (dict,), "a mapping")
    no_unknown(path, "", set(data), TOP_KEYS)
    root = data.get("data_root")
    if root is not None:
        expect(path, "data_root", root, (str,), "a folder path")
    cache_dir = data.get("cache_dir")
    if cache_dir is not None:
        expect(path, "cache_dir", cache_dir, (str,), "a folder path")
        if not Path(cache_dir).is_absolute():
            cache_dir = str((path.parent / cache_dir).resolve())
    if root is not None and not Path(root).is_absolute():
        root = str((path.parent / root).resolve())  # relative to the config file
    # Datasets described under the data root this config reads (unless --data-root names
    # another: the command discovers that one first), so `dataset: <name>` is known.
    registry.discover(registry.resolve_data_root(None, root, must_exist=False))
    datasets: dict[str, DatasetOptions] = {}
    sections = expect(path, "datasets", data.get("datasets") or {}, (dict,),
                       "a mapping of dataset name to options")
    for name, options in sections.items():
        described = isinstance(options, dict) and "description" in options
        if str(name).lower() not in dataset_names() and not described:
            raise ConfigError(path, f"datasets: unknown dataset {name!r}; known: "
                                    f"{', '.join(dataset_names())} (or describe one of your "
                                    "own: datasets.<name>.description, docs/datasets.md)",
                              f"datasets.{name}")
        datasets[str(name).lower()] = _dataset_section(path, str(name), options)
    _check_described(path, data.get("experiments"))
    tracker = tracker_section(path, "tracker", data.get("tracker") or {})
    motion: dict[str, dict[str, Any]] = {}
    for model, params in (expect(path, "motion", data.get("motion") or {}, (dict,),
                                  "a mapping of motion model to parameters")).items():
        if str(model).lower() not in MOTION_MODELS:
            raise ConfigError(path, f"motion: unknown model {model!r}; known: "
                                    f"{', '.join(sorted(MOTION_MODELS))}", f"motion.{model}")
        expect(path, f"motion.{model}", params, (dict,), "a mapping of parameters")
        check_grid(path, f"motion.{model}", params,
                   lambda model=str(model), **p: get_motion_model(model, **p))
        motion[str(model).lower()] = dict(params)
    merged_datasets = merge_configs([before, Config(datasets=datasets)]).datasets
    experiments = parse_experiments(path, data.get("experiments"),
                                    {k: v.detections for k, v in merged_datasets.items()})
    tables = parse_tables(path, data.get("tables"), {**before.experiments, **experiments})
    return Config(root, cache_dir, datasets, tracker, motion, experiments, tables, str(path),
                  (str(path),), _tuned_section(path, data.get("tuned")))
