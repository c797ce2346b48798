"""One sequence as every adapter hands it over: meta data, gt, rules; detections, frames lazily."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path, PureWindowsPath

from .boxes import Boxes
from .classes import ClassMap
from .motfiles import read_detections
from .rules import EvalRules
from .seqinfo import SeqInfo
from .textio import DataError

SPLITS = ("train", "test")


def check_split(split: str) -> str:
    if split not in SPLITS:
        raise ValueError(f"unknown split {split!r}; expected one of {', '.join(SPLITS)}")
    return split


class SequenceNameError(ValueError):
    """A name given as a sequence that is a path, not a name (`../x`, `a/b`, `/abs`, `''`).

    A ValueError, like an unknown split, and not a DataError: it is a bad argument, never bad
    data, so code that treats a DataError as "this sequence is not there" still stops on it.
    """


def check_sequence_name(name: str) -> str:
    """`name` if it is a plain folder (or raw file) name; else a SequenceNameError.

    Every adapter joins the name onto its split folder: `../x` would read outside the data
    root. The registry applies this to every adapter's `load` and `has_sequence`.
    """
    why = None
    if not isinstance(name, str) or not name.strip():
        why = "it is empty"
    elif name in (".", ".."):
        why = "it names a folder, not a sequence in it"
    elif any(c in name for c in ("/", "\\", "\0")):
        why = "it holds a path separator"
    elif Path(name).is_absolute() or PureWindowsPath(name).drive:
        why = "it is an absolute path"
    if why:
        raise SequenceNameError(
            f"{name!r} is not a sequence name ({why}): name a sequence by its folder or raw gt "
            "file name alone, without '/', '\\', '..' or a drive"
        )
    return name


@dataclass(frozen=True)
class FrameFiles:
    """Frames named other than MOTChallenge's img1/000001.jpg: frame f (1-based) is the file
    `folder / f"{prefix}{f - 1 + first:0{digits}d}{suffix}"` (DETRAC: img00001.jpg, first 1;
    KITTI: 000000.png, first 0)."""

    folder: Path
    prefix: str = ""
    digits: int = 6
    suffix: str = ".jpg"
    first: int = 1

    def path(self, frame: int) -> Path:
        return self.folder / f"{self.prefix}{frame - 1 + self.first:0{self.digits}d}{self.suffix}"

    def frame_of(self, path: Path) -> int | None:
        """The frame a file in `folder` holds; None for a file not named like a frame."""
        name = path.name
        if not (name.startswith(self.prefix) and name.lower().endswith(self.suffix.lower())):
            return None
        number = name[len(self.prefix):len(name) - len(self.suffix)]
        return int(number) + 1 - self.first if number.isdigit() else None

    def existing(self) -> dict[int, Path]:
        """frame -> image for the files in `folder` named like frames, by frame (empty if
        there is no such folder)."""
        if not self.folder.is_dir():
            return {}
        found = {self.frame_of(p): p for p in self.folder.iterdir() if p.is_file()}
        return dict(sorted((f, p) for f, p in found.items() if f is not None))


@dataclass
class Sequence:
    """A loaded sequence. `path` is its folder (MOTChallenge layout) or its raw gt file (TRAF,
    DETRAC's XML, KITTI's label file)."""

    name: str
    benchmark: str
    split: str
    path: Path
    info: SeqInfo
    gt: Boxes | None
    rules: EvalRules
    # The dataset's classes, where it has them (ids in gt.cls; detections and outputs use them).
    classes: ClassMap | None = None
    # Ignored regions (DETRAC's, KITTI's DontCare): frame (1-based) and box of each, or None.
    ignored: Boxes | None = None
    # Where the frames are when not in MOTChallenge's img1/ (see FrameFiles).
    frame_files: FrameFiles | None = None

    @property
    def has_gt(self) -> bool:
        return self.gt is not None

    @property
    def server_only(self) -> bool:
        """True where scores can only come from the benchmark server: test splits, no public gt."""
        return self.split == "test" or self.gt is None

    @property
    def folder(self) -> Path | None:
        """The MOTChallenge sequence folder, None for a sequence read from a raw file."""
        return self.path if self.path.is_dir() else None

    @cached_property
    def images(self) -> list[Path]:
        """Frames in img1/ (or seqinfo's imDir, or `frame_files`), sorted by name; empty if
        there are none."""
        if self.frame_files is not None:
            return sorted(self.frame_files.existing().values())
        if self.folder is None:
            return []
        image_dir = self.folder / self.info.im_dir
        if not image_dir.is_dir():
            return []
        suffix = self.info.im_ext.lower()
        return sorted(p for p in image_dir.iterdir() if p.suffix.lower() == suffix and p.is_file())

    def frame_of(self, path: Path) -> int:
        """The 1-based frame an image of `images` holds (MOTChallenge: its number, 000001)."""
        frame = self.frame_files.frame_of(path) if self.frame_files is not None else (
            int(path.stem) if path.stem.isdigit() else None)
        if frame is None:
            raise ValueError(f"{path}: image names must be frame numbers (000001.jpg)")
        return frame

    def det_files(self) -> list[str]:
        """Names of the detection files in det/, sorted."""
        if self.folder is None or not (self.folder / "det").is_dir():
            return []
        return sorted(p.name for p in (self.folder / "det").glob("*.txt") if p.is_file())

    def detections(self, file: str = "det.txt") -> Boxes:
        """Read det/<file>, checking its frames against the sequence length."""
        if self.folder is None:
            raise DataError(self.path, f"{self.name} is a raw gt file: it has no det/ folder")
        path = self.folder / "det" / file
        if not path.is_file():
            present = self.det_files()
            listing = ", ".join(present) if present else "none"
            raise DataError(path, f"detection file not found; det files present: {listing}")
        return read_detections(path, length=self.info.length)
