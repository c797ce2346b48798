"""Helbing & Molnar 1995 social force model as a tracking motion model (shared/docs/simcai.md).

One explicit Euler step of the social force equation for every track at once:

    v' = clip(v + dt * ((v_pref - v) / relaxation_time + sum_j w_ij f_ij))

f_ij = -grad_r V(b(r)), r = p_i - p_j, V(b) = V0 exp(-b / sigma) (Helbing & Molnar 1995, Phys.
Rev. E 51, 4282, eqs. 3-8), with, for `potential="elliptical"` (the paper's),

    2 b = sqrt((|r| + |r - s|)^2 - |s|^2),   s = v_j * step_time

(b is the semi-minor axis of the ellipse through p_i with foci p_j and p_j + s, the place j will
have reached after `step_time`), or, for `potential="circular"`, b = |r| - (R_i + R_j), radii
R = radius_factor * box width / 2. The field-of-view weight w_ij is 1 when -f_ij (roughly the
direction to j) lies within `fov_half_angle_deg` of i's preferred direction, else `fov_weight`
(the paper's c); an agent with zero preferred velocity sees all round. The result is clipped to
|v'| <= max_speed_factor * |v_pref| + max_speed_floor * h_i.

Preferred velocity. In tracking there is no goal: `predict` takes v_pref = the filter's velocity,
the same v the step starts from, so the driving term is identically zero and the prediction is
the constant-velocity prediction plus the neighbours' repulsion (and the max-speed clip).
Nothing pulls a deflected track back towards its old velocity inside the model; the Kalman
update with the next detection does that. `relaxation_time` therefore matters only through
`velocity_update(state, v_pref)` with a v_pref that differs from the state's velocities.

Units (pixel space, no camera). Positions, sizes px; velocities px/frame; times in frames (the
paper's seconds times the frame rate). Every length is in units of h_i, the box height of the
agent i that feels the force, so a far-away (small) agent interacts at small pixel distances and
scaling a whole scene (positions, sizes, velocities) by k scales every prediction by k:

    V0              h_i^2 / frame^2   (the potential is V0 h_i^2 exp(-b / (sigma h_i)))
    sigma           h_i
    neighbor_dist   h_i               (j is a neighbour of i when |p_i - p_j| < neighbor_dist h_i)
    max_speed_floor h_i / frame

Defaults: the paper's values (V0 = 2.1 m^2/s^2, sigma = 0.3 m, step 2 s, relaxation 0.5 s,
phi = 100 deg, c = 0.5, v_max = 1.3 v_pref) converted for a 1.75 m pedestrian at 25 fps and
rounded: V0 = 2.1 / 1.75^2 / 25^2 ~ 1e-3, sigma = 0.3 / 1.75 ~ 0.2, step_time = 50 frames,
relaxation_time = 12.5 frames. Why the correction is modest: a walking pedestrian moves ~0.03
h/frame (3 px/frame at h = 100 px). The largest single-neighbour force, at b = 0 and away from
the ellipse's foci, is V0 / sigma = 0.005 h/frame^2 (0.5 px/frame^2 at h = 100 px), so one frame
changes the velocity by at most ~1/6 of a typical speed; at b = sigma it is e^-1 of that and at
b = h about 0.7 percent. For other frame rates scale step_time and relaxation_time by fps / 25
and V0 and max_speed_floor by (25 / fps)^2 and 25 / fps.

Cut-off. Neighbours come from a k-d tree within neighbor_dist * h_i (never all pairs); beyond it
the force is taken as zero. With the elliptical potential b is 0 all along j's next step s, so
neighbor_dist should exceed |s| / h + a few sigma: the default 3 covers a pedestrian's step
(~1.5 h) plus 7.5 sigma (exp(-7.5) ~ 5e-4); fast agents (cars: |s| can be 10 h) need more.

Singular points, handled so the output is always finite: exactly on the segment [p_j, p_j + s]
(b has a kink there, the gradient is undefined) and for coincident agents with s = 0 the force is
0; within 1e-6 h_i of a focus, where |grad b| grows like 1/sqrt(distance), |grad b| is capped at
its value at 1e-6 h_i; b / (sigma h_i) is clipped below at -50 (deeply overlapping circles).
Box heights below 1e-9 px count as 1e-9 px. Agent types and ids are not used.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
from scipy.spatial import cKDTree

from ..agents import per_type_table
from .base import MotionModel, MotionState, stretched, unstretched
from .params import NON_NEGATIVE, POSITIVE, UNIT, Check, Choice, Range, Search, type_table

POTENTIALS = ("elliptical", "circular")
_MIN_HEIGHT = 1e-9  # px
_FOCUS_EPS = 1e-6  # h_i: |grad b| is capped at its value this close to a focus
_ON_SEGMENT = 1e-12  # |r/|r| + d/|d|| below this: on the segment, gradient undefined, force 0
_MIN_EXPONENT = -50.0  # b / (sigma h) clipped below (overlapping circles)


def _norm(x: np.ndarray) -> np.ndarray:
    return np.hypot(x[:, 0], x[:, 1])


def _unit(x: np.ndarray, norm: np.ndarray, tiny: float = 0.0) -> np.ndarray:
    """x / |x|, 0 where |x| <= tiny."""
    ok = norm > tiny
    return np.where(ok[:, None], x / np.where(ok, norm, 1.0)[:, None], 0.0)


def elliptical_b(r: np.ndarray, s: np.ndarray, focus_eps: np.ndarray | float = 0.0
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Helbing & Molnar's b(r) = sqrt((|r| + |r - s|)^2 - |s|^2) / 2 and grad_r b, per row.

    r, s: (k, 2). Written without cancellation: (|r| + |d|)^2 - |s|^2 = 2 (|r||d| + r.d) with
    d = r - s, and for r.d < 0, |r||d| + r.d = cross(r, s)^2 / (|r||d| - r.d). The gradient is
    (|r| + |d|) / (2 sqrt(|r||d|)) times the unit vector of r/|r| + d/|d| (the ellipse's normal);
    sqrt(|r||d|) is floored at `focus_eps` (a length, per row or scalar).
    """
    a, d = _norm(r), r - s
    c = _norm(d)
    rd = np.einsum("ij,ij->i", r, d)
    cross = r[:, 0] * s[:, 1] - r[:, 1] * s[:, 0]
    ac = a * c
    neg = rd < 0
    half_q = np.where(neg, cross**2 / np.where(neg, ac - rd, 1.0), ac + rd)
    b = np.sqrt(np.maximum(half_q, 0.0) / 2.0)
    normal = _unit(r, a) + _unit(d, c)
    direction = _unit(normal, _norm(normal), _ON_SEGMENT)
    root = np.sqrt(np.maximum(ac, np.square(focus_eps)))
    with np.errstate(divide="ignore", invalid="ignore"):
        magnitude = np.where(root > 0, (a + c) / (2.0 * np.where(root > 0, root, 1.0)), 0.0)
    return b, magnitude[:, None] * direction


