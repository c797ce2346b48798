"""The harness config file (YAML). This is its foundation: where the data is and per-dataset
overrides; experiments, trackers and tables join it later. Unknown keys and wrong types are
errors that name the file and the key, never silently ignored.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from roadtrack.datasets.registry import dataset_names
from roadtrack.datasets.textio import DataError


@dataclass(frozen=True)
class DatasetOptions:
    fps: float | None = None  # frame rate where the files carry none (TRAF: 30 by default)


@dataclass(frozen=True)
class Config:
    data_root: str | None = None
    datasets: dict[str, DatasetOptions] = field(default_factory=dict)

    def fps(self, dataset: str) -> float | None:
        return self.datasets.get(dataset.lower(), DatasetOptions()).fps


def _expect(path: Path, key: str, value: Any, types: tuple[type, ...], what: str) -> Any:
    if not isinstance(value, types) or isinstance(value, bool):
        raise DataError(path, f"{key}: expected {what}, found {type(value).__name__} {value!r}")
    return value


def _unknown(path: Path, where: str, keys: set[str], known: set[str]) -> None:
    extra = sorted(keys - known)
    if extra:
        raise DataError(path, f"unknown key {where}{extra[0]!r}; known: {', '.join(sorted(known))}")


def load_config(path: str | Path | None) -> Config:
    """Read and validate a config file; None gives the defaults."""
    if path is None:
        return Config()
    path = Path(path)
    if not path.is_file():
        raise DataError(path, "config file not found")
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
    except yaml.YAMLError as exc:
        line = getattr(getattr(exc, "problem_mark", None), "line", None)
        where = None if line is None else line + 1
        raise DataError(path, f"not valid YAML: {exc}", where) from None
    _expect(path, "top level", data, (dict,), "a mapping")
    _unknown(path, "", set(data), {"data_root", "datasets"})
    root = data.get("data_root")
    if root is not None:
        _expect(path, "data_root", root, (str,), "a folder path")
    datasets: dict[str, DatasetOptions] = {}
    for name, options in (_expect(path, "datasets", data.get("datasets") or {}, (dict,),
                                  "a mapping of dataset name to options")).items():
        if str(name).lower() not in dataset_names():
            raise DataError(path, f"datasets: unknown dataset {name!r}; known: "
                                  f"{', '.join(dataset_names())}")
        _expect(path, f"datasets.{name}", options, (dict,), "a mapping")
        _unknown(path, f"in datasets.{name}: ", set(options), {"fps"})
        fps = options.get("fps")
        if fps is not None:
            _expect(path, f"datasets.{name}.fps", fps, (int, float), "a number")
            if fps <= 0:
                raise DataError(path, f"datasets.{name}.fps: must be positive, found {fps}")
        datasets[str(name).lower()] = DatasetOptions(None if fps is None else float(fps))
    if root is not None and not Path(root).is_absolute():
        root = str((path.parent / root).resolve())  # relative to the config file
    return Config(root, datasets)
