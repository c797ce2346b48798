"""Tracker outputs drawn on a sequence's frames, to see what the numbers mean.

A box's colour is a pure function of its id, so one target keeps its colour across frames,
runs and machines, and an identity switch shows as a change of colour. Where the dataset has
classes the tag reads `id class` (`12 car`), and its ignored regions are shaded grey: boxes
there are not scored.
"""

from __future__ import annotations

import colorsys
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path

import cv2
import numpy as np

from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.classes import ClassMap

Frame = tuple[int, Path, np.ndarray]  # frame number, source image, drawn image

GOLDEN = 0.618033988749895  # hue step: consecutive ids land far apart on the colour wheel
GT_COLOUR = (255, 255, 255)
IGNORED_COLOUR = (128, 128, 128)
IGNORED_ALPHA = 0.45
FONT = cv2.FONT_HERSHEY_SIMPLEX
FONT_SCALE = 0.5
BOX_THICKNESS = 2
LIMIT = 1 << 15  # coordinates are clipped here: OpenCV rejects values beyond its fixed point


def id_colour(track_id: int) -> tuple[int, int, int]:
    """The BGR colour of an id: golden-ratio hue steps, bright and saturated."""
    hue = (int(track_id) * GOLDEN) % 1.0
    r, g, b = colorsys.hsv_to_rgb(hue, 0.85, 0.95)
    return int(round(b * 255)), int(round(g * 255)), int(round(r * 255))


def render_tracks(
    images: Sequence[Path | None], outputs: Boxes, out: Path, *, mp4: bool = False,
    fps: float = 10.0, gt: Boxes | None = None, classes: ClassMap | None = None,
    ignored: Boxes | None = None,
) -> list[Path]:
    """Draw `outputs` (and thin white `gt`) on each frame; `images[i]` is frame i + 1.
    With `classes`, each tag names the box's class; `ignored` regions are shaded.

    Frames whose image is missing (None, or no such file: real data ships a few frames) are
    skipped. Writes `out/<frame:06d>.png` per frame, or with `mp4` the single video `out`.
    Returns the paths written.
    """
    frames = _drawn_frames(images, outputs, gt, classes, ignored)
    if mp4:
        return _write_mp4(frames, Path(out), fps)
    return _write_pngs(frames, Path(out))


def _drawn_frames(
    images: Sequence[Path | None], outputs: Boxes, gt: Boxes | None,
    classes: ClassMap | None = None, ignored: Boxes | None = None,
) -> Iterator[Frame]:
    """Yield (frame number, image path, drawn image) for every frame that has an image."""
    offsets = outputs.frame_offsets(len(images))
    gt_offsets = gt.frame_offsets(len(images)) if gt is not None else None
    ignored_offsets = ignored.frame_offsets(len(images)) if ignored is not None else None
    names = {c.id: c.name for c in classes.classes} if classes is not None else None
    for index, path in enumerate(images):
        if path is None or not Path(path).is_file():
            continue
        frame = index + 1
        image = read_image(Path(path))
        if ignored is not None:
            draw_ignored(image, ignored.xywh[ignored_offsets[frame]:ignored_offsets[frame + 1]])
        if gt is not None:
            rows = slice(gt_offsets[frame], gt_offsets[frame + 1])
            draw_gt(image, gt.xywh[rows], gt.conf[rows])
        rows = slice(offsets[frame], offsets[frame + 1])
        labels = None if names is None else [names.get(int(c), "") for c in outputs.cls[rows]]
        draw_boxes(image, outputs.xywh[rows], outputs.id[rows], labels)
        yield frame, Path(path), image


def read_image(path: Path) -> np.ndarray:
    """Decode from bytes (works for any path name); a ValueError names a file it cannot read."""
    data = np.fromfile(path, dtype=np.uint8)
    image = cv2.imdecode(data, cv2.IMREAD_COLOR) if data.size else None
    if image is None:
        raise ValueError(f"cannot decode image {path}")
    return image


