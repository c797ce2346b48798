"""The behaviour model's main loop: step vehicles and pedestrians, stops, boarding, arrivals.

One step (dt = 1 / fps):
1. vehicles: IDM along their corridor, lane changes, filtering, hard gap bounds (vehicles.py);
2. pedestrians: social forces, crossing with gap acceptance, walking to a door (pedestrians.py);
3. plans: walkers that reached their crossing point start across; crossers that reached
   the far sidewalk walk on; buses and rickshaws that reached their curb stop dwell, letting
   people off and calling nearby walkers to board; boarders that reach the door end;
4. leavers (past the end of the road) are dropped, arrivals enter (spawn.py), and a slow
   integral controller keeps the number of agents *in view* near the target.
This is the generator's own model, independent of the trackers' motion models, so that a
tracker is not scored on its own assumptions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .agents import BUS_TRUCK, PEDESTRIAN
from .camera import Camera
from .layout import Layout
from .neighbours import Index
from .pedestrians import BOARD_REACH, EDGE, PATIENCE_S, door, sidewalk_band, step_pedestrians
from .presets import SceneSpec
from .spawn import Spawner
from .state import BOARD, CROSS, DRIVE, DWELL, TO_STOP, WALK, Agents
from .vehicles import DECIDE_EVERY, VehicleIndex, lane_slots, step_vehicles
from .visibility import clip_boxes

CONTROL_GAIN = 0.01  # per frame: the controller's time constant is 1 / gain frames
DWELL_S = (4.0, 8.0)
MAX_EXTRA_DWELL = 8.0  # s a vehicle waits beyond its dwell for people still walking to it
BOARD_RADIUS = 15.0  # m along the sidewalk from which walkers answer a stopped vehicle
MIN_BOX_PX = 1.0
ARRIVE_EVERY = 3  # steps between two rounds of arrivals (each lane takes one vehicle a round)


@dataclass(frozen=True)
class Tracks:
    """World state of every agent in every recorded frame (one row each), with its box."""

    frame: np.ndarray
    id: np.ndarray
    type: np.ndarray
    street: np.ndarray
    dir: np.ndarray
    s: np.ndarray
    lat: np.ndarray
    length: np.ndarray
    width: np.ndarray
    height: np.ndarray
    speed: np.ndarray
    mode: np.ndarray
    xywh: np.ndarray  # unclipped image box (NaN: behind the camera)
    depth: np.ndarray  # camera depth, for occlusion order

    def __len__(self) -> int:
        return len(self.frame)


_TRACK_FIELDS = tuple(Tracks.__dataclass_fields__)


def _board_rows(P: Agents, V: Agents) -> np.ndarray:
    """Row in V of the vehicle each pedestrian is walking to (-1: none, or it has gone)."""
    rows = np.full(len(P), -1, np.int64)
    want = P.board >= 0
    if not want.any() or len(V) == 0:
        return rows
    pos = np.searchsorted(V.id, P.board[want])  # V.id ascends: ids grow, rows keep order
    pos = np.minimum(pos, len(V) - 1)
    found = V.id[pos] == P.board[want]
    rows[np.flatnonzero(want)[found]] = pos[found]
    return rows


class Simulation:
    """Runs a scene: call `run()` once; the rng is the scene's only source of randomness."""

    def __init__(self, spec: SceneSpec, layout: Layout, camera: Camera,
                 rng: np.random.Generator) -> None:
        self.spec, self.layout, self.camera, self.rng = spec, layout, camera, rng
        self.dt = spec.dt
        self.spawner = Spawner(spec, layout, rng)
        self.targets = spec.agents * self.spawner.probs  # per type, in view
        self.scale = self._initial_scale()
        world = spec.agents * self.scale
        self.V = self.spawner.initial_vehicles(int(round(world * (1 - self.spawner.ped_share))))
        self.P = self.spawner.initial_pedestrians(int(round(world * self.spawner.ped_share)),
                                                  self.V)
        self.lanes = len(lane_slots(layout)[0])
        self.frame = 0  # the frame being simulated (<= 0: warm-up)
        self.steps = 0
        self.boardings: list[np.ndarray] = []  # (frame, pedestrian id, vehicle id) rows

    def _initial_scale(self) -> float:
        """Agents in the simulated road per agent in view (front: the road runs under the
        camera's near edge, out of view)."""
        if self.spec.view != "front":
            return 1.0
        from .camera import front_near_distance

        near = front_near_distance(self.layout.half_width, self.spec)
        return self.layout.length / max(self.layout.s_end - near + 1.5, 1.0)

    # ------------------------------------------------------------------ one step

    def step(self) -> None:
        V, P, layout, dt = self.V, self.P, self.layout, self.dt
        vindex = VehicleIndex(V, layout.street_y)
        ped_veh = vindex.around(P, layout.street_y)  # rows stay valid while both move
        step_vehicles(V, P, vindex, ped_veh, layout, dt, self.rng,
                      decide=self.steps % DECIDE_EVERY == 0)
        ped_index = Index(np.column_stack([P.s, layout.street_y[P.street] + P.lat]))
        step_pedestrians(P, V, ped_index, vindex, ped_veh, layout, dt, _board_rows(P, V))
        self._crossings()
        self._stops()
        self._leave()
        if self.steps % ARRIVE_EVERY == 0:
            self._arrive()
        self.steps += 1

    def _crossings(self) -> None:
        P, layout = self.P, self.layout
        start = (P.mode == WALK) & np.isfinite(P.cross_s) & ((P.s - P.cross_s) * P.dir >= 0)
        if start.any():
            side = np.where(P.lat[start] >= 0, 1.0, -1.0)
            depth = EDGE + (layout.sidewalk - 2 * EDGE) * self.rng.random(int(start.sum()))
            P.target_lat[start] = -side * (layout.half_road + depth)
            P.goal_s[start] = P.s[start]
            P.timer[start] = self.rng.uniform(*PATIENCE_S, int(start.sum()))
            P.mode[start] = CROSS
            P.cross_s[start] = np.nan
        arrived = ((P.mode == CROSS) & (np.sign(P.lat) == np.sign(P.target_lat))
                   & (np.abs(P.lat) >= layout.half_road + EDGE))
        P.mode[arrived] = WALK
        P.target_lat[arrived] = P.lat[arrived]

    def _stops(self) -> None:
        V, rng, dt = self.V, self.rng, self.dt
        gap = (V.stop_s - V.s) * V.dir - V.length / 2
        to_stop = V.mode == TO_STOP
        passed = to_stop & (gap < -2.0)
        V.mode[passed] = DRIVE
        V.stop_s[passed] = np.nan
        arrive = to_stop & (gap < 1.0) & (gap >= -2.0) & (V.speed < 0.3)
        rows = np.flatnonzero(arrive)
        if len(rows):
            V.mode[rows] = DWELL
            V.timer[rows] = rng.uniform(*DWELL_S, len(rows))
            self._meet(rows)
        dwelling = V.mode == DWELL
        V.timer[dwelling] -= dt
        P = self.P  # after _meet: it may have let people off
        board = _board_rows(P, V)
        waited_for = np.zeros(len(V), bool)
        waited_for[board[(P.mode == BOARD) & (board >= 0)]] = True
        leave = dwelling & (V.timer <= 0) & (~waited_for | (V.timer < -MAX_EXTRA_DWELL))
        V.mode[leave] = DRIVE
        V.stop_s[leave] = np.nan
        # Boarders whose vehicle has gone walk on; those at the door have boarded.
        lost = (P.mode == BOARD) & ((board < 0) | (V.mode[np.maximum(board, 0)] != DWELL))
        if lost.any():
            side = np.where(P.lat[lost] >= 0, 1.0, -1.0)
            low, high = sidewalk_band(self.layout, side)
            P.mode[lost] = WALK
            P.board[lost] = -1
            P.target_lat[lost] = np.clip(P.lat[lost], low, high)
        boarding = (P.mode == BOARD) & (board >= 0)
        if boarding.any():
            door_s, door_l = door(V, board[boarding])
            reached = np.hypot(P.s[boarding] - door_s, P.lat[boarding] - door_l) < BOARD_REACH
            gone = np.zeros(len(P), bool)
            gone[np.flatnonzero(boarding)[reached]] = True
            if gone.any():
                self.boardings.append(np.column_stack([
                    np.full(int(gone.sum()), self.frame), P.id[gone], P.board[gone]]))
                self.P = P.select(~gone)

    def _meet(self, rows: np.ndarray) -> None:
        """Vehicles `rows` just stopped: people step off, and walkers nearby come to board."""
        V, rng = self.V, self.rng
        door_s, door_l = door(V, rows)
        is_bus = V.type[rows] == BUS_TRUCK
        off = np.minimum(rng.poisson(np.where(is_bus, 1.2, 0.4)), np.where(is_bus, 3, 1))
        if off.sum():
            where = np.repeat(np.arange(len(rows)), off)
            spread = rng.uniform(-0.5, 0.5, len(where)) * np.where(is_bus[where], 3.0, 0.5)
            self.P = self.P.concat(self.spawner.alighting(
                door_s[where] + spread, door_l[where], V.street[rows][where]))
        P = self.P
        capacity = np.where(is_bus, 3, 1)
        free = (P.mode == WALK) & (P.board < 0)
        for k, row in enumerate(rows):  # a few vehicles stop per frame at most
            near = free & (P.street == V.street[row]) & (np.sign(P.lat) == V.dir[row])
            near &= np.abs(P.s - V.s[row]) < BOARD_RADIUS
            near &= rng.random(len(P)) < 0.5
            chosen = np.flatnonzero(near)[: capacity[k]]
            P.mode[chosen] = BOARD
            P.board[chosen] = V.id[row]
            P.cross_s[chosen] = np.nan
            free[chosen] = False

    def _leave(self) -> None:
        layout = self.layout
        V = self.V
        gone = np.where(V.dir > 0, V.s - V.length / 2 > layout.s_end,
                        V.s + V.length / 2 < layout.s_start)
        if gone.any():
            self.V = V.select(~gone)
        P = self.P
        out = (P.s < layout.s_start - 1.0) | (P.s > layout.s_end + 1.0)
        if out.any():
            self.P = P.select(~out)

    def _arrive(self) -> None:
        world = self.spec.agents * self.scale
        ped_share = self.spawner.ped_share
        vehicle_target = world * (1 - ped_share)
        wanted = int(np.clip(np.ceil(vehicle_target - len(self.V)), 0, self.lanes))
        if wanted:
            counts = np.bincount(self.V.type, minlength=7)[self.spawner.vehicle_types]
            targets = self.targets[self.spawner.types != PEDESTRIAN] * self.scale
            self.V = self.V.concat(self.spawner.arrivals(self.V, wanted, counts, targets))
        ped_target = world * ped_share
        burst = max(2, int(0.02 * ped_target)) * ARRIVE_EVERY
        wanted = int(np.clip(np.ceil(ped_target - len(self.P)), 0, burst))
        if wanted:
            self.P = self.P.concat(self.spawner.pedestrian_arrivals(self.P, wanted))

    # ------------------------------------------------------------------ the run

    def _boxes(self, A: Agents) -> tuple[np.ndarray, np.ndarray]:
        y = self.layout.street_y[A.street] + A.lat
        return self.camera.project(A.s, y, A.length, A.width, A.height)

    def run(self) -> Tracks:
        spec = self.spec
        warmup = int(round(spec.warmup_s * spec.fps))
        rows: list[dict[str, np.ndarray]] = []
        for step in range(warmup + spec.frames):
            self.frame = step - warmup + 1
            self.step()
            A = self.V.concat(self.P)
            xywh, depth = self._boxes(A)
            clipped = clip_boxes(xywh, spec.width, spec.height)
            seen = (clipped[:, 2] >= MIN_BOX_PX) & (clipped[:, 3] >= MIN_BOX_PX)
            in_view = int(seen.sum())
            self.scale = float(np.clip(
                self.scale * np.exp(CONTROL_GAIN * (spec.agents - in_view) / spec.agents),
                0.5, 4.0))
            if step >= warmup:
                rows.append(self._record(step - warmup + 1, A, xywh, depth))
        return Tracks(**{name: np.concatenate([r[name] for r in rows]) for name in _TRACK_FIELDS})

    def boarded(self) -> np.ndarray:
        """(k, 3) int64: frame, pedestrian id, vehicle id of every boarding in the clip."""
        rows = [b for b in self.boardings if len(b) and b[0, 0] >= 1]
        return np.vstack(rows).astype(np.int64) if rows else np.zeros((0, 3), np.int64)

    def _record(self, frame: int, A: Agents, xywh: np.ndarray, depth: np.ndarray
                ) -> dict[str, np.ndarray]:
        order = np.argsort(A.id, kind="stable")
        values = {
            "frame": np.full(len(A), frame, np.int64), "id": A.id, "type": A.type,
            "street": A.street, "dir": A.dir, "s": A.s, "lat": A.lat, "length": A.length,
            "width": A.width, "height": A.height, "speed": np.hypot(A.vs, A.vl),
            "mode": A.mode, "xywh": xywh, "depth": depth,
        }
        return {name: np.array(value)[order] for name, value in values.items()}
