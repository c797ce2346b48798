"""DeepSORT's constant-velocity model: the filter's own velocity."""

from __future__ import annotations

from typing import Any

import numpy as np

from .base import MotionModel, MotionState


class ConstantVelocity(MotionModel):
    name = "constvel"

    def predict(self, state: MotionState, carry: Any = None) -> tuple[np.ndarray, Any]:
        return state.velocities.copy(), carry
