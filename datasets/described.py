"""Bring your own dataset: a MOTChallenge-layout folder and a short YAML description of it.

A user's data, `<root>/<BENCH>/<split>/<SEQ>/{seqinfo.ini, gt/gt.txt, det/det.txt, img1/}`
(only gt/gt.txt required on a train split), becomes a dataset like the built-in ones once
described: beside the data as `<root>/<BENCH>/dataset.yaml`, or inline in a run config under
`datasets: <name>: {description: {...}}`. The description names the dataset, its classes (id
in the gt's class column, name, tracker agent type), which are scored, each scored class's
distractors, the classes whose gt boxes are ignored regions rather than objects, and a
minimum height; `<SEQ>/gt/ignored.txt` (`frame,x,y,w,h`, frame 0: every frame) adds ignored
regions per sequence. docs/datasets.md is the how-to.

Every bad value is a DataError naming the YAML file and the line of its key, so a typo never
silently runs with a default. Descriptions registered in this process are also put in
`$ROADTRACK_DESCRIBED`, so worker processes (spawned: the process and Dask executors) find
them without re-reading a config they never see.
"""

from __future__ import annotations

import difflib
import hashlib
import json
import math
import os
import re
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from roadtrack.trackers.agents import AGENT_TYPES

from . import folders, mot
from .boxes import Boxes
from .classes import NAME as CLASS_NAME
from .classes import ClassMap, class_map
from .registry import Dataset
from .rules import (
    CLASSWISE_RULES,
    RULES,
    ClasswiseRules,
    EvalRules,
    register_classwise,
    register_rules,
)
from .sequence import Sequence
from .textio import DataError, Table, read_table, read_text
from .yamlkeys import KeyedError, line_of, node_lines

DESCRIPTION_FILE = "dataset.yaml"  # <root>/<BENCH>/dataset.yaml
IGNORED_FILE = "ignored.txt"  # <SEQ>/gt/ignored.txt: frame,x,y,w,h; frame 0 is every frame
IGNORED_LAYOUT = "frame,x,y,w,h (frame 0: every frame)"
ENV = "ROADTRACK_DESCRIBED"  # name -> description, for worker processes
# The built-in adapters' names (DETRAC and KITTI reserved whether or not their adapter is
# loaded): a description may not take one, nor its benchmark (it would replace their rules).
RESERVED_NAMES = ("mot15", "mot16", "mot17", "mot20", "traf", "synth", "detrac", "kitti")
KEYS = ("name", "benchmark", "fps", "classes", "scored", "distractors", "ignored_classes",
        "min_height")
CLASS_KEYS = ("id", "name", "agent")
NAME = re.compile(r"^[a-z][a-z0-9_-]*$")
BENCHMARK = re.compile(r"^[A-Z][A-Z0-9_-]*$")
KINDS = ("file", "config")  # beside the data, or inline in a run config


class DescriptionError(KeyedError):
    """A bad value at the dotted `key` of a description; the reader adds that key's line."""


@dataclass(frozen=True)
class Description:
    """What a dataset of one's own is: its name, folder, classes and what is scored."""

    name: str
    benchmark: str
    classes: ClassMap
    fps: float | None = None  # for sequences without seqinfo.ini
    ignored_classes: tuple[str, ...] = ()
    min_height: float = 0.0
    source: str = ""  # the dataset.yaml, or the config file it is inline in
    kind: str = "file"  # "file" or "config" (KINDS)

    @property
    def ignored_ids(self) -> tuple[int, ...]:
        return tuple(self.classes.id_of(n) for n in self.ignored_classes)

    def to_dict(self) -> dict[str, Any]:
        """What it says (not where it came from): run folders and caches hash this."""
        return {"name": self.name, "benchmark": self.benchmark, "fps": self.fps,
                **self.classes.to_dict(), "ignored_classes": list(self.ignored_classes),
                "min_height": self.min_height}

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "", kind: str = "file"
                  ) -> Description:
        classes = class_map([(c["id"], c["name"], c["agent"]) for c in data["classes"]],
                            data["scored"], {k: tuple(v) for k, v in data["distractors"].items()})
        return cls(data["name"], data["benchmark"], classes, data["fps"],
                   tuple(data["ignored_classes"]), float(data["min_height"]), source, kind)

    def fingerprint(self) -> str:
        return hashlib.sha256(json.dumps(self.to_dict(), sort_keys=True).encode()).hexdigest()


