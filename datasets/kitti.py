"""KITTI tracking: its label and result text format, read strictly and written, and sequences.

Layout (KITTI's own split names, `training` and `testing`, for our train and test):
    <root>/KITTI/training/label_02/<SEQ>.txt
    <root>/KITTI/training/image_02/<SEQ>/000000.png ...
    <root>/KITTI/training/evaluate_tracking.seqmap.training   (optional: `0000 empty 000000 000154`)
One object a line, space separated (frames are 0-based in the file, 1-based here):
    frame track_id type truncated occluded alpha left top right bottom h w l x y z rotation_y
and, in a tracker's results, an 18th column: its score. `type` is Car, Van, Truck, Pedestrian,
Person (Person_sitting), Cyclist, Tram, Misc or DontCare, in any case.

The conversions are TrackEval's (`Kitti2DBox`), so that scores equal its numbers: values are
read with Python's `float` (numpy's string conversion, bit for bit) and the corners are kept
exactly as read (`Boxes.corners`); a gt box is "difficult" (conf 0: neither counted nor a false
positive when matched) where int(occluded) > 2 or int(truncated) > 0; DontCare rows are ignored
regions; rows with a negative track id that are not DontCare are dropped. Every error names the
file and the line.
"""

from __future__ import annotations

import itertools
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .atomic import write_text_atomic
from .boxes import Boxes
from .classes import KITTI_CLASS_MAP, ClassMap
from .integers import exact_int
from .motfiles import MAX_BOXES_PER_FRAME
from .notices import InferredInfoWarning
from .rules import rules_for
from .seqinfo import LENGTH_SLACK, PLAIN_LENGTH, SeqInfo, _image_size
from .sequence import FrameFiles, Sequence, check_split
from .textio import DataError, read_text

BENCHMARK = "KITTI"
RAW_SUFFIX = ".txt"
LABEL_DIR = "label_02"
IMAGE_DIR = "image_02"
SPLIT_FOLDERS = {"train": "training", "test": "testing"}
FPS = 10.0
SIZE = (1242, 375)  # most KITTI tracking sequences (some are 1224x370, 1238x374, 1241x376)
GT_COLUMNS = (17, 17)
RESULT_COLUMNS = (17, 18)
LAYOUT = ("frame track_id type truncated occluded alpha left top right bottom h w l x y z "
          "rotation_y [score]")
DONTCARE = "dontcare"
# type (lower case) -> KITTI_CLASS_MAP id; Person_sitting is the "person" class.
TYPES = {c.name: c.id for c in KITTI_CLASS_MAP.classes} | {"person_sitting": 5}
# class name -> the type as KITTI writes it
WRITTEN_TYPES = {c.name: c.name.capitalize() for c in KITTI_CLASS_MAP.classes}
# A results line with 18 full-precision values is under this many bytes (the size guard).
MAX_LINE_BYTES = 512
# Columns (0-based) of the values after `type`: truncated, occluded, ..., the score.
TRUNCATED, OCCLUDED, LEFT = 0, 1, 3  # offsets into the float block (file columns 3, 4, 6)


@dataclass(frozen=True)
class _Rows:
    """The rows of a KITTI file, converted, with the line each came from."""

    lines: np.ndarray  # (n,) 1-based line numbers
    frame: np.ndarray  # (n,) int64, as in the file (0-based)
    id: np.ndarray  # (n,) int64
    type: list[str]  # (n,) lower case, as in the file
    values: np.ndarray  # (n, 14 or 15) float64: columns 4..17 (and the score)

    @property
    def class_ids(self) -> np.ndarray:
        """(n,) KITTI_CLASS_MAP id of each row's type, -1 for DontCare."""
        kinds, inverse = np.unique(np.array(self.type, dtype=object).astype(str),
                                   return_inverse=True)
        return np.array([TYPES.get(k, -1) for k in kinds], np.int64)[inverse].reshape(-1)


def _int(path: Path, token: str, what: str, line: int) -> int:
    try:
        return int(token)
    except ValueError:
        value = exact_int(token)  # "3.0" is an integer too, as TrackEval's int(float()) reads it
        if isinstance(value, int):
            return value
        raise DataError(path, f"{what} {token!r} {value}", line) from None


def _floats(path: Path, parts: list[str], line: int) -> list[float]:
    try:
        return list(map(float, parts[3:]))
    except ValueError:
        for column, token in enumerate(parts[3:], start=4):
            try:
                float(token)
            except ValueError:
                raise DataError(path, f"column {column}: {token!r} is not a number",
                                line) from None
        raise  # unreachable: one of them failed


