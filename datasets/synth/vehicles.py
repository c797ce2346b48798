"""How vehicles move: IDM car following, lane changes, filtering two-wheelers, safe lateral moves.

- Longitudinal: the intelligent driver model (Treiber, Hennecke, Helbing 2000) towards the
  nearest agent ahead in the vehicle's own corridor (its lateral extent, wherever it is across
  the road: lane vehicles and filtering two-wheelers follow the same rule), a pedestrian on the
  road, or the curb stop it is heading for.
- A hard bound on top of it: a vehicle never advances more than its bumper gap to the agent
  ahead minus `S_MIN` in one step. The agent ahead never reverses, so no follower gets closer
  than `S_MIN` to its leader, whatever the leader does in the same step.
- Lateral: cars, rickshaws and buses change lanes (a simplified MOBIL: better acceleration in
  the target lane, and the new follower need not brake harder than `SAFE_DECEL`); bicycles and
  two-wheelers pick, among a few lateral offsets, the one with the most free road ahead, so
  they filter between cars. Every lateral move is clipped so that, with each of two vehicles
  side by side taking at most half the clearance between them, they never touch.
Both bounds are applied to each pair found in either vehicle's neighbour list.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .agents import (
    ACCEL,
    BICYCLE,
    BUS_TRUCK,
    DECEL,
    HEADWAY,
    JAM_GAP,
    LATERAL_SPEED,
    MAX_LENGTH,
    is_free_lateral,
)
from .layout import LANE_WIDTH, Layout
from .neighbours import Index, gather
from .state import DRIVE, DWELL, TO_STOP, Agents

S_MIN = 0.5  # metres: the closest a follower ever gets to its leader (bumper to bumper)
LEADER_MARGIN = 0.2  # lateral slack: an agent this close to the corridor counts as ahead
LAT_GAP = 0.2  # metres kept between two vehicles side by side
# Every vehicle pair closer than NEAR is examined (exactly: the safety bounds rely on it), in
# a metric that stretches the lateral axis by LATERAL_STRETCH: pairs as far apart along the
# road as the two longest buses nose to tail (plus the slack the bounds need) but only about
# 6 m across it (the next lane) are neighbours.
NEAR, LATERAL_STRETCH = MAX_LENGTH + 2.5, 2.5
K_AHEAD, AHEAD, AHEAD_RADIUS = 4, 20.0, 45.0  # a few more around a point ahead: far leaders
FAR_LEADER_SPEED = 1.0  # m/s: slower vehicles with nobody within NEAR do not look further
K_AROUND = 6  # vehicles around each pedestrian: obstacles to them, forces on it
MAX_BRAKE = 9.0  # m/s^2, the IDM deceleration is clipped to this (the hard bound still holds)
SAFE_DECEL = 3.0  # m/s^2 a lane change may impose on the new follower
CHANGE_THRESHOLD = 0.3  # m/s^2 acceleration advantage needed to change lanes
KEEP_RIGHT = 0.15  # m/s^2 bonus for moving towards the curb, malus for the other way
EVALUATE_RATE = 1.5  # lateral decisions per second (random, so drivers do not act in step)
DECIDE_EVERY = 6  # steps between two rounds of lateral decisions (0.2 s at 30 fps)
FILTER_OFFSETS = np.array([-1.2, -0.6, 0.0, 0.6, 1.2])
PED_RADIUS = 0.25
PED_MARGIN = 0.35  # a pedestrian this close to a vehicle's corridor makes it brake
PED_LOOKAHEAD = 1.0  # s: a pedestrian walking into the corridor within this counts already


@dataclass
class Edges:
    """Directed vehicle pairs (i, j) in the same street and direction."""

    i: np.ndarray
    j: np.ndarray
    ds: np.ndarray  # (s_j - s_i) * dir_i: positive when j is ahead of i
    lat_j: np.ndarray
    half_len: np.ndarray  # (len_i + len_j) / 2
    half_w: np.ndarray  # (w_i + w_j) / 2
    speed_j: np.ndarray

    def subset(self, mask: np.ndarray) -> Edges:
        return Edges(*(getattr(self, f)[mask] for f in Edges.__dataclass_fields__))


def _edges(V: Agents, i: np.ndarray, j: np.ndarray) -> Edges:
    keep = j >= 0
    i, j = i[keep], j[keep]
    keep = (i != j) & (V.street[i] == V.street[j]) & (V.dir[i] == V.dir[j])
    i, j = i[keep], j[keep]
    return Edges(i=i, j=j, ds=(V.s[j] - V.s[i]) * V.dir[i], lat_j=V.lat[j],
                 half_len=(V.length[i] + V.length[j]) / 2, half_w=(V.width[i] + V.width[j]) / 2,
                 speed_j=V.speed[j])


class VehicleIndex:
    """Vehicle positions in the stretched metric: every pair within NEAR (both ways, from
    cKDTree.query_pairs), and on demand a few neighbours around a point ahead (far leaders)."""

    def __init__(self, V: Agents, street_y: np.ndarray) -> None:
        self.V = V
        self.y = (street_y[V.street] + V.lat) * LATERAL_STRETCH
        self.index = Index(np.column_stack([V.s, self.y]))

    def near(self) -> Edges:
        pairs = self.index.pairs(NEAR)
        return _edges(self.V, np.concatenate([pairs[:, 0], pairs[:, 1]]),
                      np.concatenate([pairs[:, 1], pairs[:, 0]]))

    def around(self, P: Agents, street_y: np.ndarray, k: int = K_AROUND) -> np.ndarray:
        """(len(P), k) the vehicles nearest each pedestrian, same street; -1 where none."""
        y = (street_y[P.street] + P.lat) * LATERAL_STRETCH
        j = self.index.query(np.column_stack([P.s, y]), k, NEAR)
        return np.where(gather(self.V.street, j, -1) == P.street[:, None], j, -1)

    def traffic(self, P: Agents, street_y: np.ndarray, k: int, radius: float) -> np.ndarray:
        """(len(P), k) vehicles within `radius` (stretched metric) of each pedestrian."""
        y = (street_y[P.street] + P.lat) * LATERAL_STRETCH
        return self.index.query(np.column_stack([P.s, y]), k, radius)

    def ahead(self, rows: np.ndarray) -> Edges:
        V = self.V
        point = V.s[rows] + V.dir[rows] * (V.length[rows] / 2 + AHEAD)
        j = self.index.query(np.column_stack([point, self.y[rows]]), K_AHEAD, AHEAD_RADIUS)
        return _edges(V, np.repeat(rows, K_AHEAD), j.ravel())


def idm(v: np.ndarray, v0: np.ndarray, types: np.ndarray, gap: np.ndarray,
        v_lead: np.ndarray) -> np.ndarray:
    """IDM acceleration; gap inf: free road."""
    a, b = ACCEL[types], DECEL[types]
    s_star = JAM_GAP[types] + np.maximum(0.0, v * HEADWAY[types]
                                         + v * (v - v_lead) / (2 * np.sqrt(a * b)))
    interaction = (s_star / np.maximum(gap, 0.05)) ** 2
    return a * (1.0 - (v / np.maximum(v0, 0.1)) ** 4 - interaction)


def _arg_min(n: int, rows: np.ndarray, values: np.ndarray, payload: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray]:
    """Per row r and column c: min of values[e, c] over edges e of row r, and payload[e] there.

    values (E, C); returns (n, C) minima (inf: none) and payloads (-1 where none)."""
    out = np.full((n, values.shape[1]), np.inf)
    np.minimum.at(out, rows, values)
    carry = np.full(out.shape, -1, payload.dtype) if payload.dtype.kind == "i" else \
        np.zeros(out.shape)
    e, c = np.nonzero(np.isfinite(values) & (values == out[rows]))
    carry[rows[e], c] = payload[e]
    return out, carry


def corridor_gaps(E: Edges, n: int, lc: np.ndarray, rows: np.ndarray | None = None
                  ) -> tuple[np.ndarray, ...]:
    """For candidate lateral positions lc (n, C) of vehicles `rows` (default: all n): gap and
    speed of the nearest vehicle ahead in a corridor of the vehicle's width there, and gap and
    row of the nearest one behind."""
    if rows is None:
        count, r = n, E.i
    else:
        where = np.full(n, -1, np.int64)
        where[rows] = np.arange(len(rows))
        E = E.subset(where[E.i] >= 0)
        count, r = len(rows), where[E.i]
    inside = np.abs(E.lat_j[:, None] - lc[r]) < E.half_w[:, None] + LEADER_MARGIN
    ds, half_len = E.ds[:, None], E.half_len[:, None]
    ahead = np.where(inside & (ds > 0), ds - half_len, np.inf)
    behind = np.where(inside & (ds <= 0), -ds - half_len, np.inf)
    gap, lead = _arg_min(count, r, ahead, E.speed_j)
    back, follower = _arg_min(count, r, behind, E.j)
    return gap, np.where(np.isfinite(gap), lead, 0.0), back, follower


def pedestrian_obstacles(V: Agents, P: Agents, ped_veh: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Gap to the nearest pedestrian in or walking into each vehicle's corridor ahead, and
    how fast that pedestrian walks towards the vehicle. `ped_veh`: each pedestrian's
    nearest vehicles (VehicleIndex.around)."""
    n = len(V)
    p, v = np.nonzero(ped_veh >= 0)
    v = ped_veh[p, v]
    reach = V.width[v] / 2 + PED_RADIUS + PED_MARGIN
    predicted = P.lat[p] + P.vl[p] * PED_LOOKAHEAD
    in_corridor = ((np.abs(P.lat[p] - V.lat[v]) < reach)
                   | (np.abs(predicted - V.lat[v]) < reach))
    gap = (P.s[p] - V.s[v]) * V.dir[v] - V.length[v] / 2 - PED_RADIUS
    gap = np.where(in_corridor & (gap > -0.3), gap, np.inf)
    toward = np.maximum(0.0, -P.vs[p] * V.dir[v])
    nearest, speed = _arg_min(n, v, gap[:, None], toward)
    return nearest[:, 0], np.where(np.isfinite(nearest[:, 0]), speed[:, 0], 0.0)


