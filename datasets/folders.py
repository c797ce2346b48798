"""Which sequences a folder holds: a MOTChallenge split folder, or a folder of raw gt files.

The adapters list their splits with these helpers and `registry.open_folder` uses them for a
folder a user names directly (`harness score --gt-root`), so both agree on what a sequence is.
A folder that holds none most often is one or two levels too high (`MOT17/` for `MOT17/train/`,
or the data root): the error then names the folder below that does hold sequences.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from .sequence import Sequence
from .textio import DataError

# What a MOTChallenge sequence folder has at least one of (a test sequence may lack gt/).
SEQUENCE_MARKERS = ("seqinfo.ini", "gt", "det", "img1")
# A split folder's name: `train`, `test`, or with a prefix as TrackEval names them (MOT17-train).
_SPLIT_FOLDER = re.compile(r"(?:^|[-_])(train|test)$", re.IGNORECASE)


def sequence_dirs(folder: Path) -> list[Path]:
    """Every non-hidden subfolder of a split folder, sorted: each one is a sequence."""
    return sorted(p for p in folder.iterdir() if p.is_dir() and not p.name.startswith("."))


def raw_files(folder: Path, suffix: str) -> dict[str, Path]:
    """name -> file for each `<name><suffix>` file in `folder`, sorted by name."""
    files = sorted(p for p in folder.glob(f"*{suffix}") if p.is_file())
    return {p.name[: -len(suffix)]: p for p in files}


def looks_like_sequence(path: Path) -> bool:
    return path.is_dir() and any((path / marker).exists() for marker in SEQUENCE_MARKERS)


def split_folder_named(path: Path) -> str | None:
    """'train' or 'test' if the name of `path`'s parent (its split folder) says so, else None."""
    match = _SPLIT_FOLDER.search(path.parent.name)
    return match.group(1).lower() if match else None


def split_of(path: Path) -> str:
    """The split of a sequence folder, from the strongest evidence there is.

    1. Its split folder's name: `train`/`test`, or TrackEval's `MOT17-train`, `..._test`.
    2. Else a gt/ folder: only a train sequence has one (a test sequence's gt is not public).
    Not "has gt/gt.txt": a train sequence whose gt file was lost must be an error where it is
    scored, never quietly become a test sequence that only the server can score.
    """
    named = split_folder_named(path)
    if named:
        return named
    return "train" if (path / "gt").exists() else "test"


def _raw_in(folder: Path, raw_suffix: str | None, raw_subdir: str | None) -> dict[str, Path]:
    """The raw gt files of a split folder: in its `raw_subdir` (KITTI's label_02/) if it has
    one with any, else in the folder itself."""
    if not raw_suffix:
        return {}
    if raw_subdir and (folder / raw_subdir).is_dir():
        raw = raw_files(folder / raw_subdir, raw_suffix)
        if raw:
            return raw
    return raw_files(folder, raw_suffix)


def _held(folder: Path, raw_suffix: str | None, raw_subdir: str | None = None) -> int:
    """How many sequences `folder` holds: sequence folders, else raw files."""
    dirs = sum(looks_like_sequence(p) for p in sequence_dirs(folder))
    return dirs or len(_raw_in(folder, raw_suffix, raw_subdir))


def _below(folder: Path, raw_suffix: str | None, depth: int = 2,
           raw_subdir: str | None = None) -> list[tuple[Path, int]]:
    """Subfolders (up to `depth` levels down) that hold sequences, with how many."""
    found, level = [], [folder]
    for _ in range(depth):
        level = [d for parent in level for d in sequence_dirs(parent)]
        found += [(d, n) for d in level if (n := _held(d, raw_suffix, raw_subdir))]
        if found:
            break
    return found


def _rank(benchmark: str, candidates: list[tuple[Path, int]]) -> list[tuple[Path, int]]:
    """The benchmark's own folders first (train before test), others only if it has none."""
    bench = benchmark.upper()
    own = [c for c in candidates if bench in (part.upper() for part in c[0].parts)]
    return sorted(own or candidates, key=lambda c: (c[0].name != "train", str(c[0])))


def no_sequences_error(
    folder: Path, benchmark: str, raw_suffix: str | None = None,
    other_raw: dict[str, str] | None = None, option: str | None = None,
    raw_subdir: str | None = None,
) -> DataError:
    """Why `folder` holds no sequences of `benchmark`, naming the likely fix."""
    use = f"use {option} " if option else "use "
    raw = f"{raw_subdir}/<SEQ>{raw_suffix} or <SEQ>{raw_suffix}" if raw_subdir else \
        f"<SEQ>{raw_suffix}"
    expected = "<SEQ>/gt/gt.txt folders" + (f" or {raw} files" if raw_suffix else "")
    message = f"no sequences here (expected {expected})"
    if looks_like_sequence(folder):
        return DataError(folder, f"{message}; this is the folder of one sequence: "
                                 f"{use}{folder.parent} (its split folder)")
    for other, suffix in (other_raw or {}).items():
        if raw_files(folder, suffix):
            return DataError(folder, f"{message}; it holds {other} raw gt files (<SEQ>{suffix}): "
                                     f"score them with the {other} benchmark")
    ranked = _rank(benchmark, _below(folder, raw_suffix, raw_subdir=raw_subdir))
    if ranked:
        (best, count), rest = ranked[0], ranked[1:4]
        message += f"; {best} holds {count} sequences: {use}{best}"
        if rest:
            message += " (also: " + ", ".join(f"{p} ({n})" for p, n in rest) + ")"
    return DataError(folder, message)


@dataclass(frozen=True)
class FolderSequences:
    """The sequences found in one folder, by name, and how to load one of them."""

    benchmark: str
    folder: Path
    sources: dict[str, Path]  # name -> sequence folder, or raw gt file
    loader: Callable[[Path], Sequence]

    @property
    def names(self) -> list[str]:
        return list(self.sources)

    def load(self, name: str) -> Sequence:
        if name not in self.sources:
            raise DataError(self.folder, f"no sequence {name}; found {', '.join(self.sources)}")
        return self.loader(self.sources[name])


def find_sources(
    folder: Path, benchmark: str, raw_suffix: str | None = None,
    other_raw: dict[str, str] | None = None, option: str | None = None,
    raw_subdir: str | None = None,
) -> dict[str, Path]:
    """name -> source for a split folder: its sequence folders, else its raw gt files (in its
    `raw_subdir`, where the dataset keeps them there, else in the folder itself)."""
    if not folder.is_dir():
        state = "is not a folder" if folder.exists() else "no such folder"
        raise DataError(folder, f"{state}: expected a split folder of sequences")
    dirs = sequence_dirs(folder)
    if any(looks_like_sequence(d) for d in dirs):
        return {d.name: d for d in dirs}
    raw = _raw_in(folder, raw_suffix, raw_subdir)
    if raw:
        return raw
    raise no_sequences_error(folder, benchmark, raw_suffix, other_raw, option, raw_subdir)
