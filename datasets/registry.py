"""Datasets by name (mot15, mot16, mot17, mot20, traf, detrac, kitti) and where the data root is.

Each dataset is a small class; defining a subclass with a `name` registers it, so adding a
dataset is one class in one module and nothing else to edit. Defining it also makes its `load`
and `has_sequence` refuse a sequence name that is a path (`../x`) before anything is read.
`open_folder(benchmark, folder)` finds the sequences of a folder a user names directly (the
scorer's gt root), through the same adapters, so nothing outside datasets/ reads a layout
itself. A user's own dataset is a description, not a class (datasets/described.py): found by
`get_dataset(name, root)` in `<root>/*/dataset.yaml`, or registered from a config's inline
description (`register_description`), and then known by name like a built-in one.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any, ClassVar

from . import detrac, folders, kitti, mot, traf
from .sequence import Sequence, check_sequence_name, check_split
from .textio import DataError

DATA_ROOT_ENV = "ROADTRACK_DATA"
DEFAULT_DATA_ROOT = Path("data")
# The methods that take a sequence name from the user; every adapter's own is wrapped so that
# it sees only plain names (`check_sequence_name`), whatever it then joins the name onto.
NAME_TAKING = ("load", "has_sequence")


def _checks_name(method: Callable[..., Any]) -> Callable[..., Any]:
    @functools.wraps(method)
    def checked(self: Dataset, root: str | Path, name: str, *args: Any, **kwargs: Any) -> Any:
        check_sequence_name(name)
        return method(self, root, name, *args, **kwargs)

    return checked


class Dataset:
    """A dataset on disk under a data root. Subclasses set `name` (lower case) to register."""

    name: ClassVar[str] = ""
    benchmark: ClassVar[str] = ""  # the rules' name; also its folder in MOTChallenge layout
    raw_suffix: ClassVar[str | None] = None  # a folder of `<SEQ><suffix>` raw gt files is a split
    raw_subdir: ClassVar[str | None] = None  # ... also a folder that has them in this subfolder
    needs_data_root: ClassVar[bool] = True  # False: generated, runs without any data root
    needs_detections: ClassVar[bool] = True  # False: det/ is optional (`verify` notes it)
    _registry: ClassVar[dict[str, type[Dataset]]] = {}

    def __init_subclass__(cls, **kwargs: object) -> None:
        super().__init_subclass__(**kwargs)
        for method in NAME_TAKING:
            if method in cls.__dict__:
                setattr(cls, method, _checks_name(cls.__dict__[method]))
        if not cls.name:  # an abstract intermediate class
            return
        key = cls.name.lower()
        if key in Dataset._registry:
            raise TypeError(
                f"dataset name {key!r} is registered twice "
                f"({Dataset._registry[key].__name__} and {cls.__name__})"
            )
        Dataset._registry[key] = cls

    def describe(self) -> str:
        raise NotImplementedError

    def sequences(self, root: str | Path, split: str = "train") -> list[str]:
        raise NotImplementedError

    def load(
        self, root: str | Path, name: str, split: str = "train", fps: float | None = None
    ) -> Sequence:
        raise NotImplementedError

    def load_source(self, path: Path) -> Sequence:
        """One sequence that `open_folder` found: a MOTChallenge sequence folder by default."""
        return mot.load_sequence(path, self.benchmark, folders.split_of(path))

    def has_sequence(self, root: str | Path, name: str, split: str = "train") -> bool:
        """Whether `load` finds `name`: one of `sequences`, unless the dataset makes others."""
        check_sequence_name(name)  # subclasses' own are wrapped in __init_subclass__
        return name in self.sequences(root, split)


    def available(self, root: str | Path) -> bool:
        """True if at least one sequence of this dataset is under `root` (never raises)."""
        try:
            return any(
                self.sequences(root, split)
                for split in ("train", "test")
                if self._has_split(root, split)
            )
        except DataError:
            return False

    def check(self, seq: Sequence) -> list[str]:
        """Problems of a loaded sequence by the dataset's own rules, for `verify` (a
        described dataset's: ignored regions outside the frame)."""
        return []

    def check_all(self, root: str | Path, split: str, names: list[str]) -> list[str]:
        """Problems of the sequences together, for `verify` (a described dataset's: a scored
        class with no gt box)."""
        return []

    def _has_split(self, root: str | Path, split: str) -> bool:
        raise NotImplementedError


