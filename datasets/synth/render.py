"""Optional frames: simple shaded shapes per agent type on a road with lane markings.

Enough for detection and appearance stages to run end to end without downloads: each agent
has its own colour (from its id), types have distinct shapes, far agents are small in the
front view, and agents are drawn far to near, so what hides what matches the gt visibility
(vehicles fill their box; riders and pedestrians a little less of it).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .agents import BICYCLE, BUS_TRUCK, CAR, PEDESTRIAN, THREE_WHEELER, TWO_WHEELER
from .camera import Camera
from .layout import LANE_WIDTH, ZEBRA_WIDTH, Layout
from .visibility import paint_order

SKY, GROUND, BUILDING = (235, 206, 160), (70, 95, 80), (90, 90, 105)
ROAD, SIDEWALK, MARKING = (75, 75, 75), (165, 170, 175), (235, 235, 235)
CENTRE_LINE, BUS_STOP = (40, 200, 230), (30, 180, 240)
SHIFT = 4  # sub-pixel bits for OpenCV's polygon drawing
JPEG_QUALITY = 90


def agent_colour(ids: np.ndarray) -> np.ndarray:
    """A stable, well spread BGR colour per id (Knuth's multiplicative hash to a hue)."""
    import cv2

    hue = ((np.asarray(ids, np.uint64) * np.uint64(2654435761)) % np.uint64(180)).astype(np.uint8)
    sat = (150 + (np.asarray(ids) * 37) % 100).astype(np.uint8)
    hsv = np.stack([hue, sat, np.full_like(hue, 210)], axis=-1)[None]
    return cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR)[0].astype(np.int64)


def _quad(img: np.ndarray, camera: Camera, s0: float, s1: float, l0: float, l1: float,
          y: float, colour: tuple[int, int, int]) -> None:
    """Fill the ground rectangle [s0, s1] x [l0, l1] of the street at lateral offset y."""
    import cv2

    u, v, _ = camera.ground_to_image(np.array([s0, s1, s1, s0]), y + np.array([l0, l0, l1, l1]))
    if not (np.isfinite(u).all() and np.isfinite(v).all()):
        return
    points = np.round(np.column_stack([u, v]) * (1 << SHIFT)).astype(np.int32)
    points = np.clip(points, -(1 << 28), 1 << 28)
    cv2.fillConvexPoly(img, points, colour, lineType=cv2.LINE_AA, shift=SHIFT)


def background(layout: Layout, camera: Camera) -> np.ndarray:
    """The empty scene: sky or buildings, streets, sidewalks, lanes, zebras, bus stops."""
    import cv2

    img = np.empty((camera.height, camera.width, 3), np.uint8)
    img[:] = BUILDING if camera.view == "top" else GROUND
    if camera.view == "front":
        horizon = int(np.clip(camera.height / 2 - camera.focal * np.tan(camera.pitch), 0,
                              camera.height))
        img[:horizon] = SKY
    s0, s1 = layout.s_start - 5.0, layout.s_end + (5.0 if camera.view == "top" else 400.0)
    road, width = layout.half_road, layout.half_width
    for k, y in enumerate(layout.street_y):
        _quad(img, camera, s0, s1, -width, width, y, SIDEWALK)
        _quad(img, camera, s0, s1, -road, road, y, ROAD)
        _quad(img, camera, s0, s1, -0.15, -0.05, y, CENTRE_LINE)
        _quad(img, camera, s0, s1, 0.05, 0.15, y, CENTRE_LINE)
        dashes = np.arange(s0, s1, 9.0)
        for m in range(1, layout.lanes):
            for side in (-1.0, 1.0):
                lat = side * m * LANE_WIDTH
                for d in dashes:
                    _quad(img, camera, d, d + 3.0, lat - 0.07, lat + 0.07, y, MARKING)
        zebra = layout.zebra_s[k]
        for lat in np.arange(-road + 0.25, road, 1.0):
            _quad(img, camera, zebra - ZEBRA_WIDTH / 2, zebra + ZEBRA_WIDTH / 2, lat, lat + 0.5, y,
                  MARKING)
        for direction, stop in zip((1.0, -1.0), layout.stop_s[k], strict=True):
            edge = direction * road
            _quad(img, camera, stop - 6.0, stop + 6.0, min(edge, edge + direction * 0.4),
                  max(edge, edge + direction * 0.4), y, BUS_STOP)
    return cv2.GaussianBlur(img, (3, 3), 0)


def _shade(colour: np.ndarray, factor: float) -> tuple[int, int, int]:
    c = np.clip(colour * factor, 0, 255).astype(int)
    return int(c[0]), int(c[1]), int(c[2])