def _parse(path: Path, text: str, columns: tuple[int, int]) -> _Rows:
    """Every line's syntax (widths, numbers, integers, types). The usual file is converted a
    column at a time; only when that fails is it scanned line by line, to name the first bad
    line (`_scan`)."""
    numbered = [(n, parts) for n, raw in enumerate(text.splitlines(), start=1)
                if (parts := raw.split())]
    if not numbered:
        return _Rows(np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, np.int64), [],
                     np.zeros((0, columns[0] - 3)))
    numbers, rows = zip(*numbered, strict=True)
    width = len(rows[0])
    if columns[0] <= width <= columns[1] and all(len(p) == width for p in rows):
        cols = list(zip(*rows, strict=True))
        types = [t.lower() for t in cols[2]]
        try:
            frame = np.array(list(map(int, cols[0])), np.int64)
            track = np.array(list(map(int, cols[1])), np.int64)
            values = np.array(list(map(float, itertools.chain.from_iterable(cols[3:]))))
        except (ValueError, OverflowError):
            pass
        else:
            if all(t in TYPES or t == DONTCARE for t in set(types)):
                return _Rows(np.array(numbers, np.int64), frame, track, types,
                             values.reshape(width - 3, len(rows)).T.copy())
    return _scan(path, text, columns)


def _scan(path: Path, text: str, columns: tuple[int, int]) -> _Rows:
    """Slow path: every line's syntax in file order, raising at the first bad one."""
    lines: list[int] = []
    frames: list[int] = []
    ids: list[int] = []
    types: list[str] = []
    values: list[list[float]] = []
    width = None
    for number, raw in enumerate(text.splitlines(), start=1):
        parts = raw.split()
        if not parts:
            continue
        if not columns[0] <= len(parts) <= columns[1]:
            expected = (f"{columns[0]}" if columns[0] == columns[1]
                        else f"{columns[0]} or {columns[1]}")
            raise DataError(path, f"expected {expected} values, found {len(parts)}; columns: "
                                  f"{LAYOUT}", number)
        if width is None:
            width = len(parts)
        elif len(parts) != width:
            raise DataError(path, f"{len(parts)} values, but the first line has {width} "
                                  "(with and without a score column mixed)", number)
        frames.append(_int(path, parts[0], "frame", number))
        ids.append(_int(path, parts[1], "track id", number))
        kind = parts[2].lower()
        if kind not in TYPES and kind != DONTCARE:
            raise DataError(path, f"unknown type {parts[2]!r} (known: Car, Van, Truck, "
                                  "Pedestrian, Person, Person_sitting, Cyclist, Tram, Misc, "
                                  "DontCare)", number)
        types.append(kind)
        values.append(_floats(path, parts, number))
        lines.append(number)
    n, k = len(lines), (width or columns[0]) - 3
    try:
        frame, track = np.array(frames, np.int64), np.array(ids, np.int64)
    except OverflowError:
        big = next(i for i, (f, t) in enumerate(zip(frames, ids, strict=True))
                   if not (-(2**63) <= f < 2**63 and -(2**63) <= t < 2**63))
        raise DataError(path, "frame or track id does not fit in a 64-bit integer",
                        lines[big]) from None
    return _Rows(np.array(lines, np.int64), frame, track, types,
                 np.array(values, np.float64).reshape(n, k))


def _first(mask: np.ndarray) -> int | None:
    hits = np.flatnonzero(mask)
    return int(hits[0]) if len(hits) else None


def _check_values(path: Path, rows: _Rows, length: int | None, length_source: str) -> None:
    """The per-row value checks; the first bad line (over all of them) is the one named."""
    v = rows.values
    found: list[tuple[int, str]] = []

    def check(mask: np.ndarray, message: Callable[[int], str]) -> None:
        row = _first(mask)
        if row is not None:
            found.append((row, message(row)))

    check(~np.isfinite(v).all(axis=1), lambda r: "values must be finite numbers, found "
          f"{', '.join(repr(float(x)) for x in v[r] if not np.isfinite(x))}")
    check(rows.frame < 0, lambda r: f"frame {rows.frame[r]} is negative (KITTI frames are "
          "0-based)")
    if length is not None:
        check(rows.frame >= length, lambda r: f"frame {rows.frame[r]} is past the sequence's "
              f"last frame {length - 1} (0-based; {length} frames{length_source})")
    else:
        # Without a length the last frame is one: a frame far beyond the lines there are
        # would size every per-frame array of every stage by it (seqinfo.check_length's bound).
        bound = max(PLAIN_LENGTH, LENGTH_SLACK * len(rows.frame))
        check(rows.frame >= bound, lambda r: f"frame {rows.frame[r]} is far beyond the file's "
              f"{len(rows.frame)} lines: above {PLAIN_LENGTH:,} the last frame may be at most "
              f"{LENGTH_SLACK} times that")
    left, top, right, bottom = (v[:, LEFT + i] for i in range(4))
    check(right < left, lambda r: f"right {float(right[r])!r} is left of left "
          f"{float(left[r])!r}")
    check(bottom < top, lambda r: f"bottom {float(bottom[r])!r} is above top "
          f"{float(top[r])!r}")
    if found:
        row, message = min(found)
        raise DataError(path, message, int(rows.lines[row]))


