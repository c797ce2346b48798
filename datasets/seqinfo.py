"""Sequence meta data: read from MOTChallenge `seqinfo.ini`, or inferred (loudly) without one.

Several public copies of MOT15, and every TRAF file, come without `seqinfo.ini`. Length, image
size and frame rate are then inferred from what is there (images, else box extents) and one
`InferredInfoWarning` per sequence says what was guessed, so that a config can override it.
"""

from __future__ import annotations

import configparser
import re
import warnings
from collections.abc import Sequence as SequenceOf
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .boxes import Boxes
from .notices import InferredInfoWarning
from .textio import DataError, read_text

SECTION = "Sequence"
# seqinfo.ini key -> SeqInfo field. The integer keys are required; the others have defaults.
INTEGER_KEYS = {"seqLength": "length", "imWidth": "width", "imHeight": "height", "frameRate": "fps"}

# Resolutions real MOT data comes in, searched by area: box extents snap up to the first that
# holds them. Annotations overshoot the border by a pixel or two (TRAF boxes reach 641 x 482 in
# 640 x 480 frames), hence the tolerance.
COMMON_RESOLUTIONS = ((640, 480), (768, 576), (1242, 375), (1280, 720), (1280, 960), (1920, 1080))
SNAP_TOLERANCE = 0.01  # fraction of the resolution a box may overshoot it by

# Frame rate used when neither seqinfo.ini nor the caller gives one. MOT20 is filmed at 25 fps;
# MOT15/16/17 mostly at 30 (MOT15 varies by sequence: always pass fps when it matters); the
# RoadTrack paper's TRAF videos run at about 30.
DEFAULT_FPS = {"MOT15": 30.0, "MOT16": 30.0, "MOT17": 30.0, "MOT20": 25.0, "TRAF": 30.0}
FALLBACK_FPS = 30.0

# Every stage sizes per-frame arrays by the length, so a seqLength the data cannot back
# (1000000000) must fail here, not as an allocation traceback later. Up to PLAIN_LENGTH frames
# (hours of video) seqLength is believed as is; beyond that, only up to LENGTH_SLACK times the
# last frame that gt, detections or images show.
PLAIN_LENGTH = 100_000
LENGTH_SLACK = 10


@dataclass(frozen=True)
class SeqInfo:
    """What a sequence is: its frame count, image size, frame rate and image folder."""

    name: str
    length: int
    width: int
    height: int
    fps: float
    im_dir: str = "img1"
    im_ext: str = ".jpg"
    inferred: tuple[str, ...] = ()  # names of the fields above that were inferred, not read

    @property
    def size(self) -> tuple[int, int]:
        return self.width, self.height


def _key_line(text: str, key: str) -> int | None:
    """1-based line of `key = ...` in the text (configparser keeps no line numbers)."""
    pattern = re.compile(rf"^\s*{re.escape(key)}\s*[=:]", re.IGNORECASE)
    for number, raw in enumerate(text.splitlines(), start=1):
        if pattern.match(raw):
            return number
    return None


def _section_line(text: str) -> int | None:
    for number, raw in enumerate(text.splitlines(), start=1):
        if raw.strip().lower() == f"[{SECTION.lower()}]":
            return number
    return None


def _parse_error(exc: configparser.Error, text: str) -> tuple[int | None, str]:
    """(line, reason) of a configparser error, without its own 'While reading ...' preamble."""
    lines = text.splitlines()
    if isinstance(exc, configparser.MissingSectionHeaderError):
        return exc.lineno, f"no [{SECTION}] header before the first key"
    if isinstance(exc, configparser.ParsingError) and exc.errors:
        line = exc.errors[0][0]
        found = lines[line - 1].strip() if 0 < line <= len(lines) else exc.errors[0][1]
        return line, f"expected 'key = value', found {found!r}"
    if isinstance(exc, configparser.DuplicateOptionError):
        return exc.lineno, f"{exc.option} is set twice in [{exc.section}]"
    if isinstance(exc, configparser.DuplicateSectionError):
        return exc.lineno, f"section [{exc.section}] appears twice"
    return getattr(exc, "lineno", None), str(exc).splitlines()[0]


def read_seqinfo(path: str | Path) -> SeqInfo:
    """Parse a MOTChallenge `seqinfo.ini`; seqLength, imWidth, imHeight, frameRate are required."""
    path = Path(path)
    text = read_text(path)
    parser = configparser.ConfigParser(interpolation=None)
    try:
        parser.read_string(text, source=str(path))
    except configparser.Error as exc:
        line, reason = _parse_error(exc, text)
        raise DataError(path, f"not a valid seqinfo.ini: {reason}", line) from None
    if not parser.has_section(SECTION):
        found = ", ".join(f"[{s}]" for s in parser.sections()) or "no section"
        raise DataError(path, f"no [{SECTION}] section (found {found})")
    section = parser[SECTION]

    values: dict[str, int] = {}
    for key, field_name in INTEGER_KEYS.items():
        if key not in section:
            raise DataError(path, f"[{SECTION}] has no {key}", _section_line(text))
        raw = section[key].strip()
        try:
            value = int(raw)
        except ValueError:
            line = _key_line(text, key)
            raise DataError(path, f"{key} = {raw!r} is not an integer", line) from None
        if value < 1:
            raise DataError(path, f"{key} = {value} must be at least 1", _key_line(text, key))
        values[field_name] = value
    return SeqInfo(
        name=section.get("name", path.parent.name).strip(),
        length=values["length"],
        width=values["width"],
        height=values["height"],
        fps=float(values["fps"]),
        im_dir=section.get("imDir", "img1").strip(),
        im_ext=section.get("imExt", ".jpg").strip(),
    )


