"""Validation helpers every config section shares: each error names the file, key and line."""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import fields
from pathlib import Path
from typing import Any

import yaml

from roadtrack.datasets.yamlkeys import KeyedError
from roadtrack.trackers.tracker import TrackerConfig

TRACKER_KEYS = {f.name for f in fields(TrackerConfig)}


class ConfigError(KeyedError):
    """A bad value under a dotted `key`; `load_config` adds the key's line in the file."""


class DuplicateKeyError(yaml.YAMLError):
    """A mapping that gives one key twice, with the 1-based lines of both."""

    def __init__(self, key: Any, first: int, second: int) -> None:
        super().__init__(f"duplicate key {key!r} (lines {first} and {second})")
        self.key, self.first, self.second = key, first, second


class UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that refuses a key given twice in one mapping. Plain YAML keeps the last
    one silently, so an experiment or a parameter defined twice would drop the other."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: dict[Any, int] = {}
        for key_node, _ in node.value:  # before merges (<<) are flattened: those may override
            if not isinstance(key_node, yaml.ScalarNode) or key_node.tag.endswith(":merge"):
                continue
            key = self.construct_object(key_node)
            line = key_node.start_mark.line + 1
            try:
                if key in seen:
                    raise DuplicateKeyError(key, seen[key], line)
            except TypeError:  # unhashable: the base constructor says so
                continue
            seen[key] = line
        return super().construct_mapping(node, deep=deep)


def duplicate_key_name(lines: dict[str, int], error: DuplicateKeyError) -> str:
    """The dotted name of the duplicated key (`experiments.e`), found by its first line."""
    for dotted, line in lines.items():
        if line == error.first and dotted.rpartition(".")[2] == str(error.key):
            return dotted
    return str(error.key)


def expect(path: Path, key: str, value: Any, types: tuple[type, ...], what: str) -> Any:
    """`value` if it is one of `types` (a bool is never a number), else a ConfigError."""
    if not isinstance(value, types) or (isinstance(value, bool) and bool not in types):
        raise ConfigError(path, f"{key}: expected {what}, found {type(value).__name__} {value!r}",
                          key)
    return value


def no_unknown(path: Path, section: str, keys: set, known: set[str]) -> None:
    """Unknown keys are errors, never ignored: a typo would silently run the defaults."""
    extra = sorted(str(k) for k in keys - known)
    if extra:
        where = f" in {section}" if section else ""
        raise ConfigError(path, f"unknown key {extra[0]!r}{where}; known: "
                                f"{', '.join(sorted(known))}",
                          f"{section}.{extra[0]}" if section else extra[0])


def grid_keys(values: dict[str, Any]) -> list[str]:
    """The keys whose value is a list: a parameter grid."""
    return sorted(k for k, v in values.items() if isinstance(v, list))


def grid_points(values: dict[str, Any]) -> list[dict[str, Any]]:
    """The cartesian product of the lists among `values`, the other values fixed."""
    keys = grid_keys(values)
    fixed = {k: v for k, v in values.items() if k not in keys}
    return [{**fixed, **dict(zip(keys, combo, strict=True))}
            for combo in itertools.product(*(values[k] for k in keys))]


def check_grid(path: Path, key: str, values: dict[str, Any], build: Callable[..., Any]) -> None:
    """Every grid point must build: a wrong value fails when the config loads, not mid-run."""
    for k, v in values.items():
        if isinstance(v, list) and not v:
            raise ConfigError(path, f"{key}.{k}: an empty grid", f"{key}.{k}")
    for point in grid_points(values):
        try:
            build(**point)
        except (TypeError, ValueError) as exc:
            # A ParamError names its parameter: point at that key's line, not the section's.
            param = getattr(exc, "param", None)
            where = f"{key}.{param}" if param in values else key
            raise ConfigError(path, f"{key}: {exc}", where) from None


def tracker_section(path: Path, where: str, value: Any) -> dict[str, Any]:
    """TrackerConfig fields (a list is a grid), checked by building every point."""
    expect(path, where, value, (dict,), "a mapping of tracker parameters")
    no_unknown(path, where, set(value), TRACKER_KEYS)
    check_grid(path, where, value, TrackerConfig)
    return dict(value)