def _check_unique(path: Path, rows: _Rows, keep: np.ndarray, what: str) -> None:
    """An id twice in one frame is an error (TrackEval refuses it too): name both lines."""
    idx = np.flatnonzero(keep)
    if len(idx) < 2:
        return
    order = idx[np.lexsort((idx, rows.id[idx], rows.frame[idx]))]
    same = (np.diff(rows.frame[order]) == 0) & (np.diff(rows.id[order]) == 0)
    k = _first(same)
    if k is not None:
        first, second = rows.lines[order[k]], rows.lines[order[k + 1]]
        raise DataError(path, f"{what} has track id {rows.id[order[k]]} twice in frame "
                              f"{rows.frame[order[k]]} (lines {first} and {second})",
                        int(second))


def _boxes(rows: _Rows, mask: np.ndarray, cls: np.ndarray, conf: np.ndarray,
           vis: np.ndarray, ids: np.ndarray | None = None) -> Boxes:
    corners = rows.values[mask, LEFT:LEFT + 4].copy()
    xywh = np.column_stack([corners[:, :2], corners[:, 2:] - corners[:, :2]])
    return Boxes.sorted_by_frame(
        frame=rows.frame[mask] + 1, id=rows.id[mask] if ids is None else ids, xywh=xywh,
        conf=conf, cls=cls, vis=vis, row=np.flatnonzero(mask), corners=corners,
    )


def _read_labels(path: Path, length: int | None, length_source: str = "") -> tuple[Boxes, Boxes]:
    text = read_text(path)
    rows = _parse(path, text, GT_COLUMNS)
    _check_values(path, rows, length, length_source)
    cls = rows.class_ids
    dontcare = cls < 0
    keep = ~dontcare & (rows.id >= 0)  # TrackEval's remove_negative_ids
    _check_unique(path, rows, keep, "ground truth")
    truncated = np.trunc(rows.values[keep, TRUNCATED])  # TrackEval: astype(int)
    occluded = rows.values[keep, OCCLUDED]
    difficult = (np.trunc(occluded) > 2) | (truncated > 0)
    gt = _boxes(rows, keep, cls[keep], np.where(difficult, 0.0, 1.0),
                np.clip(1.0 - occluded / 3.0, 0.0, 1.0))
    n = int(dontcare.sum())
    regions = _boxes(rows, dontcare, np.full(n, -1, np.int64), np.ones(n), np.ones(n),
                     ids=np.full(n, -1, np.int64))
    return gt, regions


def read_labels(path: str | Path, length: int | None = None) -> tuple[Boxes, Boxes]:
    """(gt, DontCare regions) of a KITTI label file (17 columns), converted as TrackEval does.

    gt: frame = file frame + 1, id = track id, xywh = (left, top, right - left, bottom - top)
    with `corners` = (left, top, right, bottom) exactly as read, cls = KITTI_CLASS_MAP id,
    conf 0 where difficult (int(occluded) > 2 or int(truncated) > 0) else 1, vis =
    1 - occluded / 3 (clipped to [0, 1]). Regions: the DontCare rows (id -1, cls -1, conf 1).
    Rows with a negative track id that are not DontCare are dropped. With `length`, a file
    frame at or past it is an error. An empty file is valid (no objects).
    """
    return _read_labels(Path(path), length)