def check_length(path: str | Path, length: int, last_frame: int, seen: str) -> None:
    """Refuse a seqLength far beyond the data: > PLAIN_LENGTH and > LENGTH_SLACK x last_frame.

    `last_frame` is the last frame the data shows, `seen` says where (for the message).
    """
    if length <= max(PLAIN_LENGTH, LENGTH_SLACK * last_frame):
        return
    path = Path(path)
    raise DataError(
        path,
        f"seqLength = {length} is far beyond the data ({seen}): above {PLAIN_LENGTH:,} frames "
        f"it may be at most {LENGTH_SLACK} times the last frame the data shows; fix seqLength "
        "(or delete seqinfo.ini to infer the length)",
        _key_line(read_text(path), "seqLength"),
    )


def snap_resolution(extent_w: float, extent_h: float) -> tuple[int, int]:
    """Smallest common resolution holding a box extent (within tolerance), else the extent."""
    for width, height in sorted(COMMON_RESOLUTIONS, key=lambda wh: wh[0] * wh[1]):
        if extent_w <= width * (1 + SNAP_TOLERANCE) and extent_h <= height * (1 + SNAP_TOLERANCE):
            return width, height
    return int(np.ceil(extent_w)), int(np.ceil(extent_h))


def _image_size(image: Path) -> tuple[int, int]:
    import cv2  # only when there are images: importing OpenCV costs a few tenths of a second

    pixels = cv2.imread(str(image), cv2.IMREAD_UNCHANGED)
    if pixels is None:
        raise DataError(image, "cannot be read as an image")
    return int(pixels.shape[1]), int(pixels.shape[0])


def infer_seqinfo(
    name: str,
    boxes_list: SequenceOf[Boxes],
    images: SequenceOf[Path] | None = None,
    fps: float | None = None,
    *,
    benchmark: str | None = None,
    length: int | None = None,
    size: tuple[int, int] | None = None,
) -> SeqInfo:
    """Meta data for a sequence without seqinfo.ini, warning once with what was inferred.

    length: the caller's, else the larger of the image count and the last frame with a box.
    size: the caller's, else the first image's, else the box extents snapped up to a common
    resolution (a lower bound: boxes rarely touch every border). fps: the caller's, else the
    benchmark default. Explicit arguments are not reported as inferred.
    """
    images = list(images or [])
    boxes_list = [b for b in boxes_list if b is not None]
    inferred: list[str] = []
    notes: list[str] = []
    last_frame = max((int(b.frame.max()) for b in boxes_list if len(b)), default=0)

    if length is None:
        length = max(len(images), last_frame)
        if length == 0:
            raise DataError(name, "no seqinfo.ini, no boxes and no images: cannot infer its length")
        inferred.append("length")
        source = "last frame with a box" if length == last_frame else f"{len(images)} images"
        if images and last_frame > len(images):
            source += f"; only {len(images)} images in {images[0].parent.name}/"
        notes.append(f"length {length} ({source})")

    if size is None:
        if images:
            size = _image_size(images[0])
            notes.append(f"size {size[0]}x{size[1]} (from {images[0].name})")
        else:
            right = max(
                (float((b.xywh[:, 0] + b.xywh[:, 2]).max()) for b in boxes_list if len(b)),
                default=0.0,
            )
            bottom = max(
                (float((b.xywh[:, 1] + b.xywh[:, 3]).max()) for b in boxes_list if len(b)),
                default=0.0,
            )
            if right <= 0 or bottom <= 0:
                raise DataError(name, "no seqinfo.ini, no images, no boxes: cannot infer its size")
            size = snap_resolution(right, bottom)
            notes.append(
                f"size {size[0]}x{size[1]} (box extents reach {right:g}x{bottom:g}, "
                "snapped up to a common resolution)"
            )
        inferred += ["width", "height"]

    if fps is None:
        fps = DEFAULT_FPS.get((benchmark or "").upper(), FALLBACK_FPS)
        inferred.append("fps")
        notes.append(f"fps {fps:g} ({benchmark or 'generic'} default)")

    if inferred:
        warnings.warn(
            InferredInfoWarning(
                f"{name}: no seqinfo.ini; inferred {', '.join(notes)}. "
                "Add a seqinfo.ini or set these in the config to override."
            ),
            stacklevel=2,
        )
    return SeqInfo(
        name, int(length), int(size[0]), int(size[1]), float(fps), inferred=tuple(inferred)
    )
