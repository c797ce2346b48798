"""The `simcai` motion model: ORCA plus the interaction model (shared/docs/simcai.md).

Per frame, with v_pref = the filter's velocities:

1. the interaction step (`interactions.interaction_step`: intent counters, steering-cone ability,
   partner choice, merge) gives each agent its partner (or none) and preferred velocity: turned
   toward the partner for an interacting pair, the pair's mean velocity for a merged pair, v_pref
   for everyone else;
2. the ORCA scene: every unmerged track as itself, every merged pair as one agent at the pair's
   midpoint with the mean velocity, radius 2 eps (eps * the pair's mean box height) and the larger
   of the two max speeds; one `orca_velocities` call over that scene gives the velocity of every
   non-interacting track (third agents avoid a merged pair as the one agent);
3. interacting agents, paper default (`orca_for_interacting=False`): v_new = v_pref (the turned
   velocity; a merged pair: the mean velocity), no ORCA. With `orca_for_interacting=True` they keep
   ORCA against third agents and drop only the constraint of the partner: an unmerged agent i gets
   the ORCA velocity of a scene made of i and the scene agents within the neighbourhood radius of
   i except its partner (the same neighbours, in the same order, as the whole scene minus the
   partner, so the same result) -- one small ORCA call per interacting agent, O(omega n_i) as in
   the paper's Theorem; a merged pair takes its row of the scene of step 2 (its partner is already
   part of it).

So with no interactions (e.g. every tau out of reach) `simcai` predicts exactly what `rvo` does.

Parameters and units (px, px/frame, frames; the ORCA ones have the `rvo` model's names and
defaults, read from its signature):

    type_params      {agent type name: {key: value}} overrides of
                     `interactions.DEFAULT_TYPE_PARAMS`: d_pub, d_soc, rho in box heights,
                     tau in frames, phi in degrees, radius_factor, max_speed_factor (ORCA);
                     they win over the scalars below
    d_pub, d_soc, tau, phi, rho   one value for every type (None: the per-type defaults);
                     same units
    radius_factor    all types' ORCA radius = radius_factor * box width / 2 (default: rvo's
                     0.5); a type's own value in type_params wins
    max_speed_factor all types' max speed = max(max_speed_factor * |v_pref|, max_speed_floor * h)
                     (default: rvo's 1.2); a type's own value in type_params wins
    max_speed_floor  box heights per frame (rvo's default 0.02)
    neighbor_dist    ORCA neighbourhood, in median box heights of the frame (rvo's default 3)
    neighbor_dist_px a fixed ORCA neighbourhood in px instead (None: use neighbor_dist)
    max_neighbors    ORCA neighbours per agent (rvo's default 10)
    time_horizon     ORCA horizon, frames (rvo's default 10)
    eps              merged agent radius 2 eps, eps in box heights (mean of the pair's); 0.25
    orca_for_interacting  False (paper): interacting agents take v_pref; True: ORCA without the
                     partner's constraint
    use_numba        the interaction step as one numba pass (default) or the numpy reference
    max_candidates   interaction candidates per agent: its nearest within d_pub (ties by id);
                     None for all. Default: max_neighbors' default (10), the spec's "<= K
                     neighbour pairs"

Departures from the spec, each off by default (measured with `harness bench --prediction`,
docs/prediction.md):

    steer            how far an interacting pair turns toward each other: v_pref,i =
                     (1 - steer) v_i + steer |v_i| unit(p_k - p_i); 1 (default) is the spec's
                     full turn, 0 keeps the agent's own velocity (and still no ORCA)
    converging_only  i can interact with k only while the pair closes in,
                     (p_k - p_i) . (v_k - v_i) < 0 (road users passing each other or driving
                     in convoy do not turn toward each other); False (default): the spec
    vertical_scale   image y offsets count this many times in every distance (ORCA's and the
                     interaction thresholds'): the rvo model's depth cue (`base.stretched`);
                     1 (default): image space

The carry is an `interactions.InteractionCarry` (intent counters and merged pairs by track id).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
from scipy.spatial import cKDTree

from .base import MotionModel, MotionState, stretched, unstretched
from .interaction_kernel import interaction_step_fast, simcai_frame
from .interactions import (
    RVO_DEFAULTS,
    InteractionCarry,
    TypeTable,
    _cos_sin,
    checked_frame,
    interaction_step,
    resolve_type_params,
)
from .orca import orca_velocities
from .params import NON_NEGATIVE, POSITIVE, Check, Range, Search, type_table
from .rvo import median

# Up to this many tracks one numba call does the whole frame with all-pairs neighbour search
# (at 160, about 25k distance tests: still less than building the k-d trees); above it the
# k-d tree path of `interaction_step_fast` + `orca_velocities` keeps the cost O(n log n).
FUSED_MAX = 160


class SimCAI(MotionModel):
    """ORCA + pairwise interactions (see the module docstring for parameters and units)."""

    name = "simcai"
    checks: ClassVar[Mapping[str, Check]] = {
        "type_params": type_table, "d_pub": POSITIVE, "d_soc": POSITIVE, "tau": POSITIVE,
        "phi": Range(0.0, 90.0), "rho": POSITIVE, "radius_factor": NON_NEGATIVE,
        "max_speed_factor": NON_NEGATIVE, "max_speed_floor": NON_NEGATIVE,
        "neighbor_dist": NON_NEGATIVE, "neighbor_dist_px": NON_NEGATIVE,
        "max_neighbors": NON_NEGATIVE, "time_horizon": POSITIVE, "eps": NON_NEGATIVE,
        "max_candidates": NON_NEGATIVE, "steer": Range(0.0, 1.0), "vertical_scale": POSITIVE,
    }
    # every type's value at once (type_params keeps its per-type overrides)
    search: ClassVar[Mapping[str, Search]] = {
        "d_pub": Search(1.0, 6.0), "d_soc": Search(0.25, 3.0), "tau": Search(1.0, 60.0, log=True),
        "phi": Search(1.0, 60.0), "rho": Search(0.05, 1.0, log=True),
        "radius_factor": Search(0.0, 1.0), "max_speed_factor": Search(0.8, 1.5),
        "max_speed_floor": Search(0.0, 0.05), "neighbor_dist": Search(0.5, 6.0),
        "time_horizon": Search(1.0, 30.0, log=True), "eps": Search(0.0, 0.5),
        "steer": Search(0.0, 1.0), "vertical_scale": Search(1.0, 10.0, log=True),
    }

    def __init__(self, type_params: dict[str, dict] | None = None, d_pub: float | None = None,
                 d_soc: float | None = None, tau: float | None = None, phi: float | None = None,
                 rho: float | None = None,
                 radius_factor: float = RVO_DEFAULTS["radius_factor"],
                 max_speed_factor: float = RVO_DEFAULTS["max_speed_factor"],
                 max_speed_floor: float = RVO_DEFAULTS["max_speed_floor"],
                 neighbor_dist: float = RVO_DEFAULTS["neighbor_dist"],
                 neighbor_dist_px: float | None = RVO_DEFAULTS["neighbor_dist_px"],
                 max_neighbors: int = RVO_DEFAULTS["max_neighbors"],
                 time_horizon: float = RVO_DEFAULTS["time_horizon"],
                 eps: float = 0.25, orca_for_interacting: bool = False,
                 max_candidates: int | None = RVO_DEFAULTS["max_neighbors"],
                 use_numba: bool = True, steer: float = 1.0, converging_only: bool = False,
                 vertical_scale: float = 1.0) -> None:
        self.check_params(locals())
        every_type = {"radius_factor": radius_factor, "max_speed_factor": max_speed_factor}
        for key, value in (("d_pub", d_pub), ("d_soc", d_soc), ("tau", tau), ("phi", phi),
                           ("rho", rho)):
            if value is not None:
                every_type[key] = value
        self.table: TypeTable = resolve_type_params(type_params, every_type)
        self.use_numba = bool(use_numba)  # the kernels, or the numpy reference they are tested on
        self._cos_phi, self._sin_phi = _cos_sin(self.table.phi)
        self.max_speed_floor = float(max_speed_floor)
        self.neighbor_dist = float(neighbor_dist)
        self.neighbor_dist_px = None if neighbor_dist_px is None else float(neighbor_dist_px)
        self.max_neighbors = int(max_neighbors)
        self.time_horizon = float(time_horizon)
        self.eps = float(eps)
        self.orca_for_interacting = orca_for_interacting
        self.max_candidates = max_candidates
        self.steer = float(steer)
        self.converging_only = bool(converging_only)
        self.vertical_scale = float(vertical_scale)

    def initial_carry(self) -> InteractionCarry:
        return InteractionCarry.empty()

    def predict(self, state: MotionState, carry: Any = None
                ) -> tuple[np.ndarray, InteractionCarry]:
        if self.vertical_scale != 1.0:
            out, carry = self._predict(stretched(state, self.vertical_scale), carry)
            return unstretched(out, self.vertical_scale), carry
        return self._predict(state, carry)

    def _predict(self, state: MotionState, carry: Any
                 ) -> tuple[np.ndarray, InteractionCarry]:
        n = len(state)
        if n == 0:
            return np.zeros((0, 2)), InteractionCarry.empty()
        p = np.asarray(state.positions, np.float64).reshape(n, 2)
        v = np.asarray(state.velocities, np.float64).reshape(n, 2)
        sizes = np.asarray(state.sizes, np.float64).reshape(n, 2)
        types = np.asarray(state.types, np.int64)
        widths, heights = np.maximum(sizes[:, 0], 0.0), np.maximum(sizes[:, 1], 0.0)
        dt = float(state.dt)

        if self.use_numba and n <= FUSED_MAX and not self.orca_for_interacting:
            return self._predict_fused(state, p, v, widths, heights, types, dt, carry)
        params = self.table.per_agent(types, heights)
        step = interaction_step_fast if self.use_numba else interaction_step
        inter = step(state.ids, p, v, params, dt, carry, self.max_candidates, self.steer,
                     self.converging_only)

        # ORCA agents as the rvo model makes them
        radii = self.table.radius_factor[types] * widths / 2
        speed = np.sqrt(v[:, 0] * v[:, 0] + v[:, 1] * v[:, 1])  # as rvo computes it
        max_speeds = np.maximum(self.table.max_speed_factor[types] * speed,
                                self.max_speed_floor * heights)
        if self.neighbor_dist_px is not None:
            neighbor_dist = self.neighbor_dist_px
        else:
            neighbor_dist = self.neighbor_dist * median(heights)

        # the scene: unmerged tracks, then one agent per merged pair (a < b)
        single = np.nonzero(~inter.merged)[0]
        a = np.nonzero(inter.merged & (np.arange(n) < inter.partner))[0]
        b = inter.partner[a]
        pos = np.concatenate([p[single], 0.5 * (p[a] + p[b])])
        vel = np.concatenate([v[single], 0.5 * (v[a] + v[b])])
        pref = np.concatenate([inter.pref_velocities[single], inter.pref_velocities[a]])
        rad = np.concatenate([radii[single], self.eps * (heights[a] + heights[b])])
        vmax = np.concatenate([max_speeds[single], np.maximum(max_speeds[a], max_speeds[b])])
        orca = self._orca(pos, vel, pref, rad, vmax, neighbor_dist, dt)

        out = np.empty((n, 2))
        out[single] = orca[:len(single)]
        pairs = inter.partner >= 0
        if self.orca_for_interacting:
            out[a] = out[b] = orca[len(single):]
            scene_of = np.full(n, -1, np.int64)
            scene_of[single] = np.arange(len(single))
            lone = np.nonzero(pairs & ~inter.merged)[0]
            out[lone] = self._orca_without_partner(scene_of[lone], scene_of[inter.partner[lone]],
                                                   pos, vel, pref, rad, vmax, neighbor_dist, dt)
        else:
            out[pairs] = inter.pref_velocities[pairs]
        return out, inter.carry

    def _predict_fused(self, state, p, v, widths, heights, types, dt, carry):
        """The whole prediction in one numba call (`interaction_kernel.simcai_frame`)."""
        ids, p, v = checked_frame(state.ids, p, v)
        if ((types < 0) | (types >= len(self.table.tau))).any():
            self.table.per_agent(types, heights)  # raises, naming the unknown type
        carry = InteractionCarry.empty() if carry is None else carry
        t = self.table
        out, pairs, frames, merged = simcai_frame(
            ids, p, v, widths, heights, types, t.radius_factor, t.max_speed_factor, t.d_pub,
            t.d_soc, t.tau, self._cos_phi, self._sin_phi, t.rho, self.max_speed_floor,
            self.neighbor_dist, -1.0 if self.neighbor_dist_px is None else self.neighbor_dist_px,
            self.max_neighbors, float(self.time_horizon), self.eps, dt,
            -1 if self.max_candidates is None else self.max_candidates,
            carry.intent_pairs.reshape(-1, 2), carry.intent_frames,
            carry.merged_pairs.reshape(-1, 2), self.steer, self.converging_only)
        return out, InteractionCarry(pairs, frames, merged)

    def _orca(self, pos, vel, pref, rad, vmax, neighbor_dist, dt) -> np.ndarray:
        return orca_velocities(pos, vel, pref, rad, vmax, neighbor_dist, self.max_neighbors,
                               self.time_horizon, dt)

    def _orca_without_partner(self, rows, partners, pos, vel, pref, rad, vmax, neighbor_dist,
                              dt) -> np.ndarray:
        """ORCA velocity of scene rows `rows`, each in the scene without its partner's row."""
        out = np.zeros((len(rows), 2))
        if len(rows) == 0:
            return out
        reach = neighbor_dist * (1 + 1e-9)  # orca_velocities applies the exact (strict) test
        near = cKDTree(pos).query_ball_point(pos[rows], r=reach)
        for j, (row, partner, idx) in enumerate(zip(rows, partners, near, strict=True)):
            idx = np.union1d(np.asarray(idx, np.int64), [row])  # sorted: the scene's order
            idx = idx[idx != partner]
            local = orca_velocities(pos[idx], vel[idx], pref[idx], rad[idx], vmax[idx],
                                    neighbor_dist, self.max_neighbors, self.time_horizon, dt)
            out[j] = local[np.searchsorted(idx, row)]
        return out