def read_results(path: str | Path, length: int | None = None) -> Boxes:
    """A tracker's KITTI-format results (17 or 18 columns; the 18th, its score, is conf, else 1).

    Frames, ids, corners and classes are converted as `read_labels` does; rows with a negative
    track id are dropped (as TrackEval does), and a DontCare row is an error (results hold
    objects, not regions). An empty file is valid: the tracker found nothing.
    """
    path = Path(path)
    if length is not None and path.is_file():
        size, limit = path.stat().st_size, max(length, 1) * MAX_BOXES_PER_FRAME * MAX_LINE_BYTES
        if size > limit:
            raise DataError(path, f"is {size:,} bytes, more than the results of a {length}-frame "
                                  f"sequence can be ({limit:,} bytes): not read")
    text = read_text(path)
    rows = _parse(path, text, RESULT_COLUMNS)
    _check_values(path, rows, length, "")
    cls = rows.class_ids
    dontcare = _first(cls < 0)
    if dontcare is not None:
        raise DataError(path, "DontCare in tracker results: DontCare marks gt regions, a "
                              "tracker reports objects", int(rows.lines[dontcare]))
    keep = rows.id >= 0
    _check_unique(path, rows, keep, "tracker results")
    n = int(keep.sum())
    v = rows.values
    conf = v[keep, 14] if v.shape[1] > 14 else np.ones(n)
    return _boxes(rows, keep, cls[keep], conf, np.ones(n))


def _type_names(boxes: Boxes, class_map: ClassMap) -> dict[int, str]:
    names = {}
    for class_id in np.unique(boxes.cls).tolist():
        try:
            name = class_map.name_of(int(class_id))
        except ValueError as exc:
            raise ValueError(f"cannot write KITTI results: {exc}") from None
        if name not in WRITTEN_TYPES:
            raise ValueError(f"cannot write KITTI results: class {name!r} (id {class_id}) is "
                             f"not a KITTI class ({', '.join(WRITTEN_TYPES)})")
        names[class_id] = WRITTEN_TYPES[name]
    return names


def results_text(boxes: Boxes, class_map: ClassMap = KITTI_CLASS_MAP) -> str:
    """Our boxes (1-based frames) as KITTI tracking lines: values a tracker does not estimate
    are KITTI's "unknown" (-1, -10, -1000); corners and score exact (shortest repr)."""
    names = _type_names(boxes, class_map)
    if len(boxes) and int(boxes.frame.min()) < 1:
        raise ValueError(f"cannot write KITTI results: frame {int(boxes.frame.min())} is below 1 "
                         "(frames are 1-based)")
    ltrb = boxes.ltrb
    if not (np.isfinite(ltrb).all() and np.isfinite(boxes.conf).all()):
        raise ValueError("cannot write KITTI results: a box or score is not a finite number")
    lines = [
        f"{f - 1} {i} {names[c]} -1 -1 -10 {l!r} {t!r} {r!r} {b!r} "
        f"-1 -1 -1 -1000 -1000 -1000 -10 {s!r}\n"
        for f, i, c, (l, t, r, b), s in zip(  # noqa: E741
            boxes.frame.tolist(), boxes.id.tolist(), boxes.cls.tolist(), ltrb.tolist(),
            boxes.conf.tolist(), strict=True,
        )
    ]
    return "".join(lines)


def write_results(path: str | Path, boxes: Boxes, class_map: ClassMap = KITTI_CLASS_MAP) -> None:
    """Write tracker outputs as KITTI results (`results_text`), atomically: TrackEval and the
    KITTI devkit read them unchanged. `class_map` names `boxes.cls`; each must be a KITTI class
    (ValueError otherwise). right = left + w, bottom = top + h, unless the boxes carry corners."""
    write_text_atomic(path, results_text(boxes, class_map))


# ----------------------------------------------------------------------------- sequences


def split_dir(root: str | Path, split: str) -> Path:
    return Path(root) / BENCHMARK / SPLIT_FOLDERS[check_split(split)]


def split_of_folder(folder: Path) -> str | None:
    """'train' for a `training` folder, 'test' for `testing`, else None."""
    return {v: k for k, v in SPLIT_FOLDERS.items()}.get(folder.name.lower())


def base_of(label: Path) -> Path:
    """The split folder of a label file: above label_02/, else the label's own folder."""
    return label.parent.parent if label.parent.name == LABEL_DIR else label.parent


def image_dir(label: Path) -> Path:
    return base_of(label) / IMAGE_DIR / label.stem


def frame_files(label: Path) -> FrameFiles:
    """KITTI's frames: image_02/<SEQ>/000000.png, 0-based: 000000.png is frame 1."""
    return FrameFiles(image_dir(label), prefix="", digits=6, suffix=".png", first=0)