# -- reading and checking a description -----------------------------------------------------


def _reserved_names() -> set[str]:
    return set(RESERVED_NAMES) | set(Dataset._registry)


def _reserved_benchmarks() -> set[str]:
    return {n.upper() for n in RESERVED_NAMES} | {
        c.benchmark.upper() for c in Dataset._registry.values() if c.benchmark}


class _Checker:
    """Raises DescriptionErrors at dotted keys under `prefix` (inline: the config's path)."""

    def __init__(self, path: str | Path, prefix: str = "") -> None:
        self.path, self.prefix = path, prefix

    def fail(self, key: str, message: str) -> DescriptionError:
        full = f"{self.prefix}{key}".rstrip(".")
        return DescriptionError(self.path, f"{full}: {message}" if full else message, full)

    def expect(self, key: str, value: Any, types: tuple[type, ...], what: str) -> Any:
        """`value` if it is one of `types` (a bool is never a number), else an error."""
        if not isinstance(value, types) or (isinstance(value, bool) and bool not in types):
            raise self.fail(key, f"expected {what}, found {type(value).__name__} {value!r}")
        return value

    def known(self, section: str, data: dict, known: tuple[str, ...]) -> None:
        """Unknown keys are errors (a typo would run the default), with the nearest name."""
        for key in data:
            if str(key) in known:
                continue
            near = difflib.get_close_matches(str(key), known, n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise self.fail(f"{section}{key}", f"unknown key {str(key)!r}{hint}; known: "
                                               f"{', '.join(known)}")

    def number(self, key: str, value: Any, low: float, low_open: bool) -> float:
        self.expect(key, value, (int, float), "a number")
        ok = math.isfinite(value) and (value > low if low_open else value >= low)
        if not ok:
            bound = f"> {low:g}" if low_open else f">= {low:g}"
            raise self.fail(key, f"must be a finite number {bound}, found {value}")
        return float(value)

    def names(self, key: str, value: Any, declared: tuple[str, ...]) -> tuple[str, ...]:
        """A list of declared class names, each once."""
        self.expect(key, value, (list,), "a list of class names")
        seen: list[str] = []
        for i, name in enumerate(value):
            self.expect(f"{key}.{i}", name, (str,), "a class name")
            if name not in declared:
                near = difflib.get_close_matches(name, declared, n=1)
                hint = f" (did you mean {near[0]!r}?)" if near else ""
                raise self.fail(f"{key}.{i}", f"unknown class {name!r}{hint}; classes: "
                                              f"{', '.join(declared)}")
            if name in seen:
                raise self.fail(f"{key}.{i}", f"class {name!r} is listed twice")
            seen.append(name)
        return tuple(seen)


def _classes(c: _Checker, value: Any) -> list[tuple[int, str, str]]:
    c.expect("classes", value, (list,), "a list of {id, name, agent}")
    if not value:
        raise c.fail("classes", "declare at least one class")
    rows: list[tuple[int, str, str]] = []
    for i, item in enumerate(value):
        key = f"classes.{i}"
        c.expect(key, item, (dict,), "a mapping {id, name, agent}")
        c.known(f"{key}.", item, CLASS_KEYS)
        for k in CLASS_KEYS:
            if k not in item:
                raise c.fail(key, f"{k!r} is required (each class: id, name, agent)")
        class_id = c.expect(f"{key}.id", item["id"], (int,), "a whole number >= 0")
        if class_id < 0:
            raise c.fail(f"{key}.id", f"must be a whole number >= 0, found {class_id}")
        name = c.expect(f"{key}.name", item["name"], (str,), "a class name")
        if not CLASS_NAME.match(name):
            raise c.fail(f"{key}.name", f"{name!r}: lower case letters, digits and '_', "
                                        "starting with a letter")
        agent = c.expect(f"{key}.agent", item["agent"], (str,), "an agent type")
        if agent not in AGENT_TYPES:
            near = difflib.get_close_matches(agent, AGENT_TYPES, n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise c.fail(f"{key}.agent", f"unknown agent type {agent!r}{hint}; known: "
                                         f"{', '.join(AGENT_TYPES)}")
        for j, (other_id, other_name, _) in enumerate(rows):
            if other_id == class_id:
                raise c.fail(f"{key}.id", f"class id {class_id} is declared twice "
                                          f"(also classes.{j}, {other_name!r})")
            if other_name == name:
                raise c.fail(f"{key}.name", f"class {name!r} is declared twice (also "
                                            f"classes.{j})")
        rows.append((class_id, name, agent))
    return rows


def _name(c: _Checker, data: dict, name: str | None) -> str:
    """The dataset's name: the description's, which must agree with the config key inline."""
    if "name" not in data:
        if name is None:
            raise c.fail("", "'name' is required: the dataset's name for --dataset (lower case)")
        value = name
    else:
        value = c.expect("name", data["name"], (str,), "a dataset name")
        if name is not None and value != name:
            raise c.fail("name", f"{value!r} differs from the dataset it describes, {name!r}")
    if not NAME.match(value):
        raise c.fail("name", f"{value!r}: lower case letters, digits, '_' and '-', starting "
                             "with a letter")
    if value in _reserved_names():
        builtin = ", ".join(sorted(_reserved_names()))
        raise c.fail("name", f"{value!r} is a built-in dataset ({builtin}): give yours "
                             "another name")
    return value


def parse_description(data: Any, path: str | Path, *, prefix: str = "",
                      name: str | None = None, kind: str = "file") -> Description:
    """A description from its parsed YAML. `prefix` is where it sits in its file (inline in a
    config: `datasets.<name>.description.`), `name` the config key it must be called by."""
    c = _Checker(path, prefix)
    c.expect("", data, (dict,), "a mapping (name, classes, ...)")
    c.known("", data, KEYS)
    own = _name(c, data, name)
    benchmark = own.upper()
    if "benchmark" in data:
        benchmark = c.expect("benchmark", data["benchmark"], (str,), "a folder name")
        if not BENCHMARK.match(benchmark):
            raise c.fail("benchmark", f"{benchmark!r}: the upper-case name of its folder under "
                                      "the data root (letters, digits, '_', '-')")
    if benchmark in _reserved_benchmarks():
        raise c.fail("benchmark" if "benchmark" in data else "name",
                     f"benchmark {benchmark} is a built-in one: give yours another name")
    fps = None if data.get("fps") is None else c.number("fps", data["fps"], 0.0, True)
    min_height = c.number("min_height", data.get("min_height", 0.0), 0.0, False)
    if "classes" not in data:
        raise c.fail("", "'classes' is required: a list of {id, name, agent}")
    rows = _classes(c, data["classes"])
    declared = tuple(n for _, n, _ in rows)
    ignored = c.names("ignored_classes", data.get("ignored_classes") or [], declared)
    objects = tuple(n for n in declared if n not in ignored)
    if "scored" in data:
        scored = c.names("scored", data["scored"], declared)
        for i, n in enumerate(scored):
            if n in ignored:
                raise c.fail(f"scored.{i}", f"{n!r} is an ignored class (ignored_classes): "
                                            "its boxes are regions, not objects to score")
    else:
        scored = objects
    if not scored:
        raise c.fail("scored" if "scored" in data else "ignored_classes",
                     "no class is left to score")
    distractors: dict[str, tuple[str, ...]] = {}
    given = c.expect("distractors", data.get("distractors") or {}, (dict,),
                     "a mapping of scored class to a list of classes")
    for key, others in given.items():
        where = f"distractors.{key}"
        if key not in scored:
            raise c.fail(where, f"{key!r} is not a scored class; scored: {', '.join(scored)}")
        names = c.names(where, others, declared)
        for i, n in enumerate(names):
            if n == key:
                raise c.fail(f"{where}.{i}", f"{n!r} cannot be a distractor of itself")
            if n in ignored:
                raise c.fail(f"{where}.{i}", f"{n!r} is an ignored class: its boxes are "
                                             "ignored regions already")
        distractors[str(key)] = names
    try:
        classes = class_map(rows, scored, distractors)
    except ValueError as exc:  # checked above; ClassMap's own checks are the last word
        raise c.fail("classes", str(exc)) from None
    return Description(own, benchmark, classes, fps, ignored, min_height, str(path), kind)


def _lines(path: Path, text: str) -> dict[str, int]:
    """Dotted key -> 1-based line of the key (or list item); a key given twice is an error
    naming both lines (YAML would silently keep the later one)."""
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        problem = getattr(exc, "problem", None) or str(exc)
        raise DataError(path, f"not valid YAML: {problem}",
                        None if mark is None else mark.line + 1) from None

    def repeated(key: str, first: int, line: int) -> None:
        raise DataError(path, f"duplicate key {key!r} (lines {first} and {line}): YAML would "
                              "silently keep only the later one", line)

    return node_lines(root, repeated)


def load_description(path: str | Path) -> Description:
    """Read `<root>/<BENCH>/dataset.yaml`: it must lie in the folder of its benchmark."""
    path = Path(path)
    text = read_text(path)
    lines = _lines(path, text)
    data = yaml.safe_load(text)
    try:
        desc = parse_description(data, path)
        if path.parent.name != desc.benchmark:
            key = "benchmark" if isinstance(data, dict) and "benchmark" in data else "name"
            raise DescriptionError(path, f"{key}: this file is in {path.parent.name}/, but the "
                                         f"benchmark is {desc.benchmark} (sequences are read "
                                         f"from <root>/{desc.benchmark}/<split>/): set "
                                         f"benchmark: {path.parent.name} if that is an "
                                         "upper-case name, or rename the folder", key)
    except DescriptionError as exc:
        raise DataError(path, exc.reason, line_of(lines, exc.key)) from None
    return desc


_READ: dict[tuple[str, int, int], Description] = {}  # (file, mtime, size) -> description


def _read_cached(path: Path) -> Description:
    stat = path.stat()
    key = (str(path.resolve()), stat.st_mtime_ns, stat.st_size)
    if key not in _READ:
        _READ[key] = load_description(path)
    return _READ[key]


@dataclass(frozen=True)
class Scan:
    """The descriptions under a data root: found (by name), and those that cannot be read
    (by the folder they are in, lower case: most likely the dataset's name)."""

    found: dict[str, Description] = field(default_factory=dict)
    broken: dict[str, DataError] = field(default_factory=dict)


def scan(root: str | Path) -> Scan:
    """`<root>/*/dataset.yaml`, each read and checked; a bad one is kept with its error."""
    root = Path(root)
    found: dict[str, Description] = {}
    broken: dict[str, DataError] = {}
    if not root.is_dir():
        return Scan()
    for folder in folders.sequence_dirs(root):
        path = folder / DESCRIPTION_FILE
        if not path.is_file():
            continue
        try:
            desc = _read_cached(path)
        except DataError as exc:
            broken[folder.name.lower()] = exc
            continue
        if desc.name in found:
            broken[folder.name.lower()] = DataError(
                path, f"name: {desc.name!r} is also the name in {found[desc.name].source}",
                line_of(_lines(path, read_text(path)), "name"))
            continue
        found[desc.name] = desc
    _BROKEN.update(broken)
    return Scan(found, broken)


# -- the described datasets of this process -----------------------------------------------


_REGISTERED: dict[str, Description] = {}
_BROKEN: dict[str, DataError] = {}  # folder name (lower) -> why its dataset.yaml is unusable


def _from_env() -> dict[str, Description]:
    try:
        payload = json.loads(os.environ.get(ENV) or "{}")
        return {n: Description.from_dict(e["description"], e["source"], e["kind"])
                for n, e in payload.items()}
    except (ValueError, KeyError, TypeError):  # not ours to trust: ignore what is unreadable
        return {}


def _to_env(desc: Description) -> None:
    try:
        payload = json.loads(os.environ.get(ENV) or "{}")
    except ValueError:
        payload = {}
    payload[desc.name] = {"description": desc.to_dict(), "source": desc.source,
                          "kind": desc.kind}
    os.environ[ENV] = json.dumps(payload, sort_keys=True)


def registered() -> dict[str, Description]:
    """Every description registered in this process (or handed down by its parent)."""
    for name, desc in _from_env().items():
        _REGISTERED.setdefault(name, desc)
    return dict(_REGISTERED)


def register(desc: Description) -> DescribedDataset:
    """Make `desc` a dataset of this process (and its workers). An inline (config)
    description is not replaced by a dataset.yaml of the same name found later."""
    current = registered().get(desc.name)
    if current is not None and current.kind == "config" and desc.kind == "file":
        return DescribedDataset(current)
    for other in _REGISTERED.values():
        if other.name != desc.name and other.benchmark == desc.benchmark:
            raise DataError(desc.source, f"benchmark {desc.benchmark} of dataset {desc.name!r} "
                                         f"is already that of dataset {other.name!r} "
                                         f"({other.source}): give one of them another benchmark")
    _REGISTERED[desc.name] = desc
    _BROKEN.pop(desc.benchmark.lower(), None)
    _to_env(desc)
    return DescribedDataset(desc)


def forget() -> None:
    """Drop every registered description and its rules (tests start from the built-ins)."""
    for desc in registered().values():
        RULES.pop(desc.benchmark, None)
        CLASSWISE_RULES.pop(desc.benchmark, None)
    _REGISTERED.clear()
    _BROKEN.clear()
    _READ.clear()
    os.environ.pop(ENV, None)


def discover(root: str | Path | None) -> Scan:
    """Register the descriptions under `root` (None or missing: none); unreadable ones are
    remembered, so asking for that dataset by name gives the file's error."""
    if root is None:
        return Scan()
    found = scan(root)
    for desc in found.found.values():
        try:
            register(desc)
        except DataError as exc:
            _BROKEN[desc.benchmark.lower()] = exc
    return found


def find(name: str, root: str | Path | None = None) -> DescribedDataset | None:
    """The described dataset `name`: inline ones first, then `<root>/*/dataset.yaml`, then
    any registered before; None if there is none. A dataset.yaml that cannot be read, in
    the folder of that name, raises its error (naming the file and line)."""
    key = name.lower()
    current = registered().get(key)
    if current is not None and current.kind == "config":
        return DescribedDataset(current)
    if root is not None:
        found = scan(root)
        if key in found.found:
            return register(found.found[key])
        if key in found.broken:
            raise found.broken[key]
    if current is not None:
        return DescribedDataset(current)
    if key in _BROKEN:
        raise _BROKEN[key]
    return None


def find_benchmark(benchmark: str, folder: str | Path | None = None) -> DescribedDataset | None:
    """The described dataset of `benchmark`: registered, else described beside a split
    folder the user names (`<folder>/../dataset.yaml`, or `<folder>/dataset.yaml`)."""
    bench = benchmark.upper()
    for desc in registered().values():
        if desc.benchmark == bench:
            return DescribedDataset(desc)
    if folder is None:
        return None
    folder = Path(folder)
    for candidate in (folder.parent / DESCRIPTION_FILE, folder / DESCRIPTION_FILE):
        if candidate.is_file():
            desc = _read_cached(candidate)
            if desc.benchmark == bench:
                return register(desc)
    return None


def broken() -> dict[str, DataError]:
    """The descriptions found unreadable so far, by folder name (lower case)."""
    return dict(_BROKEN)


# -- the dataset ------------------------------------------------------------------------------


def _line(path: Path, row: int) -> int:
    return Table(path, np.zeros((0, 0)), np.zeros(0, np.int64), read_text(path)).line_of(row)


def read_ignored(path: str | Path, length: int) -> Boxes:
    """`<SEQ>/gt/ignored.txt`: `frame,x,y,w,h` a line, frame 0 on every frame (replicated
    onto frames 1..length here); no file: no regions."""
    path = Path(path)
    if not path.exists():
        return Boxes.empty()
    table = read_table(path, min_cols=5, max_cols=5, allow_empty=True, int_cols={0: "frame"},
                       layout=IGNORED_LAYOUT)
    frames, v = table.ints[0], table.values
    for bad, why in ((frames < 0, "frame {f} is below 0 (0: every frame)"),
                     (frames > length, "frame {f} is past the sequence's last frame "
                                       f"{length}"),
                     ((v[:, 3] <= 0) | (v[:, 4] <= 0), "region width and height must be "
                                                      "positive")):
        if bad.any():
            row = int(np.flatnonzero(bad)[0])
            raise table.error(row, why.format(f=frames[row]))
    every = frames == 0
    rows = np.arange(len(frames))
    all_frames = np.arange(1, length + 1, dtype=np.int64)
    frame = np.concatenate([frames[~every], np.tile(all_frames, int(every.sum()))])
    row = np.concatenate([rows[~every], np.repeat(rows[every], length)])
    xywh = np.vstack([v[~every, 1:5], np.repeat(v[every, 1:5], length, axis=0)])
    n = len(frame)
    return Boxes.sorted_by_frame(frame=frame.astype(np.int64), id=np.full(n, -1, np.int64),
                                 xywh=xywh.reshape(n, 4), conf=np.ones(n),
                                 cls=np.full(n, -1, np.int64), row=row.astype(np.int64))


def _concat(parts: list[Boxes]) -> Boxes:
    parts = [p for p in parts if len(p)]
    if not parts:
        return Boxes.empty()
    return Boxes.sorted_by_frame(**{c: np.concatenate([getattr(p, c) for p in parts])
                                    for c in ("frame", "id", "xywh", "conf", "cls", "vis", "row")})


class DescribedDataset(Dataset):
    """A dataset of one's own, made from its description (an instance a description: the
    registry keeps descriptions, not classes, so none is registered as a built-in)."""

    needs_detections = False  # without det/, runs simulate detections from the gt

    def __init__(self, description: Description) -> None:
        self.description = description
        self.name = description.name  # type: ignore[misc]  # per instance, not per class
        self.benchmark = description.benchmark  # type: ignore[misc]
        # Scored over all classes at once, and class by class (the class-wise scorer).
        register_rules(EvalRules(self.benchmark, None))
        register_classwise(ClasswiseRules(self.benchmark, description.classes,
                                          description.min_height))

    def describe(self) -> str:
        d = self.description
        classes = ", ".join(d.classes.names)
        return (f"{d.benchmark}: described by {d.source} (classes {classes}; scored "
                f"{', '.join(d.classes.scored)}) (<root>/{d.benchmark}/<split>/<SEQ>/)")

    def sequences(self, root: str | Path, split: str = "train") -> list[str]:
        return mot.list_sequences(root, self.benchmark, split)

    def _has_split(self, root: str | Path, split: str) -> bool:
        return mot.split_dir(root, self.benchmark, split).is_dir()

    def load(self, root: str | Path, name: str, split: str = "train",
             fps: float | None = None) -> Sequence:
        return self.load_path(mot.find_sequence(root, self.benchmark, split, name), split, fps)

    def load_source(self, path: Path) -> Sequence:
        return self.load_path(path, folders.split_of(path))

    def load_path(self, path: str | Path, split: str, fps: float | None = None) -> Sequence:
        """A MOTChallenge sequence folder, then the description's classes and ignored
        regions: rows of ignored classes leave the gt and become regions."""
        desc, path = self.description, Path(path)
        if fps is None and not (path / "seqinfo.ini").exists():
            fps = desc.fps  # the description's rate only where the sequence has none
        seq = mot.load_sequence(path, self.benchmark, split, fps=fps)
        gt, regions = seq.gt, []
        if gt is not None:
            self._check_classes(path / "gt" / "gt.txt", gt)
            ignored = np.isin(gt.cls, desc.ignored_ids)
            if ignored.any():
                own = gt.select(ignored)
                regions.append(replace(own, id=np.full(len(own), -1, np.int64),
                                       conf=np.ones(len(own)), vis=np.ones(len(own))))
                gt = gt.select(~ignored)
        regions.append(read_ignored(path / "gt" / IGNORED_FILE, seq.info.length))
        return replace(seq, gt=gt, classes=desc.classes, ignored=_concat(regions))

    def _check_classes(self, gt_path: Path, gt: Boxes) -> None:
        """The class column must hold declared ids only (9-column gt)."""
        columns, line = mot._gt_columns(gt_path)
        if columns != 9:
            raise DataError(gt_path, f"{self.benchmark} has classes, so its gt needs the "
                                     "9-column layout frame,id,x,y,w,h,conf,class,visibility; "
                                     f"found {columns} values", line)
        classes = self.description.classes
        bad = ~np.isin(gt.cls, [c.id for c in classes.classes])
        if bad.any():
            row = int(gt.row[bad].min())
            value = int(gt.cls[gt.row == row][0])
            declared = ", ".join(f"{c.id} {c.name}" for c in classes.classes)
            raise DataError(gt_path, f"class {value} (8th value) is not declared in "
                                     f"{self.description.source} (classes: {declared})",
                            _line(gt_path, row))

    def check(self, seq: Sequence) -> list[str]:
        """Problems `harness datasets verify` adds: ignored regions outside the frame, where
        its size is known (seqinfo.ini or an image, not box extents)."""
        regions = seq.ignored
        if regions is None or not len(regions):
            return []
        info = seq.info
        if "width" in info.inferred and not seq.images:
            return []
        x, y, w, h = regions.xywh.T
        out = (x < 0) | (y < 0) | (x + w > info.width) | (y + h > info.height)
        if not out.any():
            return []
        first = int(np.flatnonzero(out)[0])
        rows = {(int(c), int(r)) for c, r in zip(regions.cls[out], regions.row[out],
                                                 strict=True)}
        cls, row = int(regions.cls[first]), int(regions.row[first])
        name = IGNORED_FILE if cls < 0 else "gt.txt"
        where = f"gt/{name} line {_line(seq.path / 'gt' / name, row)}"
        more = f" (and {len(rows) - 1} more)" if len(rows) > 1 else ""
        box = ",".join(f"{v:g}" for v in regions.xywh[first])
        return [f"ignored region {box} ({where}) is outside the {info.width}x{info.height} "
                f"frame{more}"]

    def check_all(self, root: str | Path, split: str, names: list[str]) -> list[str]:
        """Problems over all of them: a scored class without any gt box."""
        counts = dict.fromkeys(self.description.classes.scored, 0)
        ids = {c: self.description.classes.id_of(c) for c in counts}
        loaded = 0
        for name in names:
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    seq = self.load(root, name, split)
            except DataError:
                continue  # its own report says why
            if seq.gt is None:
                continue
            loaded += 1
            for c in counts:
                counts[c] += int(np.count_nonzero((seq.gt.cls == ids[c]) & (seq.gt.conf != 0)))
        if not loaded:
            return []
        return [f"scored class {c!r} has no gt box in the {loaded} {split} sequence(s) with gt "
                f"(check its id in {self.description.source}, or leave it out of scored)"
                for c, n in counts.items() if n == 0]
