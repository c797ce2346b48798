"""How pedestrians move: social forces (Helbing & Molnar 1995), crossing, walking to a vehicle.

Each pedestrian relaxes towards a desired velocity (time constant TAU) and is pushed by
exponential repulsions from its nearest pedestrians (anisotropic: what is ahead matters more)
and from the rectangles of nearby vehicles. Desired velocities:
- WALK: along its sidewalk, keeping a lateral lane of its own;
- CROSS: straight to a point on the far sidewalk, at the zebra or anywhere between vehicles.
  Gap acceptance, as in dense Asian traffic: it steps in front of a vehicle when the driver
  can still stop comfortably (reaction time, then the vehicle's comfortable deceleration),
  never beside a vehicle; after waiting out its patience (PATIENCE_S) it also steps in front
  of vehicles that would have to brake hard. So people cross between the cars of a jam, and
  drivers brake for them (vehicles.py treats a pedestrian in or entering a corridor as an
  obstacle);
- BOARD: to the door of a bus or rickshaw dwelling at the curb; reaching it ends its track.
Positions are then clamped (walkers stay on their sidewalk) and pushed out of vehicles.
"""

from __future__ import annotations

import numpy as np

from .agents import DECEL
from .layout import Layout
from .neighbours import Index, gather
from .state import BOARD, CROSS, WALK, Agents
from .vehicles import VehicleIndex

TAU = 0.5  # s, relaxation time towards the desired velocity
A_PED, B_PED, LAMBDA = 2.1, 0.3, 0.35  # m/s^2, m, anisotropy
A_VEH, B_VEH = 4.0, 0.35
RADIUS = 0.25
K_PED, PED_RANGE = 8, 3.0
K_TRAFFIC, TRAFFIC_RANGE = 16, 35.0  # vehicles a crossing pedestrian looks out for
REACTION_S = 0.7  # s: the reaction time a crossing pedestrian grants drivers
PATIENCE_S = (1.5, 5.0)  # s a crossing pedestrian waits for a comfortable gap
EDGE = 0.3  # walkers keep this far from the curb and the building line
MAX_SPEED_FACTOR = 1.3
BOARD_REACH = 0.6  # metres from the door at which a pedestrian has boarded


