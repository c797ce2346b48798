"""`public`: the detections a benchmark ships with a sequence (`det/<file>`), optionally filtered.

- `file` (default "det.txt"): the file in the sequence's det/ folder (MOT15 also has
  det_frcnn.txt). Boxes, scores and classes are kept as read (class -1 where the file has none).
- `min_score` (default None: keep all): keep detections with score >= it. Score scales differ
  between files (MOT15's ACF runs from about -1 to 85, FRCNN's from 0 to 1), so there is no
  useful default.
- `nms_iou` (default None: no NMS): greedy non-maximum suppression per frame and class at this
  IoU (torchvision's `batched_nms` on CPU tensors; one call for the whole sequence, the frame and
  class forming the group key). Applied after `min_score`. Kept boxes stay in file order.

`input_fingerprint(seq)` is the sha256 of the det file's bytes: the cache calls it (where a
source has it) beside `fingerprint()`, so editing the file recomputes.
"""

from __future__ import annotations

import hashlib

import numpy as np

from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.classes import ClassMap
from roadtrack.datasets.sequence import Sequence
from roadtrack.datasets.textio import DataError
from roadtrack.harness.detection.base import Detector


def sha256_file(path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def nms_keep(xywh: np.ndarray, scores: np.ndarray, groups: np.ndarray, iou: float) -> np.ndarray:
    """Indices kept by greedy NMS within each group (frame and class), in ascending order.

    Boxes are xywh px; IoU is computed on continuous corners (x, y, x + w, y + h), no +1.
    """
    if len(xywh) == 0:
        return np.zeros(0, np.int64)
    import torch
    from torchvision.ops import batched_nms

    xywh = np.asarray(xywh, np.float64)
    corners = np.column_stack([xywh[:, :2], xywh[:, :2] + xywh[:, 2:]])
    _, group_ids = np.unique(np.asarray(groups), return_inverse=True, axis=0)
    keep = batched_nms(
        torch.from_numpy(corners), torch.from_numpy(np.asarray(scores, np.float64)),
        torch.from_numpy(group_ids.reshape(-1).astype(np.int64)), float(iou),
    )
    return np.sort(keep.numpy().astype(np.int64))


def check_iou(name: str, value: float | None) -> float | None:
    if value is not None and not 0.0 <= float(value) <= 1.0:
        raise ValueError(f"{name} must be in [0, 1], got {value!r}")
    return None if value is None else float(value)


class PublicDetections(Detector):
    name = "public"
    needs_images = False

    def __init__(self, file: str = "det.txt", min_score: float | None = None,
                 nms_iou: float | None = None) -> None:
        if not isinstance(file, str) or not file or "/" in file or "\\" in file:
            raise ValueError(f"file must be a file name inside det/, got {file!r}")
        self.file = file
        self.min_score = None if min_score is None else float(min_score)
        self.nms_iou = check_iou("nms_iou", nms_iou)

    def describe(self) -> str:
        """How tables name these detections: 'public det_frcnn.txt'."""
        extra = [f"min score {self.min_score:g}"] if self.min_score is not None else []
        extra += [f"NMS IoU {self.nms_iou:g}"] if self.nms_iou is not None else []
        return f"public {self.file}" + (f" ({', '.join(extra)})" if extra else "")

    def _path(self, seq: Sequence):
        if seq.folder is None:
            raise DataError(seq.path, f"{seq.name} is a raw gt file: it has no det/ folder")
        return seq.folder / "det" / self.file

    def class_map(self, seq: Sequence) -> ClassMap | None:
        """A dataset's own detection files use its own class ids (MOT17's have none: -1)."""
        return seq.classes

    def input_fingerprint(self, seq: Sequence) -> str:
        """sha256 of det/<file>'s bytes."""
        path = self._path(seq)
        if not path.is_file():
            seq.detections(self.file)  # raises the DataError listing the det files present
        return sha256_file(path)

    def detect_sequence(self, seq: Sequence) -> Boxes:
        self._path(seq)
        boxes = seq.detections(self.file)
        if self.min_score is not None:
            boxes = boxes.select(boxes.conf >= self.min_score)
        if self.nms_iou is not None and len(boxes):
            keep = nms_keep(boxes.xywh, boxes.conf,
                            np.column_stack([boxes.frame, boxes.cls]), self.nms_iou)
            boxes = boxes.select(keep)
        return boxes