def list_sequences(root: str | Path, split: str) -> list[str]:
    """A split's sequences: its label files and its image folders (test has no labels)."""
    folder = split_dir(root, split)
    if not folder.is_dir():
        raise DataError(folder, f"no such folder: expected the KITTI {SPLIT_FOLDERS[split]} "
                                f"sequences as {folder / LABEL_DIR}/<SEQ>{RAW_SUFFIX} (images in "
                                f"{folder / IMAGE_DIR}/<SEQ>/)")
    labels, images = folder / LABEL_DIR, folder / IMAGE_DIR
    names = {p.stem for p in labels.glob(f"*{RAW_SUFFIX}") if p.is_file()} if labels.is_dir() \
        else set()
    if images.is_dir():
        names |= {p.name for p in images.iterdir() if p.is_dir() and not p.name.startswith(".")}
    return sorted(names)


def find_sequence(root: str | Path, split: str, name: str) -> Path:
    """The label path of a sequence (absent where only its images are there: test)."""
    path = split_dir(root, split) / LABEL_DIR / f"{name}{RAW_SUFFIX}"
    if not path.is_file() and not image_dir(path).is_dir():
        present = list_sequences(root, split)
        raise DataError(path, f"no such KITTI sequence; {SPLIT_FOLDERS[split]} has: "
                              f"{', '.join(present) or 'none'}")
    return path


def seqmap_length(base: Path, split: str, name: str) -> tuple[int | None, Path]:
    """(frames of `name` in the split's evaluate_tracking.seqmap, None without a row; the file).

    Rows are `0000 empty 000000 000154`: the 4th value is the number of frames (TrackEval's
    seq_lengths).
    """
    path = base / f"evaluate_tracking.seqmap.{SPLIT_FOLDERS[split]}"
    if not path.is_file():
        return None, path
    for number, raw in enumerate(read_text(path).splitlines(), start=1):
        parts = raw.replace(",", " ").split()
        if not parts or parts[0] != name:
            continue
        if len(parts) < 4:
            raise DataError(path, f"expected 'name empty first last', found {raw.strip()!r}",
                            number)
        value = exact_int(parts[3])
        if not isinstance(value, int) or value < 1:
            why = value if isinstance(value, str) else "is below 1"
            raise DataError(path, f"{name}: number of frames {parts[3]!r} {why}", number)
        return value, path
    return None, path


def load_sequence(label: str | Path, split: str | None = None,
                  fps: float | None = None) -> Sequence:
    """One KITTI sequence from its label path (gt None where there is no label file: test).

    Length: the number of images in image_02/<SEQ>/, else the seqmap's row, else the last
    labelled frame + 1; size: the first image's, else 1242 x 375; fps: `fps`, else 10. What was
    guessed (no images, no seqmap row) is said once, as an InferredInfoWarning.
    """
    label = Path(label)
    name, base = label.stem, base_of(label)
    split = check_split(split or split_of_folder(base) or "train")
    images = frame_files(label).existing()
    length, source = None, ""
    if images:
        length = len(images)
        source = f", {length} images in {image_dir(label)}"
    else:
        length, seqmap = seqmap_length(base, split, name)
        source = f", from {seqmap.name}" if length else ""
    gt = regions = None
    if label.is_file():
        gt, regions = _read_labels(label, length, source)
    elif not images and length is None:
        raise DataError(label, "file not found (and no images, no seqmap row)")
    inferred, notes = [], []
    if length is None:
        last = int(max(gt.frame.max(initial=0), regions.frame.max(initial=0)))  # 1-based
        if last < 1:
            raise DataError(label, "no labelled frame, no images and no seqmap row: the "
                                   "sequence has no length")
        length = last
        inferred.append("length")
        notes.append(f"length {length} (last labelled frame {last - 1} + 1; no row in "
                     f"evaluate_tracking.seqmap.{SPLIT_FOLDERS[split]})")
    if images:
        size = _image_size(next(iter(images.values())))
    else:
        size = SIZE
        inferred += ["width", "height"]
        notes.append(f"size {size[0]}x{size[1]} (KITTI's usual size: no images in "
                     f"{image_dir(label)})")
    if notes:
        warnings.warn(InferredInfoWarning(
            f"{name}: inferred {', '.join(notes)}. Add the images (or the seqmap), or set "
            "these in the config to override."), stacklevel=2)
    info = SeqInfo(name, int(length), int(size[0]), int(size[1]),
                   float(fps) if fps is not None else FPS, im_dir=f"{IMAGE_DIR}/{name}",
                   im_ext=".png", inferred=tuple(inferred))
    return Sequence(name, BENCHMARK, split, label, info, gt, rules_for(BENCHMARK),
                    classes=KITTI_CLASS_MAP,
                    ignored=regions if regions is not None else Boxes.empty(),
                    frame_files=frame_files(label))