class MotChallengeDataset(Dataset):
    """A MOTChallenge benchmark in its standard layout."""

    summary: ClassVar[str] = ""

    def describe(self) -> str:
        return f"{self.benchmark}: {self.summary} (<root>/{self.benchmark}/<split>/<SEQ>/)"

    def sequences(self, root: str | Path, split: str = "train") -> list[str]:
        return mot.list_sequences(root, self.benchmark, split)

    def load(
        self, root: str | Path, name: str, split: str = "train", fps: float | None = None
    ) -> Sequence:
        path = mot.find_sequence(root, self.benchmark, split, name)
        return mot.load_sequence(path, self.benchmark, split, fps=fps)

    def _has_split(self, root: str | Path, split: str) -> bool:
        return mot.split_dir(root, self.benchmark, split).is_dir()


class MOT15(MotChallengeDataset):
    name = "mot15"
    benchmark = "MOT15"
    summary = "2D MOT 2015, pedestrians, 10-column gt without classes"


class MOT16(MotChallengeDataset):
    name = "mot16"
    benchmark = "MOT16"
    summary = "MOT16, pedestrians, 9-column gt with classes and distractors"


class MOT17(MotChallengeDataset):
    name = "mot17"
    benchmark = "MOT17"
    summary = "MOT17 (MOT16 videos, refined gt), one folder per public detector"


class MOT20(MotChallengeDataset):
    name = "mot20"
    benchmark = "MOT20"
    summary = "MOT20, crowded scenes, 9-column gt with classes"


class TRAF(Dataset):
    """TRAF: raw author files under TRAF/raw/ (preferred) or exported to MOTChallenge layout."""

    name = "traf"
    benchmark = traf.BENCHMARK
    raw_suffix = traf.RAW_SUFFIX

    def describe(self) -> str:
        return (
            "TRAF: RoadTrack dense heterogeneous traffic gt (<root>/TRAF/raw/<SEQ>_gt.txt, "
            "or <root>/TRAF/<split>/<SEQ>/ in MOTChallenge layout)"
        )

    def _raw(self, root: str | Path, split: str) -> bool:
        """The raw files are the train split; they win over an exported copy."""
        return check_split(split) == "train" and traf.raw_dir(root).is_dir()

    def sequences(self, root: str | Path, split: str = "train") -> list[str]:
        if self._raw(root, split):
            return traf.list_raw(root)
        return mot.list_sequences(root, traf.BENCHMARK, split)

    def load(
        self, root: str | Path, name: str, split: str = "train", fps: float | None = None
    ) -> Sequence:
        if self._raw(root, split):
            return traf.load_raw(traf.raw_path(root, name), fps=fps)[0]
        path = mot.find_sequence(root, traf.BENCHMARK, split, name)
        return mot.load_sequence(path, traf.BENCHMARK, split, fps=fps)

    def _has_split(self, root: str | Path, split: str) -> bool:
        return self._raw(root, split) or mot.split_dir(root, traf.BENCHMARK, split).is_dir()

    def load_source(self, path: Path) -> Sequence:
        return traf.load_raw(path)[0] if path.is_file() else super().load_source(path)