def lane_change_targets(V: Agents, E: Edges, layout: Layout, acc_now: np.ndarray,
                        deciding: np.ndarray) -> None:
    """Simplified MOBIL for lane vehicles that are deciding: set target_lat to a better lane."""
    lane_veh = deciding & ~is_free_lateral(V.type) & (V.mode == DRIVE)
    lane_veh &= np.abs(V.lat - V.target_lat) < 0.3  # not in the middle of a change
    if not lane_veh.any() or layout.lanes < 2:
        return
    rows = np.flatnonzero(lane_veh)
    lane = layout.lane_of(V.target_lat[rows])
    cand_lane = lane[:, None] + np.array([-1, 1])[None, :]  # towards the centre, the curb
    exists = (cand_lane >= 0) & (cand_lane < layout.lanes)
    lc = layout.lane_centre(V.dir[rows, None], np.clip(cand_lane, 0, layout.lanes - 1))
    gap, lead, back, follower = corridor_gaps(E, len(V), lc, rows)
    types = V.type[rows]
    v = V.speed[rows]
    acc_new = idm(v[:, None], V.v0[rows, None], types[:, None], gap, lead)
    has_f = follower >= 0
    f = np.maximum(follower, 0)
    acc_f = idm(V.speed[f], V.v0[f], V.type[f], back, v[:, None])
    safe = exists & (gap > 1.0) & (back > 1.0) & (~has_f | (acc_f > -SAFE_DECEL))
    bias = np.array([-KEEP_RIGHT, KEEP_RIGHT])[None, :] + np.where(
        types[:, None] == BUS_TRUCK, np.array([-0.3, 0.3])[None, :], 0.0)
    gain = np.where(safe, acc_new - acc_now[rows, None] + bias, -np.inf)
    best = gain.argmax(axis=1)
    go = gain[np.arange(len(rows)), best] > CHANGE_THRESHOLD
    V.target_lat[rows[go]] = lc[np.flatnonzero(go), best[go]]