def circular_b(r: np.ndarray, radius_sum: np.ndarray | float = 0.0
               ) -> tuple[np.ndarray, np.ndarray]:
    """b = |r| - (R_i + R_j) and grad_r b = r / |r| (0 for coincident agents), per row."""
    a = _norm(r)
    return a - radius_sum, _unit(r, a)


class SocialForce(MotionModel):
    """Helbing & Molnar 1995 social force (see the module docstring for the units and defaults).

    v0: potential strength, h_i^2/frame^2. sigma: potential range, h_i. step_time: the paper's
    Delta t (how far ahead j's step reaches), frames. relaxation_time: the paper's tau, frames.
    fov_half_angle_deg: the paper's phi, degrees. fov_weight: the paper's c, weight of neighbours
    outside the field of view, in [0, 1]. potential: "elliptical" (the paper's) or "circular".
    radius_factor: circular only, radius = radius_factor * box width / 2. neighbor_dist: cut-off,
    h_i. max_speed_factor: |v'| <= max_speed_factor * |v_pref| + max_speed_floor * h_i, with
    max_speed_floor in h_i/frame. vertical_scale: image y offsets count this many times in
    every distance (1: image space; the rvo model's depth cue, `base.stretched`).
    """

    name = "socialforce"
    checks: ClassVar[Mapping[str, Check]] = {
        "v0": NON_NEGATIVE, "sigma": POSITIVE, "step_time": NON_NEGATIVE,
        "relaxation_time": POSITIVE, "fov_half_angle_deg": Range(0.0, 180.0),
        "fov_weight": UNIT, "potential": Choice(POTENTIALS), "radius_factor": NON_NEGATIVE,
        "neighbor_dist": NON_NEGATIVE, "max_speed_factor": NON_NEGATIVE,
        "max_speed_floor": NON_NEGATIVE, "type_params": type_table, "vertical_scale": POSITIVE,
    }
    search: ClassVar[Mapping[str, Search]] = {
        "v0": Search(1e-5, 1e-2, log=True), "sigma": Search(0.05, 1.0, log=True),
        "step_time": Search(0.0, 100.0), "fov_half_angle_deg": Search(30.0, 180.0),
        "fov_weight": Search(0.0, 1.0), "neighbor_dist": Search(0.5, 6.0),
        "max_speed_factor": Search(0.8, 2.0), "vertical_scale": Search(1.0, 10.0, log=True),
    }

    def __init__(self, v0: float = 1e-3, sigma: float = 0.2, step_time: float = 50.0,
                 relaxation_time: float = 12.5, fov_half_angle_deg: float = 100.0,
                 fov_weight: float = 0.5, potential: str = "elliptical",
                 radius_factor: float = 1.0, neighbor_dist: float = 3.0,
                 max_speed_factor: float = 1.3, max_speed_floor: float = 0.01,
                 type_params: dict[str, dict] | None = None, vertical_scale: float = 1.0
                 ) -> None:
        self.check_params(locals())
        self.vertical_scale = float(vertical_scale)
        self.v0, self.sigma, self.step_time = float(v0), float(sigma), float(step_time)
        self.relaxation_time = float(relaxation_time)
        self.fov_half_angle_deg, self.fov_weight = float(fov_half_angle_deg), float(fov_weight)
        self.potential, self.radius_factor = potential, float(radius_factor)
        self.neighbor_dist = float(neighbor_dist)
        # per agent type: radius_factor (circular potential) and max_speed_factor
        table = per_type_table({"radius_factor": float(radius_factor),
                                "max_speed_factor": float(max_speed_factor)}, type_params,
                               "socialforce")
        self.type_radius_factor = table["radius_factor"]
        self.type_max_speed_factor = table["max_speed_factor"]
        self.max_speed_factor, self.max_speed_floor = float(max_speed_factor), float(
            max_speed_floor)

    # -- one pair (vectorised over rows) ------------------------------------------------------

    def _b(self, r: np.ndarray, s: np.ndarray, h: np.ndarray, radius_sum: np.ndarray
           ) -> tuple[np.ndarray, np.ndarray]:
        if self.potential == "elliptical":
            return elliptical_b(r, s, _FOCUS_EPS * h)
        return circular_b(r, radius_sum)

    def pair_potential(self, r: np.ndarray, s: np.ndarray, h: np.ndarray,
                       radius_sum: np.ndarray | float = 0.0) -> np.ndarray:
        """V = v0 h^2 exp(-b / (sigma h)), px^2/frame^2, per row.

        r = p_i - p_j (k, 2) px; s = v_j * step_time (k, 2) px (elliptical only); h (k,) px, the
        box height of i; radius_sum (k,) px, R_i + R_j (circular only).
        """
        r, s = np.asarray(r, float).reshape(-1, 2), np.asarray(s, float).reshape(-1, 2)
        h = np.maximum(np.broadcast_to(np.asarray(h, float), len(r)), _MIN_HEIGHT)
        b, _ = self._b(r, s, h, np.broadcast_to(np.asarray(radius_sum, float), len(r)))
        scale = self.sigma * h
        return self.v0 * h**2 * np.exp(-np.maximum(b / scale, _MIN_EXPONENT))

    def pair_force(self, r: np.ndarray, s: np.ndarray, h: np.ndarray,
                   radius_sum: np.ndarray | float = 0.0) -> np.ndarray:
        """f = -grad_r V, px/frame^2, (k, 2), before the field-of-view weight (analytic)."""
        r, s = np.asarray(r, float).reshape(-1, 2), np.asarray(s, float).reshape(-1, 2)
        h = np.maximum(np.broadcast_to(np.asarray(h, float), len(r)), _MIN_HEIGHT)
        b, grad_b = self._b(r, s, h, np.broadcast_to(np.asarray(radius_sum, float), len(r)))
        scale = self.sigma * h
        dv_db = self.v0 * h**2 / scale * np.exp(-np.maximum(b / scale, _MIN_EXPONENT))
        return dv_db[:, None] * grad_b

    def fov_weights(self, heading: np.ndarray, force: np.ndarray) -> np.ndarray:
        """w(e, -f): 1 where -f is within phi of the heading (or the heading is 0), else c."""
        speed = _norm(heading)
        facing = -np.einsum("ij,ij->i", _unit(heading, speed), force)
        cos_phi = math.cos(math.radians(self.fov_half_angle_deg))
        seen = (speed == 0) | (facing >= _norm(force) * cos_phi)
        return np.where(seen, 1.0, self.fov_weight)

    # -- all tracks ---------------------------------------------------------------------------

    def neighbours(self, positions: np.ndarray, heights: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
        """Ordered pairs (i, j), i != j, with |p_i - p_j| < neighbor_dist * h_i (k-d tree)."""
        n = len(positions)
        if n < 2 or self.neighbor_dist == 0:
            empty = np.zeros(0, np.int64)
            return empty, empty
        cutoff = self.neighbor_dist * np.maximum(heights, _MIN_HEIGHT)
        found = cKDTree(positions).query_ball_point(positions, r=cutoff, return_sorted=False)
        counts = np.fromiter(map(len, found), np.int64, n)
        i = np.repeat(np.arange(n, dtype=np.int64), counts)
        j = np.fromiter(itertools.chain.from_iterable(found), np.int64, int(counts.sum()))
        keep = (i != j) & (_norm(positions[i] - positions[j]) < cutoff[i])
        return i[keep], j[keep]

    def velocity_update(self, state: MotionState, v_pref: np.ndarray) -> np.ndarray:
        """v' (n, 2) px/frame: one Euler step of dt frames from state.velocities toward v_pref."""
        n = len(state)
        if n == 0:
            return np.zeros((0, 2))
        pos = np.asarray(state.positions, float).reshape(n, 2)
        vel = np.asarray(state.velocities, float).reshape(n, 2)
        v_pref = np.asarray(v_pref, float).reshape(n, 2)
        sizes = np.asarray(state.sizes, float).reshape(n, 2)
        h = np.maximum(sizes[:, 1], _MIN_HEIGHT)
        types = np.asarray(state.types, np.int64).reshape(n)
        acc = (v_pref - vel) / self.relaxation_time
        i, j = self.neighbours(pos, h)
        if len(i):
            rf = self.type_radius_factor[types]
            radius_sum = (rf[i] * sizes[i, 0] + rf[j] * sizes[j, 0]) / 2.0
            f = self.pair_force(pos[i] - pos[j], vel[j] * self.step_time, h[i], radius_sum)
            f *= self.fov_weights(v_pref[i], f)[:, None]
            acc[:, 0] += np.bincount(i, weights=f[:, 0], minlength=n)
            acc[:, 1] += np.bincount(i, weights=f[:, 1], minlength=n)
        new = vel + state.dt * acc
        v_max = self.type_max_speed_factor[types] * _norm(v_pref) + self.max_speed_floor * h
        speed = _norm(new)
        over = speed > v_max
        return new * np.where(over, v_max / np.where(over, speed, 1.0), 1.0)[:, None]

    def predict(self, state: MotionState, carry: Any = None) -> tuple[np.ndarray, Any]:
        """v_pref = the filter's velocities (no goal in tracking): constvel plus repulsion."""
        if self.vertical_scale == 1.0:
            return self.velocity_update(state, state.velocities), carry
        scaled = stretched(state, self.vertical_scale)
        return unstretched(self.velocity_update(scaled, scaled.velocities),
                           self.vertical_scale), carry