def _draw_agent(img: np.ndarray, kind: int, box: np.ndarray, colour: np.ndarray,
                top: bool) -> None:
    import cv2

    x0, y0, w, h = (float(v) for v in box)
    x1, y1 = x0 + w, y0 + h
    p = lambda fx, fy: (int(round(x0 + fx * w)), int(round(y0 + fy * h)))  # noqa: E731
    body, dark = _shade(colour, 1.0), _shade(colour, 0.45)
    if top:  # seen from above: a body and, for vehicles, a darker roof
        if kind == PEDESTRIAN:
            centre = p(0.5, 0.5)
            cv2.circle(img, centre, max(1, int(min(w, h) / 2)), body, -1, cv2.LINE_AA)
            cv2.circle(img, centre, max(1, int(min(w, h) / 4)), dark, -1, cv2.LINE_AA)
        else:
            cv2.rectangle(img, p(0, 0), p(1, 1), body, -1)
            cv2.rectangle(img, p(0.25, 0.15), p(0.75, 0.85), dark, -1)
        return
    if kind == PEDESTRIAN:
        cv2.ellipse(img, p(0.5, 0.5), (max(1, int(w * 0.45)), max(1, int(h * 0.3))), 0, 0, 360,
                    body, -1, cv2.LINE_AA)
        cv2.rectangle(img, p(0.25, 0.7), p(0.75, 1.0), dark, -1)
        cv2.circle(img, p(0.5, 0.12), max(1, int(w * 0.3)), (120, 150, 200), -1, cv2.LINE_AA)
    elif kind in (BICYCLE, TWO_WHEELER):
        cv2.rectangle(img, p(0.3, 0.55), p(0.7, 1.0), dark, -1)
        cv2.rectangle(img, p(0.1, 0.2), p(0.9, 0.65), body, -1)
        cv2.circle(img, p(0.5, 0.1), max(1, int(w * 0.22)), (40, 40, 40), -1, cv2.LINE_AA)
    elif kind == THREE_WHEELER:
        cv2.rectangle(img, p(0, 0.3), p(1, 1), (40, 170, 60), -1)
        cv2.rectangle(img, p(0, 0), p(1, 0.35), (20, 20, 20), -1)
        cv2.rectangle(img, p(0.15, 0.35), p(0.85, 0.6), body, -1)
    else:
        cv2.rectangle(img, (int(x0), int(y0)), (int(np.ceil(x1)), int(np.ceil(y1))), body, -1)
        band = (0.1, 0.4) if kind == BUS_TRUCK else (0.05, 0.45)
        cv2.rectangle(img, p(0.1, band[0]), p(0.9, band[1]), dark, -1)
        if kind == CAR or kind == BUS_TRUCK:
            cv2.rectangle(img, p(0.05, 0.9), p(0.25, 1.0), (20, 20, 20), -1)
            cv2.rectangle(img, p(0.75, 0.9), p(0.95, 1.0), (20, 20, 20), -1)


def render_frame(scene, frame: int, base: np.ndarray | None = None) -> np.ndarray:
    """Frame `frame` (1-based) of a SynthScene as a BGR uint8 image."""
    tracks = scene.tracks
    img = (background(scene.layout, scene.camera) if base is None else base).copy()
    a, b = np.searchsorted(tracks.frame, [frame, frame + 1])
    boxes, depth = tracks.xywh[a:b], tracks.depth[a:b]
    colours = agent_colour(tracks.id[a:b])
    top = scene.camera.view == "top"
    limit = 4.0 * max(scene.camera.width, scene.camera.height)
    for k in paint_order(depth):
        box = boxes[k]
        outside = (box[0] > scene.camera.width or box[1] > scene.camera.height
                   or box[0] + box[2] < 0 or box[1] + box[3] < 0)
        if not np.isfinite(box).all() or outside:
            continue
        _draw_agent(img, int(tracks.type[a + k]), np.clip(box, -limit, limit), colours[k], top)
    return img


def write_frames(scene, folder: str | Path) -> list[Path]:
    """Every frame as <folder>/000001.jpg ..., the MOTChallenge image naming."""
    import cv2

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    base = background(scene.layout, scene.camera)
    written = []
    for frame in range(1, scene.info.length + 1):
        path = folder / f"{frame:06d}{scene.info.im_ext}"
        if not cv2.imwrite(str(path), render_frame(scene, frame, base),
                           [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY]):
            raise OSError(f"could not write {path}")
        written.append(path)
    return written
