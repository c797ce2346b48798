"""UA-DETRAC: the benchmark's XML annotations, read strictly, and its sequences.

Layout (the XML beside the sequence's frames, with DETRAC's own image names):
    <root>/DETRAC/<split>/<SEQ>.xml
    <root>/DETRAC/<split>/<SEQ>/img00001.jpg ...
Annotation format:
    <sequence name="MVI_20011">
      <sequence_attribute camera_state="unstable" sence_weather="sunny"/>   (optional)
      <ignored_region><box left= top= width= height=/> ...</ignored_region> (optional)
      <frame density="7" num="1">
        <target_list>
          <target id="1">
            <box left="592.75" top="378.8" width="160.05" height="162.2"/>
            <attribute orientation= speed= trajectory_length= truncation_ratio=
                       vehicle_type="car"/>
            <occlusion>...</occlusion>                                       (optional)
Frames are 1-based (`num`), as ours are. Ignored regions hold in every frame. Every video is
25 fps and 960 x 540 (the first image says otherwise if it does).

Every error names the file and the line of the element to blame. Good files are parsed by
ElementTree's C parser alone; line numbers (which ElementTree does not keep) are found only
when there is an error to report, by a second, expat pass (`_Locator`).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from xml.parsers import expat

import numpy as np

from .boxes import Boxes
from .classes import DETRAC_CLASS_MAP
from .folders import split_folder_named
from .integers import exact_int
from .rules import rules_for
from .seqinfo import LENGTH_SLACK, PLAIN_LENGTH, SeqInfo, _image_size
from .sequence import FrameFiles, Sequence, check_split
from .textio import DataError, read_text

BENCHMARK = "DETRAC"
RAW_SUFFIX = ".xml"
FPS = 25.0
SIZE = (960, 540)
BOX_KEYS = ("left", "top", "width", "height")
# Numeric target attributes: checked where present (only truncation_ratio is used).
NUMERIC_ATTRIBUTES = ("orientation", "speed", "trajectory_length", "truncation_ratio")
VEHICLE_TYPES = {c.name: c.id for c in DETRAC_CLASS_MAP.classes}
# The children each element may have: anything else is a different format, or a typo that
# would otherwise drop data silently.
CHILDREN = {
    "sequence": {"sequence_attribute", "ignored_region", "frame"},
    "ignored_region": {"box"},
    "frame": {"target_list"},
    "target_list": {"target"},
    "target": {"box", "attribute", "occlusion"},
}


class _Locator:
    """Line numbers of elements, found only when an error needs one (ElementTree keeps none)."""

    def __init__(self, path: Path, text: str, root: ET.Element) -> None:
        self.path, self.text, self.root = path, text, root
        self._lines: list[int] | None = None
        self._index: dict[int, int] | None = None

    def line(self, element: ET.Element) -> int | None:
        if self._lines is None:
            # Start tags in document order are the elements of root.iter(), in that order.
            lines: list[int] = []
            parser = expat.ParserCreate()
            parser.StartElementHandler = lambda _name, _attrs: lines.append(
                parser.CurrentLineNumber
            )
            parser.Parse(self.text, True)
            self._lines = lines
            self._index = {id(e): i for i, e in enumerate(self.root.iter())}
        assert self._index is not None
        index = self._index.get(id(element))
        return None if index is None else self._lines[index]

    def error(self, element: ET.Element, message: str) -> DataError:
        return DataError(self.path, message, self.line(element))


def _parse(path: Path, text: str) -> ET.Element:
    try:
        return ET.fromstring(text)
    except ET.ParseError as exc:
        line, column = exc.position
        reason = expat.ErrorString(exc.code) if exc.code else str(exc)
        raise DataError(path, f"not well-formed XML: {reason} (column {column + 1})",
                        line) from None


def _number(where: _Locator, element: ET.Element, key: str, what: str,
            required: bool = True) -> float | None:
    raw = element.get(key)
    if raw is None:
        if not required:
            return None
        raise where.error(element, f"{what}: <{element.tag}> has no {key}=")
    try:
        value = float(raw)
    except ValueError:
        raise where.error(element, f"{what}: {key}={raw!r} is not a number") from None
    if not math.isfinite(value):
        raise where.error(element, f"{what}: {key}={raw!r} is not a finite number")
    return value


def _integer(where: _Locator, element: ET.Element, key: str, what: str) -> int:
    raw = element.get(key)
    if raw is None:
        raise where.error(element, f"{what}: <{element.tag}> has no {key}=")
    value = exact_int(raw)
    if not isinstance(value, int):
        raise where.error(element, f"{what}: {key}={raw!r} {value}")
    return value


def _box(where: _Locator, element: ET.Element, what: str) -> tuple[float, float, float, float]:
    left, top, width, height = [_number(where, element, k, what) for k in BOX_KEYS]
    if width < 0 or height < 0:
        raise where.error(element, f"{what}: width and height must not be negative, found "
                                   f"width={element.get('width')} height={element.get('height')}")
    return left, top, width, height


def _children(where: _Locator, element: ET.Element, what: str) -> list[ET.Element]:
    allowed = CHILDREN[element.tag]
    children = list(element)
    for child in children:
        if child.tag not in allowed:
            raise where.error(child, f"{what}: unexpected <{child.tag}> in <{element.tag}> "
                                     f"(expected {', '.join(f'<{t}>' for t in sorted(allowed))})")
    return children


def _one(where: _Locator, parent: ET.Element, tag: str, what: str) -> ET.Element:
    found = parent.findall(tag)
    if len(found) != 1:
        raise where.error(found[1] if found else parent,
                          f"{what}: expected one <{tag}>, found {len(found)}")
    return found[0]


Target = tuple[int, tuple[float, float, float, float], int, float]  # id, box, class, truncation


def _target_fast(target: ET.Element) -> Target | None:
    """The usual, good target, converted without the checks' overhead (a DETRAC file has tens
    of thousands); None for anything unusual, which `_target_checked` then looks at."""
    box = attribute = None
    try:
        for child in target:
            if child.tag == "box" and box is None:
                box = child.attrib
            elif child.tag == "attribute" and attribute is None:
                attribute = child.attrib
            elif child.tag != "occlusion":
                return None
        tid = int(target.attrib["id"])
        xywh = (float(box["left"]), float(box["top"]), float(box["width"]),
                float(box["height"]))
        class_id = VEHICLE_TYPES[attribute["vehicle_type"].strip().lower()]
        extra = [float(attribute[k]) for k in NUMERIC_ATTRIBUTES if k in attribute]
    except (KeyError, TypeError, ValueError):
        return None
    if tid < 0 or xywh[2] < 0 or xywh[3] < 0 or not all(map(math.isfinite, xywh + tuple(extra))):
        return None
    return tid, xywh, class_id, float(attribute.get("truncation_ratio", 0.0))


def _target_checked(where: _Locator, target: ET.Element, what: str) -> Target:
    """One target, every check made: raises naming the line of the element to blame."""
    tid = _integer(where, target, "id", f"{what}, target")
    who = f"{what}, target {tid}"
    if tid < 0:
        raise where.error(target, f"{who}: id must be 0 or more")
    _children(where, target, who)
    box = _box(where, _one(where, target, "box", who), who)
    attribute = _one(where, target, "attribute", who)
    for key in NUMERIC_ATTRIBUTES:
        _number(where, attribute, key, who, required=False)
    vehicle = attribute.get("vehicle_type")
    if vehicle is None:
        raise where.error(attribute, f"{who}: <attribute> has no vehicle_type=")
    class_id = VEHICLE_TYPES.get(vehicle.strip().lower())
    if class_id is None:
        raise where.error(attribute, f"{who}: unknown vehicle_type {vehicle!r} (known: "
                                     f"{', '.join(VEHICLE_TYPES)})")
    return tid, box, class_id, float(attribute.get("truncation_ratio", 0.0))


@dataclass(frozen=True)
class DetracXml:
    """One DETRAC annotation file: its gt boxes, ignored regions and sequence attributes."""

    path: Path
    name: str  # the <sequence name=...>, else the file's stem
    gt: Boxes
    regions: np.ndarray  # (k, 4) x, y, w, h: ignored in every frame
    frames: int  # number of annotated frames (<frame> elements, with targets or without)
    last_frame: int  # the largest frame num (0 without any <frame>)
    attributes: dict[str, str] = field(default_factory=dict)  # camera_state, sence_weather


def read_detrac_xml(path: str | Path) -> DetracXml:
    """Parse one UA-DETRAC XML file strictly (see the module doc for the format).

    gt: frame = num, id = target id, xywh = the box, conf 1, cls = DETRAC_CLASS_MAP id of
    vehicle_type (any case), vis = 1 - truncation_ratio clipped to [0, 1] (1 without one);
    `row` is the target's index in the file. Frames may come in any order, but not twice.
    """
    path = Path(path)
    text = read_text(path)
    root = _parse(path, text)
    where = _Locator(path, text, root)
    if root.tag != "sequence":
        raise where.error(root, f"root element is <{root.tag}>, expected <sequence>")

    attributes: dict[str, str] = {}
    regions: list[tuple[float, float, float, float]] = []
    frame_of: dict[int, ET.Element] = {}
    frames: list[int] = []
    ids: list[int] = []
    xywh: list[tuple[float, float, float, float]] = []
    cls: list[int] = []
    vis: list[float] = []
    for child in _children(where, root, "sequence"):
        if child.tag == "sequence_attribute":
            attributes.update(child.attrib)
        elif child.tag == "ignored_region":
            for box in _children(where, child, "ignored region"):
                regions.append(_box(where, box, "ignored region"))
        else:
            num = _integer(where, child, "num", "frame")
            what = f"frame {num}"
            if num < 1:
                raise where.error(child, f"{what}: num must be at least 1 (frames are 1-based)")
            if num in frame_of:
                first = where.line(frame_of[num])
                raise where.error(child, f"frame {num} appears twice (first on line {first})")
            frame_of[num] = child
            _number(where, child, "density", what, required=False)
            seen: dict[int, ET.Element] = {}
            lists = _children(where, child, what)
            if len(lists) > 1:
                raise where.error(lists[1], f"{what}: more than one <target_list>")
            for target_list in lists:
                for target in _children(where, target_list, what):
                    tid, box, class_id, truncation = (
                        _target_fast(target) or _target_checked(where, target, what))
                    if tid in seen:
                        first = where.line(seen[tid])
                        raise where.error(target, f"{what}: target id {tid} appears twice "
                                                  f"(first on line {first})")
                    seen[tid] = target
                    frames.append(num)
                    ids.append(tid)
                    xywh.append(box)
                    cls.append(class_id)
                    vis.append(1.0 - truncation)

    # The length is the last frame: one far beyond the frames there are would size every
    # per-frame array of every stage by it (the bound seqinfo.check_length applies).
    if frame_of:
        last = max(frame_of)
        if last > max(PLAIN_LENGTH, LENGTH_SLACK * len(frame_of)):
            raise where.error(frame_of[last], f"frame {last} is far beyond the file's "
                                              f"{len(frame_of)} <frame> elements")
    n = len(frames)
    gt = Boxes.sorted_by_frame(
        frame=np.array(frames, np.int64),
        id=np.array(ids, np.int64),
        xywh=np.array(xywh, np.float64).reshape(n, 4),
        conf=np.ones(n),
        cls=np.array(cls, np.int64),
        vis=np.clip(np.array(vis, np.float64), 0.0, 1.0),
        row=np.arange(n, dtype=np.int64),
    )
    name = root.get("name") or path.stem
    return DetracXml(path, name, gt, np.array(regions, np.float64).reshape(-1, 4),
                     len(frame_of), max(frame_of, default=0), attributes)


def ignored_boxes(regions: np.ndarray, length: int) -> Boxes:
    """Every region on every frame 1..length (id -1, conf 1): the scorer looks them up by frame."""
    k = len(regions)
    if k == 0 or length < 1:
        return Boxes.empty()
    return Boxes(
        frame=np.repeat(np.arange(1, length + 1, dtype=np.int64), k),
        id=np.full(k * length, -1, np.int64),
        xywh=np.tile(regions, (length, 1)),
        conf=np.ones(k * length),
    )


def frame_files(xml_path: Path) -> FrameFiles:
    """DETRAC's frames: `<SEQ>/img00001.jpg` beside the XML file, img00001 being frame 1."""
    return FrameFiles(image_dir(xml_path), prefix="img", digits=5, suffix=".jpg", first=1)