class DETRAC(Dataset):
    """UA-DETRAC: one XML annotation file a sequence, its frames in a folder beside it."""

    name = "detrac"
    benchmark = detrac.BENCHMARK
    raw_suffix = detrac.RAW_SUFFIX

    def describe(self) -> str:
        return ("DETRAC: UA-DETRAC vehicles (car, van, bus, others), ignored regions, 25 fps "
                "(<root>/DETRAC/<split>/<SEQ>.xml, frames in <root>/DETRAC/<split>/<SEQ>/)")

    def sequences(self, root: str | Path, split: str = "train") -> list[str]:
        return detrac.list_sequences(root, split)

    def load(
        self, root: str | Path, name: str, split: str = "train", fps: float | None = None
    ) -> Sequence:
        return detrac.load_sequence(detrac.find_sequence(root, split, name), split, fps=fps)

    def has_sequence(self, root: str | Path, name: str, split: str = "train") -> bool:
        path = detrac.split_dir(root, split) / f"{name}{detrac.RAW_SUFFIX}"
        return path.is_file() or detrac.image_dir(path).is_dir()

    def _has_split(self, root: str | Path, split: str) -> bool:
        return detrac.split_dir(root, split).is_dir()

    def load_source(self, path: Path) -> Sequence:
        return detrac.load_sequence(path)



class KITTI(Dataset):
    """KITTI tracking: label_02/<SEQ>.txt and image_02/<SEQ>/ under training/ and testing/."""

    name = "kitti"
    benchmark = kitti.BENCHMARK
    raw_suffix = kitti.RAW_SUFFIX
    raw_subdir = kitti.LABEL_DIR

    def describe(self) -> str:
        return ("KITTI: KITTI tracking, cars and pedestrians scored, DontCare regions, 10 fps "
                "(<root>/KITTI/training/label_02/<SEQ>.txt, images in "
                "<root>/KITTI/training/image_02/<SEQ>/; test: testing/)")

    def sequences(self, root: str | Path, split: str = "train") -> list[str]:
        return kitti.list_sequences(root, split)

    def load(
        self, root: str | Path, name: str, split: str = "train", fps: float | None = None
    ) -> Sequence:
        return kitti.load_sequence(kitti.find_sequence(root, split, name), split, fps=fps)

    def has_sequence(self, root: str | Path, name: str, split: str = "train") -> bool:
        path = kitti.split_dir(root, split) / kitti.LABEL_DIR / f"{name}{kitti.RAW_SUFFIX}"
        return path.is_file() or kitti.image_dir(path).is_dir()

    def _has_split(self, root: str | Path, split: str) -> bool:
        return kitti.split_dir(root, split).is_dir()

    def load_source(self, path: Path) -> Sequence:
        return kitti.load_sequence(path)



def dataset_names(root: str | Path | None = None) -> list[str]:
    """The built-in datasets, the described ones registered in this process, and (with a
    `root`) those described by `<root>/*/dataset.yaml`."""
    names = set(Dataset._registry) | set(_described.registered())
    if root is not None:
        names |= set(_described.scan(root).found)
    return sorted(names)


class _Registered(Mapping[str, Dataset]):
    """Read-only view name -> dataset instance; always up to date with the registry (the
    described datasets registered in this process included)."""

    def __getitem__(self, name: str) -> Dataset:
        if name.lower() not in dataset_names():
            raise KeyError(name)
        return get_dataset(name)

    def __iter__(self) -> Iterator[str]:
        return iter(dataset_names())

    def __len__(self) -> int:
        return len(dataset_names())


DATASETS: Mapping[str, Dataset] = _Registered()


def get_dataset(name: str, root: str | Path | None = None) -> Dataset:
    """The dataset registered as `name` (case-insensitive): a built-in one, else a described
    one (inline in the config, else `<root>/*/dataset.yaml` whose name it is, else one
    registered before). A dataset.yaml that cannot be read raises its DataError."""
    cls = Dataset._registry.get(name.lower())
    if cls is not None:
        return cls()
    described = _described.find(name, root)
    if described is not None:
        return described
    raise ValueError(_unknown(name, root))


def _unknown(name: str, root: str | Path | None) -> str:
    """'unknown dataset ...; known: <built-in>; described: ...' and where one would be."""
    text = f"unknown dataset {name!r}; known: {', '.join(sorted(Dataset._registry))}"
    found = sorted(set(_described.registered())
                   | (set(_described.scan(root).found) if root is not None else set()))
    if found:
        text += f"; described: {', '.join(found)}"
    unreadable = _described.broken()
    if unreadable:
        text += "; not read: " + "; ".join(str(e) for e in unreadable.values())
    where = root if root is not None else "<data root>"
    return (text + f"; a dataset of your own is described by {where}/<NAME>/"
            f"{_described.DESCRIPTION_FILE} (docs/datasets.md)")


