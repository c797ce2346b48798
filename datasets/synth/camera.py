"""Cameras: world boxes (metres) to image boxes (pixels), batched over agents.

front: a pinhole camera on a pole above the centre line at s = 0, looking down the street and
    pitched down, so far agents are small and near ones large (boxes scale with 1 / depth).
    An agent's box is the image extent of its 3-D cuboid (its 8 corners projected).
top: an orthographic camera looking straight down (a drone); s runs left to right, the
    lateral axis top to bottom, one scale for both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .layout import Layout
from .presets import SceneSpec

HFOV_DEG = 70.0
PITCH_DEG = 12.0
NEAR_MARGIN = 1.1  # the road's whole width is in view this far before the image bottom
MIN_DEPTH = 0.5  # metres in front of the camera a corner must be to be projected
TOP_MARGIN_PX = 8


def _focal(spec: SceneSpec) -> float:
    return spec.width / 2 / np.tan(np.radians(HFOV_DEG) / 2)


def front_near_distance(half_width: float, spec: SceneSpec) -> float:
    """Ground distance where the image bottom meets the road (the whole width in view)."""
    return max(8.0, NEAR_MARGIN * half_width * _focal(spec) / (spec.width / 2))


@dataclass(frozen=True)
class Camera:
    view: str
    width: int
    height: int
    focal: float = 0.0  # front: pixels
    pitch: float = 0.0  # front: radians, down
    elevation: float = 0.0  # front: metres above the road
    scale: float = 0.0  # top: pixels per metre
    origin: tuple[float, float] = (0.0, 0.0)  # top: world (s, y) at pixel (0, 0)

    def project(self, s: np.ndarray, y: np.ndarray, length: np.ndarray, width: np.ndarray,
                height: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Unclipped image boxes (n, 4) xywh and depth (n,) of axis-aligned agent cuboids.

        Depth (of the nearest corner) orders occlusion, smaller in front; boxes reaching
        behind the camera are NaN.
        """
        if self.view == "top":
            x0 = (s - length / 2 - self.origin[0]) * self.scale
            y0 = (y - width / 2 - self.origin[1]) * self.scale
            xywh = np.column_stack([x0, y0, length * self.scale, width * self.scale])
            return xywh, -height  # from above, the tallest is nearest (unused: no occlusion)
        signs = np.array([-0.5, 0.5])
        cs = s[:, None, None, None] + length[:, None, None, None] * signs[:, None, None]
        cy = y[:, None, None, None] + width[:, None, None, None] * signs[None, :, None]
        cz = height[:, None, None, None] * np.array([0.0, 1.0])[None, None, :]
        cs, cy, cz = np.broadcast_arrays(cs, cy, cz)
        u, v, depth = self.ground_to_image(cs.reshape(len(s), 8), cy.reshape(len(s), 8),
                                           cz.reshape(len(s), 8))
        behind = (depth < MIN_DEPTH).any(axis=1)
        x0, x1 = u.min(axis=1), u.max(axis=1)
        y0, y1 = v.min(axis=1), v.max(axis=1)
        xywh = np.column_stack([x0, y0, x1 - x0, y1 - y0])
        xywh[behind] = np.nan
        return xywh, depth.min(axis=1)  # the nearest corner: painter's order for occlusion

    def ground_to_image(self, s: np.ndarray, y: np.ndarray, z: np.ndarray | float = 0.0
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pixel (u, v) and camera depth of world points (s, y, z); any shapes, broadcast."""
        s, y, z = np.broadcast_arrays(np.asarray(s, float), np.asarray(y, float),
                                      np.asarray(z, float))
        if self.view == "top":
            return ((s - self.origin[0]) * self.scale, (y - self.origin[1]) * self.scale,
                    -z)
        dz = z - self.elevation
        cos, sin = np.cos(self.pitch), np.sin(self.pitch)
        depth = s * cos - dz * sin
        down = -s * sin - dz * cos
        safe = np.maximum(depth, 1e-6)
        u = self.width / 2 + self.focal * y / safe
        v = self.height / 2 + self.focal * down / safe
        return u, v, depth


def build_camera(spec: SceneSpec, layout: Layout) -> Camera:
    if spec.view == "front":
        focal = _focal(spec)
        pitch = np.radians(PITCH_DEG)
        half_vfov = np.arctan(spec.height / 2 / focal)
        near = front_near_distance(layout.half_width, spec)
        elevation = near * np.tan(pitch + half_vfov)  # the bottom ray meets the road at `near`
        return Camera("front", spec.width, spec.height, focal=float(focal), pitch=float(pitch),
                      elevation=float(elevation))
    extent_s = layout.length
    y_low = float(layout.street_y.min() - layout.half_width)
    y_high = float(layout.street_y.max() + layout.half_width)
    scale = min((spec.width - 2 * TOP_MARGIN_PX) / extent_s,
                (spec.height - 2 * TOP_MARGIN_PX) / (y_high - y_low))
    origin_s = layout.s_start - (spec.width / scale - extent_s) / 2
    origin_y = y_low - (spec.height / scale - (y_high - y_low)) / 2
    return Camera("top", spec.width, spec.height, scale=float(scale),
                  origin=(float(origin_s), float(origin_y)))