def image_dir(xml_path: Path) -> Path:
    """The sequence's frames: the folder beside its XML file, named like it."""
    return xml_path.with_suffix("")


def split_dir(root: str | Path, split: str) -> Path:
    return Path(root) / BENCHMARK / check_split(split)


def list_sequences(root: str | Path, split: str) -> list[str]:
    """Sequences of a split: its XML files and its frame folders (a folder without XML has no
    gt), sorted."""
    folder = split_dir(root, split)
    if not folder.is_dir():
        raise DataError(folder, f"no such folder: expected the DETRAC {split} sequences as "
                                f"{folder}/<SEQ>{RAW_SUFFIX} (frames in {folder}/<SEQ>/)")
    names = {p.stem for p in folder.glob(f"*{RAW_SUFFIX}") if p.is_file()}
    names |= {p.name for p in folder.iterdir() if p.is_dir() and not p.name.startswith(".")}
    return sorted(names)


def find_sequence(root: str | Path, split: str, name: str) -> Path:
    """The XML path of a sequence (which may be absent where only its frames are there)."""
    path = split_dir(root, split) / f"{name}{RAW_SUFFIX}"
    if not path.is_file() and not image_dir(path).is_dir():
        present = list_sequences(root, split)
        raise DataError(path, f"no such DETRAC sequence; {split} has: "
                              f"{', '.join(present) or 'none'}")
    return path