def register_description(description: _described.Description) -> Dataset:
    """Make a described dataset known by its name (a config's inline description)."""
    return _described.register(description)


def discover(root: str | Path | None) -> None:
    """Register the datasets described under `root` (None or missing: none), so that config
    checks that know no data root (`dataset: <name>`) find them."""
    _described.discover(root)


def scan_descriptions(root: str | Path) -> _described.Scan:
    """The descriptions under `root`: found by name, and those that cannot be read."""
    return _described.scan(root)


def forget_descriptions() -> None:
    """Forget every described dataset of this process (tests)."""
    _described.forget()


def find_benchmark(benchmark: str, folder: str | Path | None = None) -> Dataset:
    """The dataset of `benchmark`: a built-in one, else a described one (registered, or
    described beside the split `folder` a user names: `<folder>/../dataset.yaml`). Call it
    before `rules_for(benchmark)` where the benchmark may be described (`harness score`)."""
    cls = Dataset._registry.get(benchmark.lower())
    if cls is not None:
        return cls()
    described = _described.find_benchmark(benchmark, folder)
    if described is not None:
        return described
    builtin = ", ".join(sorted(c.benchmark for c in Dataset._registry.values()))
    raise ValueError(f"unknown benchmark {benchmark!r}; known: {builtin}; a benchmark of "
                     f"your own is described by <root>/{benchmark.upper()}/"
                     f"{_described.DESCRIPTION_FILE} (docs/datasets.md)")


def open_folder(
    benchmark: str, folder: str | Path, option: str | None = None
) -> folders.FolderSequences:
    """The sequences of one split folder (or raw gt folder) in `benchmark`'s formats.

    A folder without any raises a DataError naming the likely fix (`option`, e.g. "--gt-root",
    is how the caller's user names this folder).
    """
    dataset = find_benchmark(benchmark, folder)
    # Another dataset's raw files, to name in the error; one kept in a subfolder of its own
    # (KITTI's label_02/ of plain .txt files) only where the folder is that subfolder.
    other_raw = {
        d.benchmark: d.raw_suffix
        for d in map(get_dataset, dataset_names())
        if d.raw_suffix and d.name != dataset.name
        and (d.raw_subdir is None or Path(folder).name == d.raw_subdir)
    }
    sources = folders.find_sources(
        Path(folder), dataset.benchmark, dataset.raw_suffix, other_raw, option,
        dataset.raw_subdir,
    )
    return folders.FolderSequences(dataset.benchmark, Path(folder), sources, dataset.load_source)


def resolve_data_root(
    cli_value: str | Path | None = None,
    config_value: str | Path | None = None,
    *,
    must_exist: bool = True,
) -> Path:
    """The data root: --data-root, else $ROADTRACK_DATA, else the config's, else ./data.

    The first one given wins; if that folder does not exist, say where we looked and why
    (unless `must_exist` is False: `datasets list` reports what is missing instead).
    """
    env_value = os.environ.get(DATA_ROOT_ENV) or None
    candidates = (
        (cli_value, "--data-root"),
        (env_value, f"${DATA_ROOT_ENV}"),
        (config_value, "the config's data_root"),
    )
    value, source = next(
        ((v, s) for v, s in candidates if v is not None and str(v) != ""),
        (DEFAULT_DATA_ROOT, "the default ./data"),
    )
    path = Path(value).expanduser()
    if must_exist and not path.is_dir():
        state = "is not a folder" if path.exists() else "does not exist"
        raise DataError(
            path.resolve(),
            f"data root {state} (taken from {source}). Set it with --data-root PATH, the "
            f"{DATA_ROOT_ENV} environment variable, or data_root in the config "
            "(precedence in that order, then ./data)",
        )
    return path


from . import described as _described  # noqa: E402  datasets of one's own
from .synth import dataset as _synth  # noqa: E402,F401  registers "synth"
