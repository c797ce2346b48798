"""Agent types of the generator: body size, desired speed and driving parameters per type.

Type ids are those of `roadtrack.trackers.agents.AgentType` (1 pedestrian ... 6 bus/truck),
copied here rather than imported: datasets/ never depends on trackers/, and the gt `class`
column then carries the very ids the tracker's per-type parameters are indexed by.
Sizes are metres (length along the road, width across it, height), speeds m/s, accelerations
m/s^2. Values are typical of mixed Asian urban traffic (the RoadTrack paper's TRAF videos).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

PEDESTRIAN, BICYCLE, TWO_WHEELER, THREE_WHEELER, CAR, BUS_TRUCK = 1, 2, 3, 4, 5, 6
TYPE_IDS = (PEDESTRIAN, BICYCLE, TWO_WHEELER, THREE_WHEELER, CAR, BUS_TRUCK)
TYPE_NAMES = {
    PEDESTRIAN: "pedestrian", BICYCLE: "bicycle", TWO_WHEELER: "two_wheeler",
    THREE_WHEELER: "three_wheeler", CAR: "car", BUS_TRUCK: "bus_truck",
}
VEHICLE_TYPES = (BICYCLE, TWO_WHEELER, THREE_WHEELER, CAR, BUS_TRUCK)
FREE_LATERAL_TYPES = (BICYCLE, TWO_WHEELER)  # filter between lanes instead of keeping one
STOPPING_TYPES = (THREE_WHEELER, BUS_TRUCK)  # pull up at the curb to pick passengers up


@dataclass(frozen=True)
class TypeParams:
    """One agent type. `share` is the lane width fraction it occupies (two-wheelers: half)."""

    length: float
    width: float
    height: float
    size_sd: float  # relative standard deviation of the three sizes
    speed: float  # desired speed (IDM v0 or the pedestrian's preferred speed)
    speed_sd: float
    accel: float  # IDM maximum acceleration a
    decel: float  # IDM comfortable deceleration b
    headway: float  # IDM safe time headway T, s
    jam_gap: float  # IDM jam distance s0, m
    lateral_speed: float  # the fastest it moves across the road
    share: float


TYPES: dict[int, TypeParams] = {
    PEDESTRIAN: TypeParams(0.5, 0.5, 1.70, 0.05, 1.35, 0.20, 0.0, 0.0, 0.0, 0.0, 1.4, 0.0),
    BICYCLE: TypeParams(1.8, 0.6, 1.70, 0.05, 4.5, 0.8, 1.0, 1.5, 1.0, 1.0, 1.0, 0.5),
    TWO_WHEELER: TypeParams(2.0, 0.8, 1.50, 0.06, 11.0, 2.0, 2.5, 2.5, 0.8, 1.0, 1.5, 0.5),
    THREE_WHEELER: TypeParams(2.7, 1.4, 1.80, 0.04, 8.0, 1.2, 1.2, 2.0, 1.2, 1.5, 1.0, 1.0),
    CAR: TypeParams(4.5, 1.8, 1.50, 0.06, 12.5, 2.0, 1.5, 2.5, 1.3, 2.0, 1.0, 1.0),
    BUS_TRUCK: TypeParams(11.0, 2.5, 3.20, 0.08, 10.0, 1.2, 0.9, 2.0, 1.6, 2.5, 0.8, 1.0),
}


def _column(name: str) -> np.ndarray:
    """Per-type parameter as an array indexed by type id (index 0 unused)."""
    out = np.zeros(max(TYPES) + 1)
    for type_id, params in TYPES.items():
        out[type_id] = getattr(params, name)
    return out


LENGTH, WIDTH, HEIGHT = _column("length"), _column("width"), _column("height")
SIZE_SD, SPEED, SPEED_SD = _column("size_sd"), _column("speed"), _column("speed_sd")
ACCEL, DECEL, HEADWAY, JAM_GAP = (_column(n) for n in ("accel", "decel", "headway", "jam_gap"))
LATERAL_SPEED, SHARE = _column("lateral_speed"), _column("share")
MAX_SIZE = 1.2  # agents are at most this much larger than their type's nominal size
MAX_LENGTH = float(LENGTH.max() * MAX_SIZE)


def is_vehicle(types: np.ndarray) -> np.ndarray:
    return np.asarray(types) != PEDESTRIAN


def is_free_lateral(types: np.ndarray) -> np.ndarray:
    return np.isin(types, FREE_LATERAL_TYPES)


def sample_bodies(rng: np.random.Generator, types: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Length, width, height and desired speed of new agents of `types`, drawn per agent."""
    types = np.asarray(types, np.int64)
    n = len(types)
    size = np.clip(1.0 + SIZE_SD[types] * rng.standard_normal(n), 2 - MAX_SIZE, MAX_SIZE)
    height_jitter = np.clip(1.0 + SIZE_SD[types] * rng.standard_normal(n), 2 - MAX_SIZE,
                            MAX_SIZE)
    speed = SPEED[types] + SPEED_SD[types] * np.clip(rng.standard_normal(n), -2.0, 2.0)
    speed = np.maximum(speed, 0.4 * SPEED[types])
    return LENGTH[types] * size, WIDTH[types] * size, HEIGHT[types] * height_jitter, speed


def type_mix(fractions: dict[int, float]) -> np.ndarray:
    """Normalised probabilities over TYPE_IDS from {type id: weight}."""
    weights = np.array([float(fractions.get(t, 0.0)) for t in TYPE_IDS])
    if weights.sum() <= 0 or (weights < 0).any():
        raise ValueError(f"type mix needs non-negative weights with a positive sum: {fractions}")
    return weights / weights.sum()
