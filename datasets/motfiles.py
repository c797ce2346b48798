"""Readers and writer for MOTChallenge text files: ground truth, detections, tracker outputs.

Column layouts (see shared/docs/conventions.md):
- gt, 9 columns (MOT16/17/20): frame, id, x, y, w, h, conf, class, visibility
- gt, 10 columns (MOT15):      frame, id, x, y, w, h, conf, wx, wy, wz (no class)
- det, 7 to 11 columns:        frame, -1, x, y, w, h, score[, ...]; a class id, if any, in column 8
- tracker output, 6 to 10:     frame, id, x, y, w, h[, conf, ...]
Every check failure raises DataError naming the file and line; a row of the wrong width is told
which columns the file should have. Frames and ids are read as exact int64 (never via float64,
which merges ids above 2**53), and a tracker output far larger than its sequence can hold is
refused before it is read.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from .atomic import write_text_atomic
from .boxes import Boxes
from .textio import DataError, Table, read_table

GT_COLUMNS = (9, 10)
DET_COLUMNS = (7, 11)
RESULT_COLUMNS = (6, 10)
# The columns by name, for the message about a row of the wrong width.
GT_LAYOUT = (
    "frame, id, x, y, w, h, conf, class, visibility (9, MOT16/17/20) "
    "or frame, id, x, y, w, h, conf, -1, -1, -1 (10, MOT15)"
)
DET_LAYOUT = "frame, -1, x, y, w, h, score[, class or -1, -1, -1, ...]"
RESULT_LAYOUT = "frame, id, x, y, w, h[, conf, class, -1, -1]"
FRAME_AND_ID = {0: "frame", 1: "id"}

# A tracker output holds at most this many boxes a frame, each on a line of at most this many
# bytes (10 full-precision floats: about 250): generous bounds (dense synth scenes have 3,000
# agents, real lines about 110 bytes) that a file far larger than its sequence can hold breaks.
MAX_BOXES_PER_FRAME = 10_000
MAX_LINE_BYTES = 256


def _first(mask: np.ndarray) -> int | None:
    hits = np.flatnonzero(mask)
    return int(hits[0]) if len(hits) else None


def _check_integer(table: Table, column: int, name: str, minimum: int | None) -> np.ndarray:
    """The column as int64: exact where read as an integer column, else checked floats."""
    if column in table.ints:
        values = table.ints[column]
    else:
        floats = table.values[:, column]
        # Beyond 2**53 a float64 is no longer a safe integer (and int64 overflows further on).
        row = _first((floats != np.round(floats)) | (np.abs(floats) > 2.0**53))
        if row is not None:
            raise table.error(row, f"{name} {floats[row]:g} is not an integer")
        values = floats.astype(np.int64)
    if minimum is not None:
        row = _first(values < minimum)
        if row is not None:
            raise table.error(row, f"{name} {values[row]} is below {minimum}")
    return values


def _check_size(path: Path, length: int | None) -> None:
    """Refuse, before reading it, a tracker output too large for a `length`-frame sequence."""
    if length is None or not path.is_file():
        return  # read_text says what is wrong with a missing file
    size = path.stat().st_size
    limit = max(length, 1) * MAX_BOXES_PER_FRAME * MAX_LINE_BYTES
    if size > limit:
        raise DataError(
            path,
            f"is {size:,} bytes, more than a tracker output of a {length}-frame sequence can "
            f"be ({length} frames x {MAX_BOXES_PER_FRAME:,} boxes x {MAX_LINE_BYTES} bytes a "
            f"line = {limit:,} bytes): not a tracker output for this sequence (not read)",
        )


def _check_frames(table: Table, frames: np.ndarray, length: int | None) -> None:
    if length is not None:
        row = _first(frames > length)
        if row is not None:
            last = f"the sequence's last frame {length}"
            raise table.error(row, f"frame {frames[row]} is past {last}")


def _check_sizes(table: Table) -> None:
    w, h = table.values[:, 4], table.values[:, 5]
    row = _first((w <= 0) | (h <= 0))
    if row is not None:
        found = f"w={w[row]:g} h={h[row]:g}"
        raise table.error(row, f"box width and height must be positive, found {found}")


def check_unique_ids(table: Table, frames: np.ndarray, ids: np.ndarray, what: str) -> None:
    """Raise naming both lines if an id appears twice in one frame (TrackEval refuses it too)."""
    if len(frames) < 2:
        return
    order = np.lexsort((np.arange(len(ids)), ids, frames))
    same = (np.diff(frames[order]) == 0) & (np.diff(ids[order]) == 0)
    k = _first(same)
    if k is not None:
        first, second = int(order[k]), int(order[k + 1])
        raise DataError(
            table.path,
            f"{what} has id {ids[first]} twice in frame {frames[first]} "
            f"(lines {table.line_of(first)} and {table.line_of(second)})",
            table.line_of(second),
        )


def read_gt(path: str | Path, length: int | None = None) -> Boxes:
    """Ground truth. A 9-column file carries class and visibility; a 10-column one does not."""
    table = read_table(
        path, min_cols=GT_COLUMNS[0], max_cols=GT_COLUMNS[1], int_cols=FRAME_AND_ID,
        layout=GT_LAYOUT,
    )
    v = table.values
    if not (table.ncols == table.ncols[0]).all():
        row = _first(table.ncols != table.ncols[0])
        found = f"row has {table.ncols[row]} values, the first row {table.ncols[0]}"
        raise table.error(row, f"{found}; columns: {GT_LAYOUT}")
    frames = _check_integer(table, 0, "frame", 1)
    ids = _check_integer(table, 1, "id", 0)
    _check_frames(table, frames, length)
    _check_sizes(table)
    check_unique_ids(table, frames, ids, "ground truth")
    has_class = table.ncols[0] == 9
    cls = _check_integer(table, 7, "class", None) if has_class else np.full(len(v), -1, np.int64)
    vis = v[:, 8] if has_class else np.ones(len(v))
    return Boxes.sorted_by_frame(
        frame=frames, id=ids, xywh=v[:, 2:6], conf=v[:, 6], cls=cls, vis=vis,
        row=np.arange(len(v)),
    )


def read_detections(path: str | Path, length: int | None = None) -> Boxes:
    """Detections (MOTChallenge det.txt). Unsorted files are fine (MOT17's FRCNN ones are)."""
    table = read_table(
        path, min_cols=DET_COLUMNS[0], max_cols=DET_COLUMNS[1], allow_empty=True,
        int_cols={0: "frame"}, layout=DET_LAYOUT,
    )
    v = table.values
    frames = _check_integer(table, 0, "frame", 1)
    _check_frames(table, frames, length)
    _check_sizes(table)
    cls = np.full(len(v), -1, np.int64)
    if v.shape[1] > 7:
        # Column 8 holds a class id in detector outputs that have one; MOT15 files put a
        # world coordinate (or -1) there, which is not an integer class and is ignored.
        col = v[:, 7]
        is_class = (table.ncols > 7) & (col == np.round(col)) & (col >= 0) & (col <= 2.0**53)
        cls[is_class] = col[is_class].astype(np.int64)
    return Boxes.sorted_by_frame(
        frame=frames, id=np.full(len(v), -1, np.int64), xywh=v[:, 2:6], conf=v[:, 6],
        cls=cls, row=np.arange(len(v)),
    )


def read_results(path: str | Path, length: int | None = None, classes: bool = False) -> Boxes:
    """A tracker's output for one sequence. An empty file is valid: the tracker found nobody.

    `classes`: read the 8th value as the box's class (class-wise scoring); otherwise it is
    MOT15's world x, never looked at, and every class is -1.

    With `length`, a file larger than such a sequence can hold (`_check_size`) is refused from
    its size alone: a stray or sparse multi-GB file would otherwise cost minutes and many GB.
    """
    _check_size(Path(path), length)
    table = read_table(
        path, min_cols=RESULT_COLUMNS[0], max_cols=RESULT_COLUMNS[1], allow_empty=True,
        int_cols=FRAME_AND_ID, layout=RESULT_LAYOUT,
    )
    v = table.values
    frames = _check_integer(table, 0, "frame", 1)
    ids = _check_integer(table, 1, "id", 0)
    _check_frames(table, frames, length)
    _check_sizes(table)
    check_unique_ids(table, frames, ids, "tracker output")
    conf = np.where(table.ncols > 6, v[:, 6], 1.0) if len(v) else np.zeros(0)
    cls = _result_classes(table) if classes else np.full(len(v), -1, np.int64)
    return Boxes.sorted_by_frame(
        frame=frames, id=ids, xywh=v[:, 2:6], conf=conf, cls=cls, row=np.arange(len(v)),
    )


def _result_classes(table: Table) -> np.ndarray:
    """The class column (8th) of a result file: -1 where absent; else a whole number >= -1."""
    v = table.values
    if not len(v):
        return np.zeros(0, np.int64)
    cls = np.where(table.ncols > 7, v[:, 7] if v.shape[1] > 7 else -1.0, -1.0)
    bad = _first(~np.isfinite(cls) | (cls != np.round(cls)) | (cls < -1))
    if bad is not None:
        raise DataError(table.path, f"class (8th value) must be a whole number >= -1 (-1: none), "
                        f"got {cls[bad]!r}", table.line_of(bad))
    return cls.astype(np.int64)


def write_results(path: str | Path, boxes: Boxes) -> None:
    """Write a tracker output `frame,id,x,y,w,h,conf,class,-1,-1` that TrackEval reads unchanged.

    The class (the MOTChallenge class column, -1 for none) is each track's dataset class, for
    class-wise scoring. Written to a temporary file, then renamed, so an interrupted run never
    leaves half a file. Frames and ids are written exactly: through float64 (fast) only where
    that cannot round.
    """
    fmt = "%d,%d,%.3f,%.3f,%.3f,%.3f,%.6g,%d,-1,-1"
    text = io.StringIO()
    if len(boxes) == 0 or max(np.abs(boxes.frame).max(), np.abs(boxes.id).max()) < 2**52:
        np.savetxt(text, np.column_stack([boxes.frame, boxes.id, boxes.xywh, boxes.conf,
                                          boxes.cls]), fmt=fmt)
    else:  # a record array keeps int64 columns (three times slower)
        rows = np.empty(len(boxes), [("frame", np.int64), ("id", np.int64)]
                        + [(c, np.float64) for c in ("x", "y", "w", "h", "conf")]
                        + [("cls", np.int64)])
        rows["frame"], rows["id"], rows["conf"] = boxes.frame, boxes.id, boxes.conf
        rows["cls"] = boxes.cls
        for k, c in enumerate(("x", "y", "w", "h")):
            rows[c] = boxes.xywh[:, k]
        np.savetxt(text, rows, fmt=fmt)
    write_text_atomic(path, text.getvalue())
