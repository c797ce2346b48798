"""The motion model interface: all tracks at once in, one predicted velocity per track out.

A motion model is a pure function of arrays. Models that remember something between frames
(SimCAI's intent counters) take it in and hand it back as `carry`; the tracker keeps it. Models
register by subclassing with a `name`, and their constructor's keyword arguments (with
defaults and units documented) are their config schema.

Constructors call `self.check_params(locals())` first; a model declares each parameter's range
in its `checks` (trackers/motion/params.py), its type by the annotation.

Units: positions and sizes in pixels, velocities in pixels per frame, `dt` = 1 frame, unless a
model documents otherwise.
"""

from __future__ import annotations

import inspect
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from .params import Check, Search, check_params, declared_types


@dataclass(frozen=True)
class MotionState:
    """The tracks at time t, as the Kalman filter sees them (n tracks, any order)."""

    ids: np.ndarray  # (n,) int64 track ids: stable across frames, break exact ties
    positions: np.ndarray  # (n, 2) box centres (x + w/2, y + h/2), px
    velocities: np.ndarray  # (n, 2) filter velocities, px/frame
    sizes: np.ndarray  # (n, 2) box width, height, px
    types: np.ndarray  # (n,) int64 AgentType
    dt: float = 1.0  # frames per step

    def __len__(self) -> int:
        return len(self.ids)

    @staticmethod
    def empty() -> MotionState:
        z2 = np.zeros((0, 2))
        return MotionState(np.zeros(0, np.int64), z2, z2, z2, np.zeros(0, np.int64))


def stretched(state: MotionState, vertical_scale: float) -> MotionState:
    """The state with image y (positions and velocities) multiplied by `vertical_scale`.

    A depth cue for cameras that look along the road (shared/docs/simcai.md, "Coordinates"):
    there a vertical image offset between two agents is mostly a difference in depth, many
    times larger on the ground than the same horizontal offset, so neighbours stacked in the
    image (occluding, not colliding) should count as far apart. Models that take
    `vertical_scale` measure distances in this stretched space and divide the y of the
    velocities they predict by it again (`unstretched`); 1 is plain image space, and the
    right value for a top view. Sizes (radii, box heights as units) are not stretched.
    """
    if vertical_scale == 1.0:
        return state
    k = np.array([1.0, vertical_scale])
    return MotionState(state.ids, np.asarray(state.positions, np.float64) * k,
                       np.asarray(state.velocities, np.float64) * k, state.sizes, state.types,
                       state.dt)


def unstretched(velocities: np.ndarray, vertical_scale: float) -> np.ndarray:
    """Velocities predicted in the stretched space back in image space (`stretched`)."""
    if vertical_scale == 1.0:
        return velocities
    return np.asarray(velocities, np.float64) / np.array([1.0, vertical_scale])


MOTION_MODELS: dict[str, type[MotionModel]] = {}


class MotionModel(ABC):
    """Predict every track's velocity for t + dt from the joint state at t."""

    name: ClassVar[str]
    # Constructor parameter -> its allowed values (a Range, a Choice or a check function);
    # the types come from the constructor's annotations. See `check_params`.
    checks: ClassVar[Mapping[str, Check]] = {}
    # Constructor parameter -> where `harness tune` searches it (scalars only; the rest keep
    # their values). Empty: nothing to tune.
    search: ClassVar[Mapping[str, Search]] = {}

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if not inspect.isabstract(cls):
            MOTION_MODELS[cls.name] = cls

    def check_params(self, values: Mapping[str, Any]) -> None:
        """The constructor's arguments (its `locals()`, first thing) against their annotations
        and `checks`: a bad one is a ValueError naming it, the value and what is expected,
        before it can reach a kernel (a string in numba, NaN in a comparison)."""
        check_params(self.name, declared_types(type(self).__init__), self.checks, values)

    def initial_carry(self) -> Any:
        """What the model remembers before the first frame (None for memoryless models)."""
        return None

    @abstractmethod
    def predict(self, state: MotionState, carry: Any = None) -> tuple[np.ndarray, Any]:
        """(velocities (n, 2) px/frame, carry for the next frame)."""


def get_motion_model(name: str, **params: Any) -> MotionModel:
    """Instantiate a registered model; unknown names and parameters are clear errors."""
    try:
        cls = MOTION_MODELS[name.lower()]
    except KeyError:
        known = ", ".join(sorted(MOTION_MODELS))
        raise ValueError(f"unknown motion model {name!r}; known: {known}") from None
    accepted = set(inspect.signature(cls).parameters)
    unknown = sorted(set(params) - accepted)
    if unknown:
        raise ValueError(f"motion model {name!r} has no parameter {unknown[0]!r}; "
                         f"it takes: {', '.join(sorted(accepted)) or 'none'}")
    return cls(**params)
