"""The road network of a scene, sized so that its target density fits in it.

Coordinates are metres. Each street runs along `s`; `lat` is the lateral offset from its centre
line (positive: right as the front camera sees it, down in the top view). Traffic keeps right:
direction +1 (increasing s) uses lanes at lat > 0, direction -1 those at lat < 0. Sidewalks lie
beyond the outer lanes, one zebra crossing cuts across each street, and one bus stop per
direction sits at the curb. The top view stacks parallel streets (a city block seen from a
drone) so that thousands of agents fit in a 16:9 frame; the front view looks down one street.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .agents import LENGTH, SHARE, TYPE_IDS, type_mix
from .presets import SceneSpec

LANE_WIDTH = 3.5
CURB_MARGIN = 0.15  # vehicles keep this far from the centre line and the curb
ZEBRA_WIDTH = 4.0
BLOCK = 10.0  # buildings between two streets of the top view
FRONT_PREFERRED_LENGTH = 110.0  # beyond this a front view adds lanes rather than length
MIN_LENGTH = 40.0
MAX_LANES = 5
SIDEWALK_RANGE = (2.5, 8.0)


@dataclass(frozen=True)
class Layout:
    """Streets, lanes, sidewalks and the stretch of road `[s_start, s_end]` that is simulated."""

    streets: int
    lanes: int  # per direction
    sidewalk: float  # width of each sidewalk
    s_start: float
    s_end: float
    street_y: np.ndarray  # (streets,) lateral position of each centre line
    zebra_s: np.ndarray  # (streets,) centre of each zebra crossing
    stop_s: np.ndarray  # (streets, 2) bus stop of direction +1 and -1

    @property
    def half_road(self) -> float:
        return self.lanes * LANE_WIDTH

    @property
    def half_width(self) -> float:
        """Centre line to the outer edge of a sidewalk."""
        return self.half_road + self.sidewalk

    @property
    def length(self) -> float:
        return self.s_end - self.s_start

    def lane_centre(self, direction: np.ndarray, lane: np.ndarray) -> np.ndarray:
        return np.asarray(direction) * (np.asarray(lane) + 0.5) * LANE_WIDTH

    def lane_of(self, lat: np.ndarray) -> np.ndarray:
        """Lane index (0: next to the centre line) of a lateral position on the road."""
        return np.clip((np.abs(lat) / LANE_WIDTH).astype(np.int64), 0, self.lanes - 1)

    def vehicle_bounds(self, direction: np.ndarray, width: np.ndarray
                       ) -> tuple[np.ndarray, np.ndarray]:
        """Lateral range a vehicle's centre may take: its own half of the road."""
        inner = CURB_MARGIN + width / 2
        outer = self.half_road - CURB_MARGIN - width / 2
        low = np.where(direction > 0, inner, -outer)
        high = np.where(direction > 0, outer, -inner)
        return low, high


def lane_metres_per_vehicle(spec: SceneSpec) -> tuple[float, float]:
    """(Vehicle fraction of agents, mean lane length one vehicle takes at the spec's gap)."""
    probs = type_mix(dict(spec.mix))
    types = np.array(TYPE_IDS)
    vehicle = types != 1
    p_vehicle = float(probs[vehicle].sum())
    if p_vehicle == 0:
        return 0.0, 0.0
    p = probs[vehicle] / p_vehicle
    per = float((p * SHARE[types[vehicle]] * (LENGTH[types[vehicle]] + spec.gap)).sum())
    return p_vehicle, per


def build_layout(spec: SceneSpec, rng: np.random.Generator) -> Layout:
    """Size the road so the target agents fit at the spec's packing; place zebras and stops."""
    p_vehicle, per_vehicle = lane_metres_per_vehicle(spec)
    lane_metres = max(spec.agents * p_vehicle * per_vehicle, 1.0)
    ped_area = spec.agents * (1.0 - p_vehicle) / spec.sidewalk_density
    if spec.view == "front":
        streets = 1
        lanes = int(np.clip(np.ceil(lane_metres / (2 * FRONT_PREFERRED_LENGTH)), 1, MAX_LANES))
        length = max(lane_metres / (2 * lanes), MIN_LENGTH)
        sidewalk = float(np.clip(ped_area / (2 * length), *SIDEWALK_RANGE))
        length = max(length, ped_area / (2 * sidewalk))
    else:
        lanes = 1 if spec.agents < 30 else 2 if spec.agents < 600 else 3
        aspect = spec.width / spec.height
        sidewalk = SIDEWALK_RANGE[0]
        streets, length = 1, MIN_LENGTH
        for _ in range(3):  # sidewalk width and street count depend on each other
            pitch = 2 * (lanes * LANE_WIDTH + sidewalk) + BLOCK
            streets = max(1, int(round(np.sqrt(lane_metres / (2 * lanes * aspect * pitch)))))
            length = max(lane_metres / (2 * lanes * streets), MIN_LENGTH)
            sidewalk = float(np.clip(ped_area / (2 * streets * length), *SIDEWALK_RANGE))
        length = max(length, ped_area / (2 * streets * sidewalk))
    pitch = 2 * (lanes * LANE_WIDTH + sidewalk) + BLOCK
    street_y = (np.arange(streets) - (streets - 1) / 2) * pitch
    if spec.view == "front":
        from .camera import front_near_distance  # the camera decides where the road is seen

        s_start = front_near_distance(lanes * LANE_WIDTH + sidewalk, spec)
    else:
        s_start = 0.0
    s_end = s_start + length
    zebra = s_start + length * (0.35 if spec.view == "front" else rng.uniform(0.3, 0.7, streets))
    stops = np.column_stack([
        s_start + length * rng.uniform(0.55, 0.8, streets),  # direction +1 drives towards s_end
        s_start + length * rng.uniform(0.2, 0.45, streets),
    ])
    return Layout(streets, lanes, sidewalk, float(s_start), float(s_end), street_y,
                  np.broadcast_to(zebra, (streets,)).astype(np.float64), stops)
