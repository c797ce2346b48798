"""TRAF ground truth as the RoadTrack authors released it, and its export to MOTChallenge layout.

Raw format, `<root>/TRAF/raw/<SEQ>_gt.txt`, one line a frame:
    frame, N, x1, y1, w1, h1, id1, ..., xN, yN, wN, hN, idN
(top-left x, y, width, height in pixels; ids start at 0 and are kept as they are). The files
carry no frame rate and no image size: both are inferred (about 640x480; 30 fps by default).

Repeated (frame, id) pairs occur in the real files and are repaired by one documented rule
(`resolve_duplicates`), reported and warned about, never silently.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.optimize import linear_sum_assignment

from .atomic import write_text_atomic
from .boxes import Boxes
from .folders import raw_files
from .integers import exact_ints
from .notices import DuplicateIdWarning, MissingFramesWarning, frame_ranges
from .rules import rules_for
from .seqinfo import LENGTH_SLACK, PLAIN_LENGTH, SeqInfo, infer_seqinfo
from .sequence import Sequence
from .textio import DataError, read_text

BENCHMARK = "TRAF"
RAW_SUFFIX = "_gt.txt"
DOUBLE_ANNOTATION_IOU = 0.5  # a repeat at least this close to the first box is the same agent


# ----------------------------------------------------------------------------- strict parsing


def _raise_bad_token(path: Path, content: list[str], numbers: list[int]) -> None:
    """Slow path, errors only: find the first value that is not a finite number."""
    for line, raw in zip(numbers, content, strict=True):
        for column, part in enumerate(raw.split(","), start=1):
            try:
                value = float(part)
            except ValueError:
                value = None
            if value is None or not np.isfinite(value):
                kind = "a finite number" if value is not None else "a number"
                raise DataError(path, f"value {column}: {part.strip()!r} is not {kind}", line)


def _first(mask: np.ndarray) -> int | None:
    hits = np.flatnonzero(mask)
    return int(hits[0]) if len(hits) else None


def read_traf_raw(path: str | Path) -> Boxes:
    """Parse one raw TRAF file strictly; duplicates are kept (see `resolve_duplicates`).

    Every line must hold 2 + 5N finite numbers, N an integer >= 0; frames are integers >= 1 and
    strictly increasing; ids integers >= 0; widths and heights positive. Errors name the line.
    `Boxes.row` is the index of the data line each box came from.
    """
    path = Path(path)
    text = read_text(path)
    numbers = [n for n, raw in enumerate(text.splitlines(), start=1) if raw.strip()]
    if not numbers:
        raise DataError(path, "file is empty")
    lines = text.splitlines()
    content = [lines[n - 1].strip() for n in numbers]
    content = [raw[:-1] if raw.endswith(",") else raw for raw in content]  # trailing comma

    counts = np.array([raw.count(",") + 1 for raw in content], np.int64)
    tokens = ",".join(content).split(",")
    try:
        values = np.array(tokens, dtype=np.float64)
    except ValueError:
        _raise_bad_token(path, content, numbers)
        raise  # unreachable: _raise_bad_token found the culprit
    if not np.isfinite(values).all():
        _raise_bad_token(path, content, numbers)

    line_no = np.asarray(numbers, np.int64)
    row = _first(counts < 2)
    if row is not None:
        raise DataError(
            path, f"expected 'frame, N, ...', found {counts[row]} value", int(line_no[row])
        )
    starts = np.r_[0, np.cumsum(counts)[:-1]]
    frame, count = values[starts], values[starts + 1]
    # Frames and ids exactly as int64 (never through float64, which merges ids above 2**53).
    frames, row, reason = exact_ints(frame, lambda: np.array(tokens, object)[starts])
    if row is not None:
        found = tokens[starts[row]].strip()
        raise DataError(path, f"frame {found} {reason}", int(line_no[row]))
    row = _first(count != np.round(count))
    if row is not None:
        raise DataError(
            path, f"N (boxes on the line) {count[row]:g} is not an integer", int(line_no[row])
        )
    row = _first(count < 0)
    if row is not None:
        raise DataError(path, f"N = {count[row]:g} is negative", int(line_no[row]))
    row = _first(counts != 2 + 5 * count)
    if row is not None:
        raise DataError(
            path,
            f"N = {count[row]:g} needs 2 + 5*N = {2 + 5 * count[row]:g} values "
            f"(x, y, w, h, id per box), found {counts[row]}",
            int(line_no[row]),
        )
    row = _first(frames < 1)
    if row is not None:
        raise DataError(
            path, f"frame {frames[row]} is below 1 (frames are 1-based)", int(line_no[row])
        )
    row = _first(np.diff(frames) <= 0)
    if row is not None:
        raise DataError(
            path,
            f"frame {frames[row + 1]} does not follow frame {frames[row]} of line "
            f"{line_no[row]} (frames must strictly increase)",
            int(line_no[row + 1]),
        )
    # The length is the last frame: one far beyond the lines there are would size every
    # per-frame array of every stage by it (seqinfo.check_length's bound, for a file of lines).
    if frames[-1] > max(PLAIN_LENGTH, LENGTH_SLACK * len(frames)):
        raise DataError(
            path,
            f"frame {frames[-1]} is far beyond the file's {len(frames)} lines (one a frame): "
            f"above {PLAIN_LENGTH:,} the last frame may be at most {LENGTH_SLACK} times that",
            int(line_no[-1]),
        )

    n_boxes = count.astype(np.int64)
    line_of_box = np.repeat(np.arange(len(counts)), n_boxes)
    rank = np.arange(len(line_of_box)) - np.repeat(np.cumsum(n_boxes) - n_boxes, n_boxes)
    first_value = starts[line_of_box] + 2 + 5 * rank
    block = values[first_value[:, None] + np.arange(5)]  # (boxes, 5): x, y, w, h, id
    ids, bad, reason = exact_ints(block[:, 4], lambda: np.array(tokens, object)[first_value + 4])
    if bad is not None:
        found = tokens[first_value[bad] + 4].strip()
        raise DataError(path, f"box {rank[bad] + 1}: id {found} {reason}",
                        int(line_no[line_of_box[bad]]))
    bad = _first(ids < 0)
    if bad is not None:
        raise DataError(
            path,
            f"box {rank[bad] + 1}: id {ids[bad]} is not an integer >= 0",
            int(line_no[line_of_box[bad]]),
        )
    bad = _first((block[:, 2] <= 0) | (block[:, 3] <= 0))
    if bad is not None:
        raise DataError(
            path,
            f"box {rank[bad] + 1} (id {ids[bad]}): width and height must be positive, "
            f"found w={block[bad, 2]:g} h={block[bad, 3]:g}",
            int(line_no[line_of_box[bad]]),
        )

    absent = np.setdiff1d(np.arange(1, frames[-1] + 1), frames)
    if len(absent):
        warnings.warn(
            MissingFramesWarning(
                f"{path.name}: no line for frame(s) {frame_ranges(absent)} (first line is frame "
                f"{frames[0]}); they are treated as frames without any annotated agent"
            ),
            stacklevel=2,
        )
    return Boxes(
        frame=frames[line_of_box],
        id=ids,
        xywh=block[:, :4].copy(),
        conf=np.ones(len(ids)),
        row=line_of_box,
    )


# ----------------------------------------------------------------------------- duplicates


@dataclass(frozen=True)
class DuplicateReport:
    """What `resolve_duplicates` did to one sequence (all counts are boxes)."""

    sequence: str
    dropped: int = 0  # double annotations removed
    relabelled: int = 0  # boxes of distinct agents given a fresh id
    dropped_frames: tuple[int, ...] = ()
    relabelled_frames: tuple[int, ...] = ()
    new_ids: tuple[tuple[int, int, int], ...] = field(default=())
    # (original id, new id, boxes relabelled), one per new track

    @property
    def changed(self) -> bool:
        return bool(self.dropped or self.relabelled)

    def summary(self) -> str:
        parts = []
        if self.dropped:
            parts.append(
                f"dropped {self.dropped} double annotation(s) (IoU >= "
                f"{DOUBLE_ANNOTATION_IOU} with another box of that id) in frame(s) "
                f"{frame_ranges(self.dropped_frames)}"
            )
        if self.relabelled:
            tracks = "; ".join(f"id {o} -> new id {n}, {k} boxes" for o, n, k in self.new_ids)
            parts.append(
                f"relabelled {self.relabelled} box(es) of distinct agents as "
                f"{len(self.new_ids)} new track(s) [{tracks}] in frame(s) "
                f"{frame_ranges(self.relabelled_frames)}"
            )
        return f"{self.sequence}: repeated (frame, id) pairs: " + ("; ".join(parts) or "none")


def _iou_matrix(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """IoU of every a[i] with every b[j], boxes as x, y, w, h."""
    x1 = np.maximum(a[:, None, 0], b[None, :, 0])
    y1 = np.maximum(a[:, None, 1], b[None, :, 1])
    x2 = np.minimum(a[:, None, 0] + a[:, None, 2], b[None, :, 0] + b[None, :, 2])
    y2 = np.minimum(a[:, None, 1] + a[:, None, 3], b[None, :, 1] + b[None, :, 3])
    inter = np.clip(x2 - x1, 0, None) * np.clip(y2 - y1, 0, None)
    area_a = a[:, 2] * a[:, 3]
    area_b = b[:, 2] * b[:, 3]
    return inter / (area_a[:, None] + area_b[None, :] - inter)


def _split_repeated_id(frames: np.ndarray, xywh: np.ndarray, original: int) -> tuple[
    np.ndarray, np.ndarray
]:
    """Labels for all boxes of one id that repeats somewhere: 0 = the id itself, k > 0 = its
    k-th new track, -1 = dropped double annotation. Boxes come in frame, then file order."""
    labels = np.zeros(len(frames), np.int64)
    prev_labels: np.ndarray = np.zeros(0, np.int64)
    prev_boxes = np.zeros((0, 4))
    created = 0
    bounds = np.flatnonzero(np.r_[True, np.diff(frames) != 0, True])
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        boxes = xywh[a:b]
        iou = _iou_matrix(boxes, boxes)
        double = np.triu(iou >= DOUBLE_ANNOTATION_IOU, k=1).any(axis=0)  # close to an earlier box
        labels[a:b][double] = -1
        live = np.flatnonzero(~double)
        frame_labels = np.full(len(live), -2, np.int64)  # -2: not assigned yet
        if len(prev_labels):
            overlap = _iou_matrix(boxes[live], prev_boxes)
            rows, cols = linear_sum_assignment(-overlap)
            ok = overlap[rows, cols] > 0
            frame_labels[rows[ok]] = prev_labels[cols[ok]]
        for k in np.flatnonzero(frame_labels == -2):  # file order
            if 0 not in frame_labels:
                frame_labels[k] = 0
            else:
                created += 1
                frame_labels[k] = created
        labels[a:b][live] = frame_labels
        prev_labels, prev_boxes = frame_labels, boxes[live]
    return labels, np.arange(1, created + 1)


def resolve_duplicates(
    boxes: Boxes, sequence: str, warn: bool = True
) -> tuple[Boxes, DuplicateReport]:
    """Make (frame, id) unique by one deterministic rule, and report what changed.

    For each id that appears twice in some frame, its boxes are followed frame by frame:
    1. a box whose IoU with an earlier box (file order) of that id in the same frame is
       >= 0.5 is a double annotation of the same agent: dropped;
    2. the other boxes are matched (Hungarian on IoU > 0) to the boxes the id had in the
       previous frame it appeared in, and continue their labels; so whichever box carries
       on the id's track keeps the id, whatever its place in the file;
    3. a box left over takes the id if no box of this frame has it, else a fresh id.
    Fresh ids count up from max_id + 1, by first frame, then original id. TRAF53_7 has id 3
    on two agents in frames 32-290: the long-lived one keeps 3, the other becomes one new
    track. Warns once (DuplicateIdWarning) when anything changed.
    """
    n = len(boxes)
    if n < 2:
        return boxes, DuplicateReport(sequence)
    key = boxes.frame * (int(boxes.id.max()) + 1) + boxes.id
    _, counts = np.unique(key, return_counts=True)
    if (counts < 2).all():
        return boxes, DuplicateReport(sequence)
    uniq, inverse = np.unique(key, return_inverse=True)
    repeated_ids = np.unique(boxes.id[(np.bincount(inverse) > 1)[inverse]])

    label = np.zeros(n, np.int64)
    tracks = []  # (first frame, original id, local label, box indices)
    for original in repeated_ids:
        idx = np.flatnonzero(boxes.id == original)
        idx = idx[np.argsort(boxes.frame[idx], kind="stable")]
        local, created = _split_repeated_id(boxes.frame[idx], boxes.xywh[idx], int(original))
        label[idx] = local
        for k in created:
            members = idx[local == k]
            tracks.append((int(boxes.frame[members].min()), int(original), int(k), members))
    ids = boxes.id.copy()
    new_ids = []
    next_id = int(boxes.id.max()) + 1
    for _first, original, _k, members in sorted(tracks, key=lambda t: t[:3]):
        ids[members] = next_id
        new_ids.append((original, next_id, len(members)))
        next_id += 1
    drop = label == -1
    relabel = label > 0
    keep = ~drop
    fixed = Boxes(
        boxes.frame[keep], ids[keep], boxes.xywh[keep], boxes.conf[keep], boxes.cls[keep],
        boxes.vis[keep], boxes.row[keep],
    )
    report = DuplicateReport(
        sequence,
        dropped=int(drop.sum()),
        relabelled=int(relabel.sum()),
        dropped_frames=tuple(int(x) for x in np.unique(boxes.frame[drop])),
        relabelled_frames=tuple(int(x) for x in np.unique(boxes.frame[relabel])),
        new_ids=tuple(new_ids),
    )
    if warn:
        warnings.warn(DuplicateIdWarning(report.summary()), stacklevel=2)
    return fixed, report


# ----------------------------------------------------------------------------- sequences


def raw_dir(root: str | Path) -> Path:
    return Path(root) / BENCHMARK / "raw"


def list_raw(root: str | Path) -> list[str]:
    """Sequence names (file name without `_gt.txt`) under `<root>/TRAF/raw/`, sorted."""
    folder = raw_dir(root)
    if not folder.is_dir():
        expected = f"{folder}/<SEQ>{RAW_SUFFIX}"
        raise DataError(folder, f"no such folder: expected the raw TRAF files as {expected}")
    return list(raw_files(folder, RAW_SUFFIX))


def raw_path(root: str | Path, name: str) -> Path:
    path = raw_dir(root) / f"{name}{RAW_SUFFIX}"
    if not path.is_file():
        present = list_raw(root)
        listing = ", ".join(present) or "none"
        raise DataError(path, f"no such TRAF sequence; {raw_dir(root)} has: {listing}")
    return path


def load_raw(path: str | Path, fps: float | None = None) -> tuple[Sequence, DuplicateReport]:
    """One raw TRAF file as a Sequence (train split, gt made unique) and its duplicate report."""
    path = Path(path)
    name = path.name[: -len(RAW_SUFFIX)] if path.name.endswith(RAW_SUFFIX) else path.stem
    boxes, report = resolve_duplicates(read_traf_raw(path), name)
    info = infer_seqinfo(name, [boxes], fps=fps, benchmark=BENCHMARK)
    return Sequence(name, BENCHMARK, "train", path, info, boxes, rules_for(BENCHMARK)), report


# ----------------------------------------------------------------------------- export


def seqinfo_text(info: SeqInfo, note: str = "") -> str:
    comment = f"; {note}\n" if note else ""
    return (
        f"{comment}[Sequence]\nname={info.name}\nimDir={info.im_dir}\nframeRate={info.fps:g}\n"
        f"seqLength={info.length}\nimWidth={info.width}\nimHeight={info.height}\n"
        f"imExt={info.im_ext}\n"
    )


def gt_text(boxes: Boxes) -> str:
    """9-column MOTChallenge gt, `frame,id,x,y,w,h,1,-1,1`: consider every box, no class."""
    table = pd.DataFrame(
        {
            "frame": boxes.frame,
            "id": boxes.id,
            "x": boxes.xywh[:, 0],
            "y": boxes.xywh[:, 1],
            "w": boxes.xywh[:, 2],
            "h": boxes.xywh[:, 3],
            "conf": 1,
            "class": -1,
            "visibility": 1,
        }
    )
    return table.to_csv(header=False, index=False, float_format="%.10g", lineterminator="\n")


def export_traf(raw_root: str | Path, out_root: str | Path, fps: float | None = None) -> list[Path]:
    """Write every raw TRAF sequence as `<out_root>/TRAF/train/<SEQ>/{gt/gt.txt, seqinfo.ini}`.

    `raw_root` is the data root holding TRAF/raw/. Duplicates are resolved as in `load_raw`
    (with its warning), so the exported gt has unique (frame, id) pairs, as TrackEval demands.
    Files are written to a temporary name, then renamed. Returns the sequence folders written.
    """
    written = []
    for name in list_raw(raw_root):
        sequence, _ = load_raw(raw_path(raw_root, name), fps=fps)
        folder = Path(out_root) / BENCHMARK / "train" / name
        note = f"written by roadtrack export_traf from {name}{RAW_SUFFIX}"
        if sequence.info.inferred:
            note += f"; inferred: {', '.join(sequence.info.inferred)}"
        write_text_atomic(folder / "gt" / "gt.txt", gt_text(sequence.gt))
        write_text_atomic(folder / "seqinfo.ini", seqinfo_text(sequence.info, note))
        written.append(folder)
    return written
