"""`hog`: OpenCV's built-in HOG + linear SVM people detector (Dalal & Triggs 2005, trained on
INRIA persons), on the CPU, with no weights file. A weak pedestrian detector that needs nothing
but OpenCV: a floor for the learned detectors, and a real image detector for CPU-only runs.

Parameters (the config schema; all go into the fingerprint):
- `win_stride` (8): step of the 64x128 detection window in pixels (at the working scale);
  16 was 1.3x faster and found 94 of the 98 people 8 found on the MOT17 frames here.
- `padding` (8): pixels of padding OpenCV adds around the image, so that windows can reach
  people at the border.
- `scale` (1.05): ratio between pyramid levels; larger is faster and coarser in size.
- `hit_threshold` (0.0): minimum SVM margin of a window to count as a detection.
- `max_width` (960): frames wider than this are downscaled (INTER_AREA) before detection and
  the boxes mapped back to full-resolution pixels; None or 0 keeps the frames as they are.
  The smallest person the detector finds is about 96 px tall *at the working scale* (the
  window is 128 px high with the person inside a 16 px margin), so at 960 px wide a 1920x1080
  frame loses the people under about 190 px. On a 1920x1080 frame (2 cores): 0.10 s at 960,
  0.47 s at 1920, which finds 0.76 of the visible pedestrians >= 100 px against 0.46.
- `nms_iou` (0.45): greedy NMS over the windows of one frame (torchvision's `nms`). OpenCV's
  own rectangle grouping is off (groupThreshold 0): every window above `hit_threshold` is a
  candidate and NMS keeps the best-scoring one, so the scores stay the windows' SVM margins.
- `tight_boxes` (True): the window includes about 16 px of margin around the person on all
  four sides (Dalal & Triggs: the INRIA training windows are 64x128 with about 16 px of margin
  around the person on all four sides), so the reported box is the window less 1/4 of its width on
  each side and 1/8 of its height at the top and the bottom. Tight boxes match MOT's box
  convention: on the MOT17 frames here this lifts recall at IoU 0.5 from 0.21 to 0.78 (the raw
  window is 2.7x the person's area, so its IoU with the person's box is about 0.38).
  False keeps OpenCV's raw windows.

Scores are the SVM margins (about 0 to 4, not probabilities); the class is 1 (COCO person).
Boxes are clipped to the frame. A frame smaller than the 64x128 window (at the working scale)
has no detections (OpenCV 5.1 crashes on some such images rather than finding none).

`input_fingerprint(seq)`: sha256 over the frames' names and the sha256 of each frame file's
bytes, so a changed or added frame recomputes.

OpenCV 5 moved the HOG detector from the main build to the contrib modules: the
`opencv-python-headless` 5.x wheels lack `cv2.HOGDescriptor`, which the 4.x wheels and
`opencv-contrib-python-headless` (5.1 checked) have. Without it the constructor raises a
RuntimeError saying so.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence as Seq
from typing import Any

import numpy as np

from roadtrack.datasets.sequence import Sequence
from roadtrack.harness.detection.base import Detector
from roadtrack.harness.detection.public import check_iou, nms_keep, sha256_file

COCO_PERSON = 1
WINDOW = (64, 128)  # the default people detector's window, width x height
WINDOW_MARGIN = (0.25, 0.125)  # fraction of the window's width, height outside the person


def hog_available() -> bool:
    import cv2

    return hasattr(cv2, "HOGDescriptor")


def _positive_int(name: str, value: Any) -> int:
    if isinstance(value, bool) or int(value) != value or int(value) < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


class HOGDetector(Detector):
    name = "hog"

    def __init__(self, win_stride: int = 8, padding: int = 8, scale: float = 1.05,
                 hit_threshold: float = 0.0, max_width: int | None = 960,
                 nms_iou: float = 0.45, tight_boxes: bool = True) -> None:
        self.win_stride = _positive_int("win_stride", win_stride)
        if isinstance(padding, bool) or int(padding) != padding or int(padding) < 0:
            raise ValueError(f"padding must be an integer >= 0, got {padding!r}")
        self.padding = int(padding)
        if not float(scale) > 1.0:
            raise ValueError(f"scale must be > 1 (the pyramid's step), got {scale!r}")
        self.scale = float(scale)
        self.hit_threshold = float(hit_threshold)
        self.max_width = None if not max_width else _positive_int("max_width", max_width)
        iou = check_iou("nms_iou", nms_iou)
        if iou is None:
            raise ValueError("nms_iou must be a number in [0, 1] (HOG's windows overlap)")
        self.nms_iou = iou
        self.tight_boxes = bool(tight_boxes)
        if not hog_available():
            import cv2

            raise RuntimeError(
                f"OpenCV {cv2.__version__} has no HOG detector (cv2.HOGDescriptor): OpenCV 5 "
                "moved it to the contrib modules; install opencv-contrib-python-headless, or "
                "opencv-python-headless<5")
        self._hog = None

    def _descriptor(self):
        if self._hog is None:
            import cv2

            hog = cv2.HOGDescriptor()
            hog.setSVMDetector(cv2.HOGDescriptor_getDefaultPeopleDetector())
            self._hog = hog
        return self._hog

    def input_fingerprint(self, seq: Sequence) -> str:
        """sha256 over (frame name, sha256 of its bytes) of every frame, in order."""
        digest = hashlib.sha256()
        for path in seq.images:
            digest.update(f"{path.name}\0{sha256_file(path)}\n".encode())
        return digest.hexdigest()

    def detect_image(self, image: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        import cv2

        height, width = image.shape[:2]
        factor = 1.0
        if self.max_width and width > self.max_width:
            factor = self.max_width / width
            image = cv2.resize(image, (self.max_width, max(1, round(height * factor))),
                               interpolation=cv2.INTER_AREA)
        if image.shape[0] < WINDOW[1] or image.shape[1] < WINDOW[0]:
            rects, weights = (), ()  # no window fits (and OpenCV can crash on such images)
        else:
            rects, weights = self._descriptor().detectMultiScale(
                image, hitThreshold=self.hit_threshold, winStride=(self.win_stride,) * 2,
                padding=(self.padding,) * 2, scale=self.scale, groupThreshold=0,
            )
        xywh = np.asarray(rects, np.float64).reshape(-1, 4) / factor
        scores = np.asarray(weights, np.float64).reshape(-1)
        if len(xywh):
            keep = nms_keep(xywh, scores, np.zeros(len(xywh), np.int64), self.nms_iou)
            xywh, scores = xywh[keep], scores[keep]
            order = np.argsort(-scores, kind="stable")
            xywh, scores = xywh[order], scores[order]
        if self.tight_boxes:
            mx, my = WINDOW_MARGIN
            xywh = np.column_stack([xywh[:, 0] + mx * xywh[:, 2], xywh[:, 1] + my * xywh[:, 3],
                                    (1 - 2 * mx) * xywh[:, 2], (1 - 2 * my) * xywh[:, 3]])
        x1 = np.clip(xywh[:, 0], 0, width)
        y1 = np.clip(xywh[:, 1], 0, height)
        x2 = np.clip(xywh[:, 0] + xywh[:, 2], 0, width)
        y2 = np.clip(xywh[:, 1] + xywh[:, 3], 0, height)
        xywh = np.column_stack([x1, y1, x2 - x1, y2 - y1])
        inside = (xywh[:, 2] > 0) & (xywh[:, 3] > 0)
        xywh, scores = xywh[inside], scores[inside]
        return xywh, scores, np.full(len(xywh), COCO_PERSON, np.int64)

    def detect_images(self, images: Seq[np.ndarray]
                      ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        return [self.detect_image(image) for image in images]
