"""Where agents come from: an initial fill of the road, then arrivals at its edges.

The road starts filled at the preset's packing (vehicles in lanes, two-wheelers two abreast,
pedestrians scattered on the sidewalks), so frame 1 is already at the target density. Then
vehicles enter at the ends of their lanes whenever the lane entry is clear, and pedestrians
at the ends of the sidewalks or out of doorways, as long as their class is below its target:
density stays near the target while agents keep entering and leaving the view.
"""

from __future__ import annotations

import numpy as np

from .agents import (
    BUS_TRUCK,
    HEADWAY,
    JAM_GAP,
    PEDESTRIAN,
    STOPPING_TYPES,
    TYPE_IDS,
    is_free_lateral,
    sample_bodies,
    type_mix,
)
from .layout import Layout
from .neighbours import Index, gather
from .pedestrians import EDGE, PATIENCE_S, sidewalk_band
from .presets import SceneSpec
from .state import CROSS, TO_STOP, Agents
from .vehicles import S_MIN, lane_offset_range, lane_slots

VMIN_CONGESTED = 1.2  # m/s: the slowest desired speed congestion imposes
PED_SPACING = 0.7  # metres between new pedestrians and anyone else
ON_ROAD_FRACTION = 0.35  # of the pedestrians who will cross, those already on the road
ENTRY_RANGE = 60.0  # metres from a lane entry within which vehicles are checked