def _corners(xywh: np.ndarray) -> np.ndarray:
    """(n, 4) integer x1, y1, x2, y2 pixel corners (x2, y2 inclusive, as cv2 draws them)."""
    xyxy = np.column_stack([xywh[:, :2], xywh[:, :2] + xywh[:, 2:] - 1]) if len(xywh) else xywh
    return np.clip(np.rint(np.nan_to_num(xyxy)), -LIMIT, LIMIT).astype(np.int64).reshape(-1, 4)


def draw_gt(image: np.ndarray, xywh: np.ndarray, consider: np.ndarray) -> None:
    """Thin white boxes for the ground truth the scorer considers (flag != 0), in place."""
    for x1, y1, x2, y2 in _corners(xywh[np.asarray(consider) != 0]):
        cv2.rectangle(image, (int(x1), int(y1)), (int(x2), int(y2)), GT_COLOUR, 1)


def draw_ignored(image: np.ndarray, xywh: np.ndarray) -> None:
    """Ignored regions shaded grey, in place (blended, so what is under them still shows)."""
    if not len(xywh):
        return
    shade = image.copy()
    for x1, y1, x2, y2 in _corners(xywh):
        cv2.rectangle(shade, (int(x1), int(y1)), (int(x2), int(y2)), IGNORED_COLOUR, -1)
    cv2.addWeighted(shade, IGNORED_ALPHA, image, 1 - IGNORED_ALPHA, 0, dst=image)


def draw_boxes(image: np.ndarray, xywh: np.ndarray, ids: np.ndarray,
               labels: list[str] | None = None) -> None:
    """Boxes in their id's colour with the id (and the class, `labels`) on a tag above the
    box, in place."""
    labels = labels if labels is not None else [""] * len(ids)
    for (x1, y1, x2, y2), track_id, label in zip(_corners(xywh), ids, labels, strict=True):
        colour = id_colour(int(track_id))
        cv2.rectangle(image, (int(x1), int(y1)), (int(x2), int(y2)), colour, BOX_THICKNESS)
        _draw_tag(image, f"{int(track_id)} {label}".strip(), int(x1), int(y1), colour)


def _draw_tag(image: np.ndarray, text: str, x: int, y: int, colour: tuple[int, int, int]) -> None:
    """The id on a filled tag just above (x, y); inside the box when the box touches the top."""
    (width, height), baseline = cv2.getTextSize(text, FONT, FONT_SCALE, 1)
    top = y - height - baseline - 2 if y - height - baseline - 2 >= 0 else y
    cv2.rectangle(image, (x - 1, top), (x + width + 2, top + height + baseline + 2), colour, -1)
    cv2.putText(image, text, (x + 1, top + height + 1), FONT, FONT_SCALE, (0, 0, 0), 1,
                cv2.LINE_AA)


def _write_pngs(frames: Iterable[Frame], folder: Path) -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for frame, _, image in frames:
        path = folder / f"{frame:06d}.png"
        ok, data = cv2.imencode(".png", image)
        if not ok:
            raise RuntimeError(f"cannot encode frame {frame} as PNG for {path}")
        path.write_bytes(data.tobytes())
        written.append(path)
    return written


def _write_mp4(frames: Iterable[Frame], path: Path, fps: float) -> list[Path]:
    """One mp4v video; every frame must have the first frame's size (a sequence's do)."""
    writer: cv2.VideoWriter | None = None
    size = (0, 0)
    try:
        for _, source, image in frames:
            if writer is None:
                size = (image.shape[1], image.shape[0])
                writer = _open_writer(path, fps, size)
            if (image.shape[1], image.shape[0]) != size:
                raise ValueError(f"image {source} is {image.shape[1]}x{image.shape[0]}, "
                                 f"the video's frames are {size[0]}x{size[1]}")
            writer.write(image)
    finally:
        if writer is not None:
            writer.release()
    return [path] if writer is not None else []


def _open_writer(path: Path, fps: float, size: tuple[int, int]) -> cv2.VideoWriter:
    path.parent.mkdir(parents=True, exist_ok=True)
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), float(fps), size)
    if not writer.isOpened():
        raise RuntimeError(f"cannot open an mp4v video writer for {path}")
    return writer