def filtering_targets(V: Agents, E: Edges, layout: Layout, deciding: np.ndarray) -> None:
    """Bicycles and two-wheelers: the lateral offset with the most free road ahead."""
    free = deciding & is_free_lateral(V.type)
    if not free.any():
        return
    rows = np.flatnonzero(free)
    low, high = layout.vehicle_bounds(V.dir[rows], V.width[rows])
    lc = np.clip(V.lat[rows, None] + FILTER_OFFSETS[None, :], low[:, None], high[:, None])
    gap, _, back, _ = corridor_gaps(E, len(V), lc, rows)
    horizon = np.maximum(6.0, V.v0[rows] * 2.5)[:, None]
    score = np.minimum(gap, horizon) - 0.8 * np.abs(lc - V.lat[rows, None])
    score = np.where((gap > 0.5) & (back > 0.5), score, -np.inf)  # nobody beside there
    curb = V.dir[rows, None] * layout.half_road - lc
    score -= np.where(V.type[rows, None] == BICYCLE, 0.3 * np.abs(curb), 0.0)
    best = score.argmax(axis=1)
    keep = score[:, 2] >= score[np.arange(len(rows)), best] - 0.5  # offset 0: stay put
    choice = np.where(keep, 2, best)
    V.target_lat[rows] = lc[np.arange(len(rows)), choice]