class Spawner:
    """Makes new agents with fresh ids; keeps the class counts near their targets."""

    def __init__(self, spec: SceneSpec, layout: Layout, rng: np.random.Generator) -> None:
        self.spec, self.layout, self.rng = spec, layout, rng
        self.next_id = 1
        probs = type_mix(dict(spec.mix))
        self.types = np.array(TYPE_IDS)
        self.probs = probs
        self.vehicle_types = self.types[self.types != PEDESTRIAN]
        vehicle_probs = probs[self.types != PEDESTRIAN]
        total = vehicle_probs.sum()
        self.vehicle_probs = vehicle_probs / total if total > 0 else vehicle_probs
        self.ped_share = float(probs[self.types == PEDESTRIAN].sum())

    def _ids(self, n: int) -> np.ndarray:
        ids = np.arange(self.next_id, self.next_id + n, dtype=np.int64)
        self.next_id += n
        return ids

    def _desired_speed(self, types: np.ndarray, speed: np.ndarray) -> np.ndarray:
        """Cap desired speeds so the IDM gap at 80% of them is the spec's packing gap:
        congested presets crawl, sparse ones drive at their types' own speeds."""
        gap = self.spec.gap
        v_cap = (0.768 * gap - JAM_GAP[types]) / (0.8 * HEADWAY[types])
        return np.minimum(speed, np.maximum(VMIN_CONGESTED, v_cap))

    # ----------------------------------------------------------------------- vehicles

    def _vehicles(self, types: np.ndarray, street: np.ndarray, direction: np.ndarray,
                  s: np.ndarray, lat: np.ndarray, speed: np.ndarray,
                  bodies: tuple[np.ndarray, ...], soon: bool = False) -> Agents:
        length, width, height, v0 = bodies
        v0 = self._desired_speed(types, v0)
        V = Agents.new(self._ids(len(types)), types, street, direction, s, lat,
                       np.minimum(speed, v0), length, width, height, v0)
        self._plan_stops(V, soon)
        return V

    def _plan_stops(self, V: Agents, soon: bool = False) -> None:
        """Some rickshaws and buses in the curb lane will stop ahead to pick people up:
        buses at the bus stop, rickshaws anywhere; `soon` (the initial fill): within 40 m,
        so that a clip of a few seconds already shows people boarding."""
        layout, rng = self.layout, self.rng
        curb = layout.lane_of(V.lat) == layout.lanes - 1
        stopper = np.isin(V.type, STOPPING_TYPES) & curb
        stopper &= rng.random(len(V)) < self.spec.stop_fraction
        bus_stop = layout.stop_s[V.street, np.where(V.dir > 0, 0, 1)]
        remaining = np.where(V.dir > 0, layout.s_end - V.s, V.s - layout.s_start)
        anywhere = V.s + V.dir * remaining * rng.uniform(0.2, 0.8, len(V))
        stop = np.where(V.type == BUS_TRUCK, bus_stop, anywhere)
        if soon:
            stop = V.s + V.dir * (V.length / 2 + rng.uniform(10.0, 40.0, len(V)))
        stop = np.clip(stop, layout.s_start + 5.0, layout.s_end - 5.0)
        ahead = (stop - V.s) * V.dir > V.length / 2 + 10.0
        plan = stopper & ahead
        V.stop_s[plan] = stop[plan]
        V.mode[plan] = TO_STOP

    def initial_vehicles(self, count: int) -> Agents:
        """Lanes filled front to back at the spec's gap, then thinned to `count` vehicles."""
        layout, rng = self.layout, self.rng
        parts = []
        for street, direction, lane in zip(*lane_slots(layout), strict=True):
            n_draw = int(layout.length / 2.0) + 2
            types = rng.choice(self.vehicle_types, n_draw, p=self.vehicle_probs)
            free = is_free_lateral(types)
            # Filtering vehicles in a row ride two abreast: the 2nd, 4th ... of each run
            # shares the slot of the one before it.
            index = np.arange(n_draw)
            run_start = np.maximum.accumulate(np.where(free, 0, index + 1))
            second = free & ((index - run_start) % 2 == 1)
            slot = np.cumsum(~second) - 1
            length, width, height, v0 = sample_bodies(rng, types)
            slot_len = np.zeros(slot[-1] + 1)
            np.maximum.at(slot_len, slot, length)
            gaps = self.spec.gap * rng.uniform(0.8, 1.2, len(slot_len))
            starts = np.cumsum(np.r_[0.0, slot_len[:-1] + gaps[:-1]]) + gaps[0] * rng.random()
            centre = starts + slot_len / 2
            inside = centre + slot_len / 2 <= layout.length
            keep = inside[slot]
            in_pair = second | np.r_[second[1:], False]
            side = np.where(second, 1.0, -1.0)
            offset = np.where(in_pair, side * lane_offset_range(width),
                              np.where(free, rng.uniform(-1, 1, n_draw) * lane_offset_range(width),
                                       0.0))
            dist = centre[slot]
            s = np.where(direction > 0, layout.s_start + dist, layout.s_end - dist)
            lat = layout.lane_centre(direction, lane) + offset * direction
            n = int(keep.sum())
            speed_gap = np.maximum(gaps[slot] - JAM_GAP[types], 0.0) / HEADWAY[types]
            parts.append((types[keep], np.full(n, street), np.full(n, direction), s[keep],
                          lat[keep], speed_gap[keep], length[keep], width[keep], height[keep],
                          v0[keep]))
        cols = [np.concatenate(c) for c in zip(*parts, strict=True)]
        if len(cols[0]) > count:
            chosen = np.sort(rng.choice(len(cols[0]), count, replace=False))
            cols = [c[chosen] for c in cols]
        types, street, direction, s, lat, speed = cols[:6]
        return self._vehicles(types, street, direction, s, lat, speed, tuple(cols[6:]), True)

    def arrivals(self, V: Agents, wanted: int, counts: np.ndarray, targets: np.ndarray
                 ) -> Agents:
        """Up to `wanted` vehicles entering at lane ends whose entry is clear.

        Types are drawn towards the classes furthest below their targets."""
        layout, rng = self.layout, self.rng
        if wanted <= 0:
            return Agents.empty()
        street, direction, lane = lane_slots(layout)
        order = rng.permutation(len(street))[:wanted]
        street, direction, lane = street[order], direction[order], lane[order]
        weights = np.maximum(targets - counts, 0.0) + 0.05 * targets + 1e-9
        types = rng.choice(self.vehicle_types, len(order), p=weights / weights.sum())
        bodies = sample_bodies(rng, types)
        length, width = bodies[0], bodies[1]
        offset = np.where(is_free_lateral(types),
                          rng.uniform(-1, 1, len(order)) * lane_offset_range(width), 0.0)
        lat = layout.lane_centre(direction, lane) + offset
        s = np.where(direction > 0, layout.s_start - length / 2, layout.s_end + length / 2)
        ok, speed = self._entry_clear(V, street, direction, s, lat, length, width, types)
        if not ok.any():
            return Agents.empty()
        return self._vehicles(types[ok], street[ok], direction[ok], s[ok], lat[ok], speed[ok],
                              tuple(b[ok] for b in bodies))

    def _entry_clear(self, V: Agents, street: np.ndarray, direction: np.ndarray,
                     s: np.ndarray, lat: np.ndarray, length: np.ndarray, width: np.ndarray,
                     types: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Which entries have room, and the speed a new vehicle can enter at (its leader's)."""
        n = len(s)
        layout = self.layout
        near_end = (V.s < layout.s_start + ENTRY_RANGE) | (V.s > layout.s_end - ENTRY_RANGE)
        if not near_end.any():
            return np.ones(n, bool), np.full(n, np.inf)
        V = V.select(near_end)  # only vehicles near an entry can block it
        y = layout.street_y
        index = Index(np.column_stack([V.s, y[V.street] + V.lat]))
        j = index.query(np.column_stack([s, y[street] + lat]), 10, ENTRY_RANGE)
        same = (j >= 0) & (gather(V.street, j, -1) == street[:, None]) & (
            gather(V.dir, j) == direction[:, None])
        corridor = same & (np.abs(gather(V.lat, j) - lat[:, None])
                           < (width[:, None] + gather(V.width, j)) / 2 + 0.4)
        ds = (gather(V.s, j) - s[:, None]) * direction[:, None]
        gap = np.abs(ds) - (length[:, None] + gather(V.length, j)) / 2
        blocked = (corridor & (ds <= 0) & (gap < 1.0)).any(axis=1)
        ahead_gap = np.where(corridor & (ds > 0), gap, np.inf)
        k = ahead_gap.argmin(axis=1)
        rows = np.arange(n)
        lead_gap = ahead_gap[rows, k]
        speed = np.where(np.isfinite(lead_gap), gather(V.speed, j)[rows, k], np.inf)
        needed = JAM_GAP[types] + np.where(np.isfinite(speed), speed, 0.0) * HEADWAY[types]
        ok = ~blocked & (lead_gap >= np.maximum(needed, S_MIN + 1.0))
        return ok, speed

    # ----------------------------------------------------------------------- pedestrians

    def _pedestrians(self, street: np.ndarray, direction: np.ndarray, s: np.ndarray,
                     lat: np.ndarray, soon: bool = False) -> Agents:
        n = len(s)
        types = np.full(n, PEDESTRIAN, np.int64)
        length, width, height, v0 = sample_bodies(self.rng, types)
        P = Agents.new(self._ids(n), types, street, direction, s, lat, v0, length, width,
                       height, v0)
        self._plan_crossings(P, soon)
        return P

    def _plan_crossings(self, P: Agents, soon: bool = False) -> None:
        """Some pedestrians will cross: at the zebra if it is ahead of them, else anywhere
        (`soon`, the initial fill: within 15 m, so a short clip shows crossings)."""
        layout, rng, n = self.layout, self.rng, len(P)
        crosses = rng.random(n) < self.spec.cross_fraction
        zebra = layout.zebra_s[P.street] + rng.uniform(-1.5, 1.5, n)
        zebra_ahead = (zebra - P.s) * P.dir > 2.0
        use_zebra = (rng.random(n) < self.spec.zebra_fraction) & zebra_ahead
        far = 15.0 if soon else max(10.0, layout.length / 2)
        if soon:
            use_zebra &= (zebra - P.s) * P.dir < far
        anywhere = P.s + P.dir * rng.uniform(1.0 if soon else 5.0, far, n)
        inside = (anywhere > layout.s_start + 2) & (anywhere < layout.s_end - 2)
        where = np.where(use_zebra, zebra, np.where(inside, anywhere, np.nan))
        P.cross_s[:] = np.where(crosses, where, np.nan)

    def _sidewalk_points(self, n: int) -> tuple[np.ndarray, ...]:
        layout, rng = self.layout, self.rng
        street = rng.integers(0, layout.streets, n)
        side = np.where(rng.random(n) < 0.5, 1.0, -1.0)
        low, high = sidewalk_band(layout, side)
        lat = low + (high - low) * rng.random(n)
        s = layout.s_start + layout.length * rng.random(n)
        direction = np.where(rng.random(n) < 0.5, 1.0, -1.0)
        return street, direction, s, lat

    def _spaced(self, P: Agents, s: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Which candidate points are PED_SPACING away from pedestrians and from each other."""
        ok = np.ones(len(s), bool)
        if len(P):
            index = Index(np.column_stack([P.s, self.layout.street_y[P.street] + P.lat]))
            ok &= index.query(np.column_stack([s, y]), 1, PED_SPACING)[:, 0] < 0
        own = Index(np.column_stack([s, y]))
        near = own.query(np.column_stack([s, y]), 2, PED_SPACING)[:, 1]
        ok &= (near < 0) | (near > np.arange(len(s)))  # of a close pair keep the first
        return ok

    def initial_pedestrians(self, count: int, V: Agents) -> Agents:
        """Pedestrians on the sidewalks, and a few already crossing in gaps between vehicles
        (a crossing takes longer than many clips: without them few would be seen)."""
        P = Agents.empty()
        for _ in range(4):  # a few rounds of rejection sampling fill even dense sidewalks
            missing = count - len(P)
            if missing <= 0:
                break
            street, direction, s, lat = self._sidewalk_points(int(missing * 1.2) + 1)
            ok = self._spaced(P, s, self.layout.street_y[street] + lat)
            ok &= np.cumsum(ok) <= missing
            P = P.concat(self._pedestrians(street[ok], direction[ok], s[ok], lat[ok], True))
        self._start_on_road(P, V)
        return P

    def _start_on_road(self, P: Agents, V: Agents) -> None:
        layout, rng, n = self.layout, self.rng, len(P)
        chosen = np.flatnonzero(rng.random(n) < ON_ROAD_FRACTION * self.spec.cross_fraction)
        if not len(chosen):
            return
        s = layout.s_start + layout.length * rng.random(len(chosen))
        lat = (2 * rng.random(len(chosen)) - 1) * (layout.half_road - 0.5)
        clear = np.ones(len(chosen), bool)
        if len(V):
            index = Index(np.column_stack([V.s, layout.street_y[V.street] + V.lat]))
            y = layout.street_y[P.street[chosen]] + lat
            j = index.query(np.column_stack([s, y]), 8, 15.0)
            ds = np.abs(gather(V.s, j) - s[:, None]) - gather(V.length, j) / 2
            dl = np.abs(gather(V.lat, j) - lat[:, None]) - gather(V.width, j) / 2
            same = (j >= 0) & (gather(V.street, j, -1) == P.street[chosen][:, None])
            clear = ~(same & (ds < 1.0) & (dl < 0.6)).any(axis=1)
        rows = chosen[clear]
        side = np.where(rng.random(len(rows)) < 0.5, 1.0, -1.0)
        P.s[rows], P.lat[rows], P.goal_s[rows] = s[clear], lat[clear], s[clear]
        P.target_lat[rows] = side * (layout.half_road + EDGE
                                     + (layout.sidewalk - 2 * EDGE) * rng.random(len(rows)))
        P.vs[rows], P.vl[rows] = 0.0, side * P.v0[rows]
        P.timer[rows] = rng.uniform(*PATIENCE_S, len(rows))
        P.mode[rows] = CROSS
        P.cross_s[rows] = np.nan

    def pedestrian_arrivals(self, P: Agents, wanted: int) -> Agents:
        """Pedestrians stepping in at a sidewalk end or out of a doorway."""
        if wanted <= 0:
            return Agents.empty()
        layout, rng = self.layout, self.rng
        street, direction, s, lat = self._sidewalk_points(wanted)
        at_end = rng.random(wanted) < 0.5
        s = np.where(at_end, np.where(direction > 0, layout.s_start, layout.s_end), s)
        doorway = np.sign(lat) * (layout.half_width - EDGE)
        lat = np.where(at_end, lat, doorway)
        ok = self._spaced(P, s, layout.street_y[street] + lat)
        return self._pedestrians(street[ok], direction[ok], s[ok], lat[ok])

    def alighting(self, door_s: np.ndarray, door_l: np.ndarray, street: np.ndarray) -> Agents:
        """Pedestrians stepping off a vehicle at its door onto the sidewalk edge."""
        n = len(door_s)
        side = np.sign(door_l)
        lat = side * (self.layout.half_road + EDGE + 0.1)
        direction = np.where(self.rng.random(n) < 0.5, 1.0, -1.0)
        return self._pedestrians(street, direction, door_s.copy(), lat)

