"""`constvel-fit`: constant velocity, the velocity a least-squares fit over the last frames.

The fair velocity baseline (issue 14): any model that looks at a track's history could win by
denoising its velocity alone, so the constant-velocity baseline gets the same history. Each
frame the track's last `window` positions (kept by id in the carry, `history.TrackHistory`)
give the velocity as their least-squares slope; a track seen fewer than 2 frames keeps the
filter's velocity. `window=2` is the two-step difference (plain `constvel` on gt). The window
is fitted on train sequences (`harness tune --motion constvel-fit --objective prediction:k`).

Units: px, px/frame; `window` in frames.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np

from .base import MotionModel, MotionState
from .history import TrackHistory, fitted_velocity, history_of
from .params import Check, Range, Search


class ConstantVelocityFit(MotionModel):
    """Constant velocity from a least-squares fit over the last `window` frames."""

    name = "constvel-fit"
    checks: ClassVar[Mapping[str, Check]] = {"window": Range(2, 200)}
    search: ClassVar[Mapping[str, Any]] = {"window": Search(2, 30, integer=True)}

    def __init__(self, window: int = 8) -> None:
        self.check_params(locals())
        self.window = int(window)

    def initial_carry(self) -> TrackHistory:
        return TrackHistory.empty(self.window)

    def predict(self, state: MotionState, carry: Any = None) -> tuple[np.ndarray, TrackHistory]:
        history, positions, valid = history_of(carry, self.window).extended(state.ids,
                                                                             state.positions)
        slope, count = fitted_velocity(positions, valid)
        velocities = np.where((count >= 2)[:, None], slope,
                              np.asarray(state.velocities, np.float64).reshape(-1, 2))
        return velocities, history
