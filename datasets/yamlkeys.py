"""Where each key of a YAML text is, so an error can name its line (configs, descriptions).

In datasets/ so that a dataset description (datasets/described.py) and the harness's config
checks (harness/runs/schema.py) share it: datasets never import the harness.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import yaml

from .textio import DataError


class KeyedError(DataError):
    """A bad value under a dotted `key` of a YAML file; the reader adds the key's line
    (`line_of`). Config errors and dataset-description errors are both of this kind."""

    def __init__(self, path: str | Path, message: str, key: str = "") -> None:
        super().__init__(path, message)
        self.key = key

    def __reduce__(self) -> tuple:
        return (type(self), (self.path, self.reason, self.key))


def node_lines(root: yaml.Node | None,
               on_repeat: Callable[[str, int, int], None] | None = None) -> dict[str, int]:
    """Dotted key -> 1-based line of that key (`a.b`) or list item (`a.list.0`) under a
    composed node. A mapping key given twice keeps its first line, after `on_repeat(key,
    first_line, line)` (which may raise) is told."""
    lines: dict[str, int] = {}

    def walk(node: yaml.Node, prefix: str) -> None:
        if isinstance(node, yaml.MappingNode):
            for k, v in node.value:
                key = f"{prefix}{k.value}"
                line = k.start_mark.line + 1
                if key in lines and on_repeat is not None:
                    on_repeat(key, lines[key], line)
                lines.setdefault(key, line)
                walk(v, key + ".")
        elif isinstance(node, yaml.SequenceNode):
            for i, v in enumerate(node.value):
                lines.setdefault(f"{prefix}{i}", v.start_mark.line + 1)
                walk(v, f"{prefix}{i}.")

    if root is not None:
        walk(root, "")
    return lines


def key_lines(text: str) -> dict[str, int]:
    """`node_lines` of a YAML text; empty where it is not valid YAML (its loader says why)."""
    try:
        return node_lines(yaml.compose(text))
    except yaml.YAMLError:
        return {}


def line_of(lines: dict[str, int], key: str) -> int | None:
    """The line of `key`, else of its nearest enclosing key that has one."""
    while key:
        if key in lines:
            return lines[key]
        key = key.rpartition(".")[0]
    return None