def load_sequence(path: str | Path, split: str | None = None,
                  fps: float | None = None) -> Sequence:
    """One DETRAC sequence from its XML path (gt None where the file is absent but frames are
    there). Length: the last annotated frame or the number of images, whichever is larger;
    size: the first image's, else 960 x 540; fps: `fps`, else 25."""
    path = Path(path)
    name = path.stem
    split = check_split(split or split_folder_named(path) or "train")
    images = frame_files(path).existing()
    if path.is_file():
        xml = read_detrac_xml(path)
        gt, regions = xml.gt, xml.regions
        last = xml.last_frame
    elif images:
        gt, regions, last = None, np.zeros((0, 4)), 0
    else:
        raise DataError(path, "file not found (and no frames in "
                              f"{image_dir(path)}/)")
    length = max(last, len(images))
    if length < 1:
        raise DataError(path, "no annotated frame and no images: the sequence has no length")
    size = _image_size(next(iter(images.values()))) if images else SIZE
    info = SeqInfo(name, int(length), int(size[0]), int(size[1]),
                   float(fps) if fps is not None else FPS, im_dir=name, im_ext=".jpg")
    return Sequence(name, BENCHMARK, split, path, info, gt, rules_for(BENCHMARK),
                    classes=DETRAC_CLASS_MAP, ignored=ignored_boxes(regions, length),
                    frame_files=frame_files(path))
