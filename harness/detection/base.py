"""The detection and appearance interfaces: small enough that a user adds a detector (a YOLO
model, say) or an embedder in one file, by subclassing with a `name`.

- `Detector.detect_sequence(seq) -> Boxes`: every detection of one sequence (frame, id -1,
  x, y, w, h, score, cls = COCO category id or -1, or the dataset's own class id where
  `class_map(seq)` says so). Image detectors implement only
  `detect_images` (a batch of BGR uint8 frames) and inherit the frame loop.
- `Embedder.embed(image, boxes) -> (k, d)` L2-normalised appearance vectors of the boxes in one
  frame; `embed_sequence` loops over the frames.
- A sequence with images for only some frames (the MOT17 copy here has 4 to 8 a sequence) is
  run on those, with a MissingImagesWarning that says how many frames went unseen.
- `fingerprint()` returns every parameter that changes the output (and the weights file's
  hash): it goes into the cache key, so changing any of them recomputes.
"""

from __future__ import annotations

import inspect
import warnings
from abc import ABC, abstractmethod
from collections.abc import Sequence as Seq
from typing import Any, ClassVar

import numpy as np

from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.classes import ClassMap
from roadtrack.datasets.notices import MissingImagesWarning
from roadtrack.datasets.sequence import Sequence

DETECTORS: dict[str, type[Detector]] = {}
EMBEDDERS: dict[str, type[Embedder]] = {}


def _constructor_params(obj: Any) -> dict[str, Any]:
    names = [p for p in inspect.signature(type(obj)).parameters if p != "self"]
    return {n: getattr(obj, n) for n in names if hasattr(obj, n)}


def frame_number(path) -> int:
    """MOTChallenge frames are named by number: 000001.jpg is frame 1."""
    try:
        return int(path.stem)
    except ValueError:
        raise ValueError(f"{path}: image names must be frame numbers (000001.jpg)") from None


def _frame_of(seq: Sequence, path) -> int:
    """The frame an image holds: the sequence's naming (DETRAC, KITTI), else its number."""
    frame_of = getattr(seq, "frame_of", None)  # bare stand-ins have only `images`
    return frame_of(path) if frame_of is not None else frame_number(path)


def image_coverage(seq: Sequence) -> tuple[int, int | None]:
    """(frames of the sequence that have an image, its length); length None for a bare stand-in
    without meta data (then every image counts)."""
    frames = {_frame_of(seq, p) for p in seq.images}
    info = getattr(seq, "info", None)
    if info is None:
        return len(frames), None
    return sum(1 <= f <= info.length for f in frames), int(info.length)


def _count(n: int, what: str) -> str:
    return f"{n} {what}" if n == 1 else f"{n} {what}s"


def warn_partial_images(seq: Sequence, who: str, missed: str) -> None:
    """Say, naming the sequence, that images exist for only some of its frames."""
    have, length = image_coverage(seq)
    of = "" if length is None else f" of {length}"
    warnings.warn(MissingImagesWarning(
        f"{seq.name}: images for {have}{of} frames; the {who} saw only those, {missed}"
    ), stacklevel=3)


class Detector(ABC):
    name: ClassVar[str]
    needs_images: ClassVar[bool] = True

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if not inspect.isabstract(cls):
            DETECTORS[cls.name] = cls

    def fingerprint(self) -> dict[str, Any]:
        return {"detector": self.name, **_constructor_params(self)}

    def class_map(self, seq: Sequence) -> ClassMap | None:
        """The class map whose ids the detections' class column holds; None: COCO category
        ids (torchvision's detectors), which reach the dataset's classes via agent types."""
        return None

    def detect_images(self, images: Seq[np.ndarray]
                      ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Per image: boxes (k, 4) xywh px, scores (k,), COCO class ids (k,) or -1."""
        raise NotImplementedError(f"{self.name} does not detect on images")

    batch_size: int = 4

    def detect_sequence(self, seq: Sequence) -> Boxes:
        import cv2

        if not seq.images:
            raise ValueError(f"{seq.name}: detector {self.name!r} needs the frames (img1/), "
                             "and this sequence has none")
        frames, boxes, scores, classes = [], [], [], []
        for start in range(0, len(seq.images), self.batch_size):
            paths = seq.images[start:start + self.batch_size]
            images = []
            for path in paths:
                image = cv2.imread(str(path), cv2.IMREAD_COLOR)
                if image is None:
                    raise ValueError(f"{path}: cannot be read as an image")
                images.append(image)
            for path, (b, s, c) in zip(paths, self.detect_images(images), strict=True):
                frames.append(np.full(len(b), _frame_of(seq, path), np.int64))
                boxes.append(np.asarray(b, np.float64).reshape(-1, 4))
                scores.append(np.asarray(s, np.float64))
                classes.append(np.asarray(c, np.int64))
        have, length = image_coverage(seq)
        if length is not None and have < length:
            warn_partial_images(seq, f"detector {self.name!r}",
                                f"{_count(length - have, 'frame')} without detections")
        n = sum(len(f) for f in frames)
        return Boxes.sorted_by_frame(
            frame=np.concatenate(frames), id=np.full(n, -1, np.int64), xywh=np.vstack(boxes),
            conf=np.concatenate(scores), cls=np.concatenate(classes),
        )


class Embedder(ABC):
    name: ClassVar[str]

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if not inspect.isabstract(cls):
            EMBEDDERS[cls.name] = cls

    def fingerprint(self) -> dict[str, Any]:
        return {"embedder": self.name, **_constructor_params(self)}

    @abstractmethod
    def embed(self, image: np.ndarray, boxes_xywh: np.ndarray) -> np.ndarray:
        """(k, d) float32, each row L2-normalised (zero boxes give zero rows)."""

    def embed_sequence(self, seq: Sequence, detections: Boxes) -> np.ndarray:
        """Features (n, d) aligned with `detections` rows; frames without an image: NaN rows."""
        import cv2

        by_frame = {_frame_of(seq, p): p for p in seq.images}
        out: np.ndarray | None = None
        offsets = detections.frame_offsets(int(detections.frame.max(initial=0)))
        for f in np.unique(detections.frame):
            path = by_frame.get(int(f))
            if path is None:
                continue
            image = cv2.imread(str(path), cv2.IMREAD_COLOR)
            a, b = offsets[f], offsets[f + 1]
            features = self.embed(image, detections.xywh[a:b])
            if out is None:
                out = np.full((len(detections), features.shape[1]), np.nan, np.float32)
            out[a:b] = features
        blind = ~np.isin(detections.frame, list(by_frame))
        if blind.any():
            frames = len(np.unique(detections.frame[blind]))
            warn_partial_images(seq, f"embedder {self.name!r}",
                                f"{_count(int(blind.sum()), 'detection')} in "
                                f"{_count(frames, 'frame')} without features (NaN)")
        return np.zeros((len(detections), 0), np.float32) if out is None else out


def get_detector(name: str, **params: Any) -> Detector:
    return _make(DETECTORS, "detector", name, params)


def get_embedder(name: str, **params: Any) -> Embedder:
    return _make(EMBEDDERS, "embedder", name, params)


def _make(registry: dict, what: str, name: str, params: dict) -> Any:
    if name not in registry:
        raise ValueError(f"unknown {what} {name!r}; known: {', '.join(sorted(registry))}")
    cls = registry[name]
    accepted = set(inspect.signature(cls).parameters)
    unknown = sorted(set(params) - accepted)
    if unknown:
        raise ValueError(f"{what} {name!r} has no parameter {unknown[0]!r}; "
                         f"it takes: {', '.join(sorted(accepted)) or 'none'}")
    return cls(**params)