def door(V: Agents, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The curb-side door of vehicles `rows`: middle of the side facing the sidewalk."""
    side = V.dir[rows]
    return V.s[rows], V.lat[rows] + side * (V.width[rows] / 2 + 0.15)


def sidewalk_band(layout: Layout, side: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    near, far = layout.half_road + EDGE, layout.half_width - EDGE
    return np.where(side > 0, near, -far), np.where(side > 0, far, -near)


def _unit(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    norm = np.maximum(np.hypot(x, y), 1e-9)
    return x / norm, y / norm


def desired_velocity(P: Agents, V: Agents, vindex: VehicleIndex, street_y: np.ndarray,
                     board_rows: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Where each pedestrian wants to go; crossers waiting for traffic use up their patience
    (P.timer, seconds) and then go anyway, expecting drivers to stop."""
    ds_goal = np.where(P.mode == WALK, P.dir * 3.0, P.goal_s - P.s)
    dl_goal = np.clip(P.target_lat - P.lat, -1.5, 1.5)
    boarding = (P.mode == BOARD) & (board_rows >= 0)
    if boarding.any():
        door_s, door_l = door(V, board_rows[boarding])
        ds_goal[boarding] = door_s - P.s[boarding]
        dl_goal[boarding] = door_l - P.lat[boarding]
    walking = P.mode == WALK
    dl_goal = np.where(walking, np.clip(0.5 * dl_goal, -0.4, 0.4), dl_goal)
    ux, uy = _unit(ds_goal, dl_goal)
    speed = np.where(P.mode == WALK, P.v0,
                     np.minimum(P.v0, np.hypot(ds_goal, dl_goal) / TAU + 0.05))
    des_s, des_l = ux * speed, uy * speed
    crossing = np.flatnonzero(P.mode == CROSS)
    if len(crossing) and len(V):
        crossers = P.select(crossing)
        j = vindex.traffic(crossers, street_y, K_TRAFFIC, TRAFFIC_RANGE)
        beside, arriving = _conflicts(crossers, V, j)
        patient = P.timer[crossing] > 0
        wait = beside | (arriving & patient)
        P.timer[crossing[wait]] -= dt
        des_s[crossing[wait]] = 0.0
        des_l[crossing[wait]] = 0.0
    return des_s, des_l


def _conflicts(P: Agents, V: Agents, j: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per crossing pedestrian: a vehicle beside it in its path; one arriving that could not
    stop comfortably in time."""
    ok = (j >= 0) & (gather(V.street, j, -1) == P.street[:, None])
    heading = np.sign(P.target_lat - P.lat)[:, None]
    band_low = P.lat[:, None] - RADIUS + np.minimum(0.0, heading * 1.2)
    band_high = P.lat[:, None] + RADIUS + np.maximum(0.0, heading * 1.2)
    lj, wj = gather(V.lat, j), gather(V.width, j)
    overlap = (lj + wj / 2 > band_low) & (lj - wj / 2 < band_high)
    vdir, speed, length = gather(V.dir, j), gather(V.speed, j), gather(V.length, j)
    decel = DECEL[gather(V.type, j, 0).astype(np.int64)]
    ahead_of_front = (P.s[:, None] - gather(V.s, j)) * vdir - length / 2
    beside = (ahead_of_front > -length - 0.5) & (ahead_of_front < 0.3)
    # A driver who can still stop comfortably (after a reaction time) is expected to.
    cannot_stop = speed ** 2 / (2 * np.maximum(decel, 0.5)) + speed * REACTION_S + 1.0
    arriving = (ahead_of_front >= 0.3) & (ahead_of_front < cannot_stop)
    ok &= overlap
    return (ok & beside).any(axis=1), (ok & arriving).any(axis=1)


def _pedestrian_forces(P: Agents, y: np.ndarray, index: Index) -> tuple[np.ndarray, np.ndarray]:
    j = index.query(np.column_stack([P.s, y]), K_PED + 1, PED_RANGE)
    rows = np.arange(len(P))[:, None]
    ok = (j >= 0) & (j != rows) & (gather(P.street, j, -1) == P.street[:, None])
    dx = P.s[:, None] - gather(P.s, j)
    dy = P.lat[:, None] - gather(P.lat, j)
    dist = np.maximum(np.hypot(dx, dy), 1e-6)
    nx, ny = dx / dist, dy / dist
    ex, ey = _unit(P.vs, P.vl)
    cos_phi = -(ex[:, None] * nx + ey[:, None] * ny)  # 1: the other is straight ahead
    weight = LAMBDA + (1 - LAMBDA) * (1 + cos_phi) / 2
    magnitude = np.where(ok, A_PED * np.exp((2 * RADIUS - dist) / B_PED) * weight, 0.0)
    return (magnitude * nx).sum(axis=1), (magnitude * ny).sum(axis=1)


def _rect_offsets(P: Agents, V: Agents, j: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Offset (ds, dl) of each pedestrian from the nearest point of each neighbour vehicle's
    rectangle, and the penetration depths along s and lat (positive: inside, radius included)."""
    cs, cl = gather(V.s, j), gather(V.lat, j)
    hs, hl = gather(V.length, j) / 2, gather(V.width, j) / 2
    rel_s, rel_l = P.s[:, None] - cs, P.lat[:, None] - cl
    ds = rel_s - np.clip(rel_s, -hs, hs)
    dl = rel_l - np.clip(rel_l, -hl, hl)
    pen_s = hs + RADIUS - np.abs(rel_s)
    pen_l = hl + RADIUS - np.abs(rel_l)
    return ds, dl, pen_s, pen_l


def _vehicle_forces(P: Agents, V: Agents, j: np.ndarray, ok: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray]:
    ds, dl, _, _ = _rect_offsets(P, V, j)
    dist = np.hypot(ds, dl)
    nx, ny = _unit(ds, dl)
    magnitude = np.where(ok & (dist < 5.0), A_VEH * np.exp(-(dist - RADIUS) / B_VEH), 0.0)
    return (magnitude * nx).sum(axis=1), (magnitude * ny).sum(axis=1)


def _push_out(P: Agents, V: Agents, j: np.ndarray, ok: np.ndarray) -> None:
    """Move pedestrians found inside a vehicle's rectangle to its nearest side."""
    _, _, pen_s, pen_l = _rect_offsets(P, V, j)
    inside = ok & (pen_s > 0) & (pen_l > 0)
    if not inside.any():
        return
    depth = np.where(inside, np.minimum(pen_s, pen_l), -np.inf)
    k = depth.argmax(axis=1)
    rows = np.flatnonzero(inside.any(axis=1))
    kk = k[rows]
    vj = j[rows, kk]
    along_s = pen_s[rows, kk] < pen_l[rows, kk]
    sign_s = np.where(P.s[rows] >= V.s[vj], 1.0, -1.0)
    sign_l = np.where(P.lat[rows] >= V.lat[vj], 1.0, -1.0)
    P.s[rows] += np.where(along_s, sign_s * pen_s[rows, kk], 0.0)
    P.lat[rows] += np.where(along_s, 0.0, sign_l * pen_l[rows, kk])


def step_pedestrians(P: Agents, V: Agents, ped_index: Index, vindex: VehicleIndex,
                     veh_j: np.ndarray, layout: Layout, dt: float, board_rows: np.ndarray
                     ) -> None:
    """Advance every pedestrian by one step, in place. `ped_index` holds P's positions,
    `vindex` V's, `veh_j` the vehicles around each pedestrian; `board_rows`: the row in V of
    the vehicle each pedestrian walks to (-1: none)."""
    if len(P) == 0:
        return
    y = layout.street_y[P.street] + P.lat
    same_street = veh_j >= 0
    not_target = veh_j != board_rows[:, None]
    des_s, des_l = desired_velocity(P, V, vindex, layout.street_y, board_rows, dt)
    fs = (des_s - P.vs) / TAU
    fl = (des_l - P.vl) / TAU
    ps, pl = _pedestrian_forces(P, y, ped_index)
    vs_, vl_ = _vehicle_forces(P, V, veh_j, same_street & not_target)
    vs = P.vs + (fs + ps + vs_) * dt
    vl = P.vl + (fl + pl + vl_) * dt
    speed = np.hypot(vs, vl)
    cap = np.minimum(1.0, MAX_SPEED_FACTOR * P.v0 / np.maximum(speed, 1e-9))
    P.vs, P.vl = vs * cap, vl * cap
    old_s, old_l = P.s.copy(), P.lat.copy()
    P.s += P.vs * dt
    P.lat += P.vl * dt

    walking = P.mode == WALK
    side = np.where(P.lat >= 0, 1.0, -1.0)
    low, high = sidewalk_band(layout, side)
    P.lat[walking] = np.clip(P.lat[walking], low[walking], high[walking])
    edge = layout.half_width - EDGE
    P.lat[~walking] = np.clip(P.lat[~walking], -edge, edge)
    _push_out(P, V, veh_j, same_street & not_target)
    P.vs = (P.s - old_s) / dt
    P.vl = (P.lat - old_l) / dt
