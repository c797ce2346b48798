"""Scene presets: what a synthetic sequence is made of, from sparse (10 agents) to extreme (3000).

A `SceneSpec` fixes everything the output depends on: target agents per frame, frames, view,
seed, image size, type mix and how tightly traffic is packed. The road itself (lanes,
streets, length) is derived from these in `layout.py`, so one number, the target density,
scales the scene.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .agents import BICYCLE, BUS_TRUCK, CAR, PEDESTRIAN, THREE_WHEELER, TWO_WHEELER

VIEWS = ("front", "top")

# Mixed traffic as in the RoadTrack paper's TRAF videos (Asian cities): many two-wheelers and
# pedestrians, rickshaws, cars, a few buses and trucks.
URBAN_MIX: tuple[tuple[int, float], ...] = (
    (PEDESTRIAN, 0.30), (BICYCLE, 0.06), (TWO_WHEELER, 0.26), (THREE_WHEELER, 0.10),
    (CAR, 0.22), (BUS_TRUCK, 0.06),
)

# Packing as a function of the target agents per frame, interpolated in log(agents): free road
# between vehicles in a lane (m) and pedestrians per m^2 of sidewalk.
DENSITY_ANCHORS = np.array([10.0, 30.0, 100.0, 300.0, 1000.0, 3000.0])
GAP_ANCHORS = np.array([26.0, 16.0, 9.0, 6.0, 4.0, 3.0])
PED_DENSITY_ANCHORS = np.array([0.06, 0.12, 0.25, 0.45, 0.6, 0.75])


@dataclass(frozen=True)
class SceneSpec:
    """Everything a generated scene depends on: same spec, same arrays, bit for bit."""

    name: str
    agents: int  # target agents per frame in view (gt rows per frame)
    frames: int
    view: str = "front"  # "front": perspective from a raised camera; "top": orthographic
    seed: int = 0
    fps: float = 30.0
    width: int = 1280
    height: int = 720
    mix: tuple[tuple[int, float], ...] = URBAN_MIX
    vehicle_gap: float | None = None  # free road between vehicles (m); None: from `agents`
    ped_density: float | None = None  # pedestrians per m^2 of sidewalk; None: from `agents`
    cross_fraction: float = 0.5  # pedestrians who cross the road (at the zebra or anywhere)
    zebra_fraction: float = 0.6  # of those, the ones who use the crossing
    stop_fraction: float = 0.5  # rickshaws and buses that stop at the curb to pick people up
    min_visibility: float = 0.1  # gt boxes less visible than this get conf 0 (ignored)
    warmup_s: float = 2.0  # seconds simulated before frame 1, so traffic has settled

    def __post_init__(self) -> None:
        if self.view not in VIEWS:
            raise ValueError(f"unknown view {self.view!r}; expected one of {', '.join(VIEWS)}")
        if self.agents < 1 or self.frames < 1:
            raise ValueError(f"agents and frames must be >= 1, got {self.agents}, {self.frames}")
        if isinstance(self.seed, bool) or int(self.seed) != self.seed:
            raise ValueError(f"seed must be an integer, got {self.seed!r}")
        if self.width < 64 or self.height < 64 or self.fps <= 0:
            raise ValueError("image size must be at least 64 x 64 and fps positive")

    @property
    def gap(self) -> float:
        if self.vehicle_gap is not None:
            return float(self.vehicle_gap)
        return float(np.interp(np.log(self.agents), np.log(DENSITY_ANCHORS), GAP_ANCHORS))

    @property
    def sidewalk_density(self) -> float:
        if self.ped_density is not None:
            return float(self.ped_density)
        return float(np.interp(np.log(self.agents), np.log(DENSITY_ANCHORS),
                               PED_DENSITY_ANCHORS))

    @property
    def dt(self) -> float:
        return 1.0 / self.fps


PRESETS: dict[str, SceneSpec] = {
    spec.name: spec
    for spec in (
        SceneSpec("sparse-10", 10, 300, "front"),
        SceneSpec("urban-30", 30, 300, "front"),
        SceneSpec("dense-100", 100, 300, "front"),
        SceneSpec("crowd-300", 300, 300, "top"),
        SceneSpec("jam-1000", 1000, 200, "top", width=1920, height=1080),
        SceneSpec("extreme-3000", 3000, 200, "top", width=1920, height=1080),
    )
}
PRESET_NAMES = tuple(PRESETS)


def preset(name: str, seed: int = 0, frames: int | None = None) -> SceneSpec:
    """The named preset with its seed (and optionally a different number of frames)."""
    try:
        spec = PRESETS[name]
    except KeyError:
        raise ValueError(f"unknown synth preset {name!r}; known: {', '.join(PRESETS)}") from None
    return replace(spec, seed=int(seed), frames=spec.frames if frames is None else int(frames))


def scene_spec(agents: int, frames: int = 300, seed: int = 0, view: str | None = None,
               **overrides: object) -> SceneSpec:
    """A spec for any target density (the scaling benchmark's 10 ... 3000 agents a frame).

    Without `view`: front up to 100 agents, top beyond (a front view of a thousand agents is
    mostly boxes a few pixels tall near the horizon).
    """
    view = view or ("front" if agents <= 100 else "top")
    name = f"synth-{view}-{int(agents)}"
    if int(agents) >= 1000 and "width" not in overrides:
        overrides = {"width": 1920, "height": 1080, **overrides}
    return SceneSpec(name, int(agents), int(frames), view, int(seed), **overrides)  # type: ignore[arg-type]
