"""The `rvo` motion model: ORCA (van den Berg et al. 2011) over all tracks of a frame.

Every track is an agent: position = box centre, v_pref = the filter's velocity, radius from the
box width. ORCA (`orca.orca_velocities`, RVO2's semantics) returns the velocity nearest to v_pref
that avoids collisions with the nearest neighbours within `time_horizon`, which the tracker then
uses as the predicted velocity.

Units: px and px/frame (the MotionModel convention); `time_horizon` in frames; `dt` is the
state's (frames per step). Distances scale with box size (shared/docs/simcai.md, "Coordinates"),
so one parameter set serves front and top views.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np

from ..agents import per_type_table
from .base import MotionModel, MotionState, stretched, unstretched
from .orca import orca_velocities
from .params import NON_NEGATIVE, POSITIVE, Check, Search, type_table


def median(values: np.ndarray) -> float:
    """np.median's value without its overhead (it dominated the step on a few agents)."""
    s = np.sort(values)
    m = len(s) // 2
    return float(s[m]) if len(s) % 2 else float((s[m - 1] + s[m]) / 2)


class RVO(MotionModel):
    """ORCA over the frame's tracks.

    radius_factor: agent radius = radius_factor * box width / 2 (px). Default 0.5, a quarter of
        the width: in image space the boxes of neighbours at different depths overlap
        (occlusion) and side-by-side vehicles in dense traffic touch; with discs of the full
        half width most such pairs would count as colliding and get ORCA's one-step push apart
        (the 1/dt case), a spurious jump in the prediction. A starting value to tune.
    neighbor_dist: neighbourhood radius in median box heights of the frame's tracks (px =
        neighbor_dist * median height). Default 3: it must exceed relative speed *
        time_horizon + combined radius for the pairs that can matter (about one box height at
        0.1 box heights per frame over 10 frames).
    neighbor_dist_px: a fixed neighbourhood radius in px instead (None: use neighbor_dist).
    max_neighbors: ORCA against at most this many nearest neighbours (default 10, RVO2's usual).
    time_horizon: frames (default 10): ORCA avoids collisions predicted within this time; short,
        since the tracker predicts one step ahead and far-off encounters are resolved by the
        road users in ways it cannot foresee.
    max_speed_factor: max speed = max(max_speed_factor * |v_pref|, max_speed_floor * box
        height), px/frame (default 1.2): ORCA never speeds a track up by more than 20 %.
    max_speed_floor: box heights per frame (default 0.02): the max speed of a (nearly)
        stationary track, so a neighbour can still push it aside.
    type_params: per agent type overrides of radius_factor and max_speed_factor, e.g.
        {"bus_truck": {"radius_factor": 0.8}} (type names of trackers/agents.py).
    vertical_scale: image y offsets count this many times in every distance (default 1: plain
        image space, right for a top view). A depth cue for a camera looking along the road,
        where agents stacked in the image are at different depths, not colliding
        (`base.stretched`; measured in docs/prediction.md).
    """

    name = "rvo"
    checks: ClassVar[Mapping[str, Check]] = {
        "radius_factor": NON_NEGATIVE, "neighbor_dist": NON_NEGATIVE,
        "neighbor_dist_px": NON_NEGATIVE, "max_neighbors": NON_NEGATIVE,
        "time_horizon": POSITIVE, "max_speed_factor": NON_NEGATIVE,
        "max_speed_floor": NON_NEGATIVE, "type_params": type_table, "vertical_scale": POSITIVE,
    }
    search: ClassVar[Mapping[str, Search]] = {
        "radius_factor": Search(0.0, 1.0), "neighbor_dist": Search(0.5, 6.0),
        "time_horizon": Search(1.0, 30.0, log=True), "max_speed_factor": Search(0.8, 1.5),
        "max_speed_floor": Search(0.0, 0.05), "vertical_scale": Search(1.0, 10.0, log=True),
    }

    def __init__(self, radius_factor: float = 0.5, neighbor_dist: float = 3.0,
                 neighbor_dist_px: float | None = None, max_neighbors: int = 10,
                 time_horizon: float = 10.0, max_speed_factor: float = 1.2,
                 max_speed_floor: float = 0.02, type_params: dict[str, dict] | None = None,
                 vertical_scale: float = 1.0) -> None:
        self.check_params(locals())
        self.radius_factor = float(radius_factor)
        self.neighbor_dist = float(neighbor_dist)
        self.neighbor_dist_px = None if neighbor_dist_px is None else float(neighbor_dist_px)
        self.max_neighbors = int(max_neighbors)
        self.time_horizon = float(time_horizon)
        self.max_speed_factor = float(max_speed_factor)
        self.max_speed_floor = float(max_speed_floor)
        self.vertical_scale = float(vertical_scale)
        table = per_type_table({"radius_factor": self.radius_factor,
                                "max_speed_factor": self.max_speed_factor}, type_params, "rvo")
        self.type_radius_factor = table["radius_factor"]
        self.type_max_speed_factor = table["max_speed_factor"]

    def predict(self, state: MotionState, carry: Any = None) -> tuple[np.ndarray, Any]:
        n = len(state)
        if n == 0:
            return np.zeros((0, 2)), carry
        state = stretched(state, self.vertical_scale)
        sizes = np.asarray(state.sizes, np.float64)
        heights = np.maximum(sizes[:, 1], 0.0)
        pref = np.asarray(state.velocities, np.float64)
        types = np.asarray(state.types, np.int64)
        radii = self.type_radius_factor[types] * np.maximum(sizes[:, 0], 0.0) / 2
        if self.neighbor_dist_px is not None:
            neighbor_dist = self.neighbor_dist_px
        else:
            neighbor_dist = self.neighbor_dist * median(heights)
        speed = np.sqrt(pref[:, 0] * pref[:, 0] + pref[:, 1] * pref[:, 1])
        max_speeds = np.maximum(self.type_max_speed_factor[types] * speed,
                                self.max_speed_floor * heights)
        velocities = orca_velocities(state.positions, pref, pref, radii, max_speeds,
                                     neighbor_dist, self.max_neighbors, self.time_horizon,
                                     float(state.dt))
        return unstretched(velocities, self.vertical_scale), carry