def lateral_limits(V: Agents, E: Edges, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """How far each vehicle may move left (towards -lat) and right this step without touching
    a vehicle beside it: half the clearance to each (the other takes at most the other half;
    every pair within NEAR is an edge both ways)."""
    n = len(V)
    left, right = np.full(n, np.inf), np.full(n, np.inf)
    buffer = S_MIN + (V.speed[E.i] + E.speed_j) * dt + 0.3
    beside = np.abs(E.ds) < E.half_len + buffer
    dl = E.lat_j - V.lat[E.i]
    allowed = np.maximum(0.0, (np.abs(dl) - E.half_w - LAT_GAP) / 2)
    on_right = beside & (dl >= 0)
    on_left = beside & (dl <= 0)
    np.minimum.at(right, E.i[on_right], allowed[on_right])
    np.minimum.at(left, E.i[on_left], allowed[on_left])
    return left, right


def speed_bounds(V: Agents, E: Edges, dt: float) -> np.ndarray:
    """Largest speed each vehicle may take this step: its bumper gap to any vehicle ahead in
    its corridor, minus S_MIN, per step."""
    bound = np.full(len(V), np.inf)
    corridor = np.abs(E.lat_j - V.lat[E.i]) < E.half_w + LEADER_MARGIN
    ahead = corridor & (E.ds > 0)
    limit = np.maximum(0.0, (E.ds[ahead] - E.half_len[ahead] - S_MIN) / dt)
    np.minimum.at(bound, E.i[ahead], limit)
    return bound


def step_vehicles(V: Agents, P: Agents, vindex: VehicleIndex, ped_veh: np.ndarray,
                  layout: Layout, dt: float, rng: np.random.Generator, decide: bool = True
                  ) -> None:
    """Advance every vehicle by one step, in place (`vindex` holds V's positions, `ped_veh`
    the vehicles around each pedestrian; `decide`: a step where drivers reconsider lanes)."""
    n = len(V)
    if n == 0:
        return
    E = vindex.near()
    v = V.speed
    gap, lead, _, _ = corridor_gaps(E, n, V.lat[:, None])
    gap, lead = gap[:, 0], lead[:, 0]
    # Nobody ahead within NEAR: look further, for those fast enough for it to matter.
    far = np.flatnonzero(~np.isfinite(gap) & (v > FAR_LEADER_SPEED))
    if len(far):
        far_gap, far_lead, _, _ = corridor_gaps(vindex.ahead(far), n, V.lat[far, None], far)
        gap[far], lead[far] = far_gap[:, 0], far_lead[:, 0]
    ped_gap, ped_toward = pedestrian_obstacles(V, P, ped_veh)
    use_ped = ped_gap < gap
    gap = np.where(use_ped, ped_gap, gap)
    lead = np.where(use_ped, 0.0, lead)
    # The curb stop is an obstacle one jam gap beyond the stop line: IDM halts there, on it.
    stop_gap = np.where(V.mode == TO_STOP,
                        (V.stop_s - V.s) * V.dir - V.length / 2 + JAM_GAP[V.type], np.inf)
    use_stop = stop_gap < gap
    gap = np.where(use_stop, np.maximum(stop_gap, 0.05), gap)
    lead = np.where(use_stop, 0.0, lead)
    acc = np.clip(idm(v, V.v0, V.type, gap, lead), -MAX_BRAKE, None)

    if decide:  # lateral decisions every DECIDE_EVERY steps, for a random share of drivers
        deciding = rng.random(n) < EVALUATE_RATE * dt * DECIDE_EVERY
        lane_change_targets(V, E, layout, acc, deciding)
        filtering_targets(V, E, layout, deciding)

    new_v = np.maximum(0.0, v + acc * dt)
    new_v = np.minimum(new_v, speed_bounds(V, E, dt))
    new_v = np.minimum(new_v, np.maximum(0.0, (ped_gap - 0.2) / dt - ped_toward))
    new_v[V.mode == DWELL] = 0.0

    low, high = layout.vehicle_bounds(V.dir, V.width)
    target = np.clip(V.target_lat, low, high)
    mobility = np.clip(0.25 + v / 3.0, 0.0, 1.0)  # no sideways sliding at a standstill
    want = np.clip(1.2 * (target - V.lat), -1.0, 1.0) * LATERAL_SPEED[V.type] * mobility * dt
    left, right = lateral_limits(V, E, dt)
    move = np.clip(want, -left, right)
    move = np.clip(move, np.minimum(0.0, low - V.lat), np.maximum(0.0, high - V.lat))
    move[V.mode == DWELL] = 0.0

    V.s += V.dir * new_v * dt
    V.lat += move
    V.vs = V.dir * new_v
    V.vl = move / dt


def lane_slots(layout: Layout) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(street, direction, lane) of every lane of the network."""
    street, direction, lane = np.meshgrid(np.arange(layout.streets), np.array([1.0, -1.0]),
                                          np.arange(layout.lanes), indexing="ij")
    return street.ravel(), direction.ravel(), lane.ravel()


def lane_offset_range(width: np.ndarray) -> np.ndarray:
    """How far from its lane centre a filtering vehicle of this width may start."""
    return np.maximum(0.0, LANE_WIDTH / 2 - width / 2 - 0.2)
