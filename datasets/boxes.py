"""Columnar boxes of one sequence: the one in-memory form every stage reads and writes."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Boxes:
    """Boxes of one sequence, sorted by frame (stably: file order within a frame).

    Arrays share one length n. `xywh` is top-left x, y, width, height in pixels; frames are
    1-based. `cls` is -1 where the source has no class; `vis` is 1 where it has no visibility.
    `row` is the data row each box came from in its file (for error messages), -1 if none.
    `corners` holds (left, top, right, bottom) exactly as a file in corner format (KITTI) gave
    them: right = left + width is not always exact in floating point, and the class-wise
    scorer must see the corners TrackEval reads. None: derived from `xywh` (see `ltrb`).
    """

    frame: np.ndarray  # (n,) int64
    id: np.ndarray  # (n,) int64; -1 for detections
    xywh: np.ndarray  # (n, 4) float64
    conf: np.ndarray  # (n,) float64: gt "consider" flag, detection score, tracker confidence
    cls: np.ndarray = field(default=None)  # (n,) int64
    vis: np.ndarray = field(default=None)  # (n,) float64
    row: np.ndarray = field(default=None)  # (n,) int64
    corners: np.ndarray | None = None  # (n, 4) float64, exact corners where the file had them

    def __post_init__(self) -> None:
        n = len(self.frame)
        defaults = {"cls": np.full(n, -1, np.int64), "vis": np.ones(n), "row": np.full(n, -1)}
        for name, default in defaults.items():
            if getattr(self, name) is None:
                object.__setattr__(self, name, default)
        for name in ("id", "xywh", "conf", "cls", "vis", "row"):
            if len(getattr(self, name)) != n:
                raise ValueError(f"Boxes.{name} has {len(getattr(self, name))} rows, frame has {n}")
        if self.corners is not None and self.corners.shape != (n, 4):
            raise ValueError(f"Boxes.corners has shape {self.corners.shape}, expected ({n}, 4)")

    @property
    def ltrb(self) -> np.ndarray:
        """(n, 4) left, top, right, bottom: the file's own corners, else x + w and y + h (the
        arithmetic TrackEval uses on xywh boxes)."""
        if self.corners is not None:
            return self.corners
        x, y, w, h = self.xywh.T
        return np.column_stack([x, y, x + w, y + h]) if len(self) else np.zeros((0, 4))

    def __len__(self) -> int:
        return len(self.frame)

    @classmethod
    def empty(cls) -> Boxes:
        return cls(np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((0, 4)), np.zeros(0))

    @staticmethod
    def sorted_by_frame(**columns: np.ndarray) -> Boxes:
        """Build from columns in any order; a stable sort keeps file order within each frame."""
        order = np.argsort(columns["frame"], kind="stable")
        return Boxes(**{name: np.asarray(value)[order] for name, value in columns.items()})

    def select(self, mask: np.ndarray) -> Boxes:
        return Boxes(
            self.frame[mask], self.id[mask], self.xywh[mask], self.conf[mask],
            self.cls[mask], self.vis[mask], self.row[mask],
            None if self.corners is None else self.corners[mask],
        )

    def frame_offsets(self, length: int) -> np.ndarray:
        """Offsets (length + 2,) such that boxes of frame f are [offsets[f], offsets[f + 1])."""
        return np.searchsorted(self.frame, np.arange(length + 2), side="left")

    @property
    def num_frames_with_boxes(self) -> int:
        return int(len(np.unique(self.frame)))
