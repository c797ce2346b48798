"""The agents alive at one instant, as columns (one array per attribute, one row per agent).

Rows are compacted every step (agents that left or boarded are dropped, new ones appended),
so every per-step computation is a batched numpy expression over the live rows.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

# Vehicle modes
DRIVE, TO_STOP, DWELL = 0, 1, 2
# Pedestrian modes
WALK, CROSS, BOARD = 0, 1, 2


@dataclass
class Agents:
    """Live agents. Positions: street, s along it, lat across it; velocities in m/s."""

    id: np.ndarray  # int64, 1-based, never reused: the gt track id
    type: np.ndarray  # int64, agents.TYPE_IDS
    street: np.ndarray  # int64
    dir: np.ndarray  # float64, +1 / -1: travel direction along s (pedestrians: walking)
    s: np.ndarray
    lat: np.ndarray
    vs: np.ndarray  # velocity along s (signed)
    vl: np.ndarray  # velocity across the street
    length: np.ndarray
    width: np.ndarray
    height: np.ndarray
    v0: np.ndarray  # desired speed
    target_lat: np.ndarray  # lane centre, chosen filtering offset, or far sidewalk
    mode: np.ndarray  # int64, DRIVE/TO_STOP/DWELL or WALK/CROSS/BOARD
    stop_s: np.ndarray  # vehicle: where it will stop at the curb (NaN: nowhere)
    cross_s: np.ndarray  # pedestrian: where it will start crossing (NaN: it will not)
    goal_s: np.ndarray  # pedestrian: s of the point it walks to while crossing
    timer: np.ndarray  # vehicle: dwell time left; crossing pedestrian: patience left (s)
    board: np.ndarray  # int64, pedestrian: id of the vehicle it walks to (-1: none)

    def __len__(self) -> int:
        return len(self.id)

    @classmethod
    def empty(cls) -> Agents:
        return cls.new(np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, np.int64),
                       np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0),
                       np.zeros(0), np.zeros(0), np.zeros(0))

    @classmethod
    def new(cls, ids: np.ndarray, types: np.ndarray, street: np.ndarray, direction: np.ndarray,
            s: np.ndarray, lat: np.ndarray, speed: np.ndarray, length: np.ndarray,
            width: np.ndarray, height: np.ndarray, v0: np.ndarray) -> Agents:
        """Agents moving at `speed` along their direction, no plans yet."""
        n = len(ids)
        direction = np.asarray(direction, np.float64)
        return cls(
            id=np.asarray(ids, np.int64), type=np.asarray(types, np.int64),
            street=np.asarray(street, np.int64), dir=direction,
            s=np.asarray(s, np.float64), lat=np.asarray(lat, np.float64),
            vs=direction * speed, vl=np.zeros(n), length=np.asarray(length, np.float64),
            width=np.asarray(width, np.float64), height=np.asarray(height, np.float64),
            v0=np.asarray(v0, np.float64), target_lat=np.asarray(lat, np.float64).copy(),
            mode=np.zeros(n, np.int64), stop_s=np.full(n, np.nan), cross_s=np.full(n, np.nan),
            goal_s=np.asarray(s, np.float64).copy(), timer=np.zeros(n),
            board=np.full(n, -1, np.int64),
        )

    def select(self, mask: np.ndarray) -> Agents:
        return Agents(**{f.name: getattr(self, f.name)[mask] for f in fields(self)})

    def concat(self, other: Agents) -> Agents:
        if len(other) == 0:
            return self
        return Agents(**{f.name: np.concatenate([getattr(self, f.name), getattr(other, f.name)])
                         for f in fields(self)})

    @property
    def speed(self) -> np.ndarray:
        """Speed along the travel direction (vehicles never reverse)."""
        return self.vs * self.dir
