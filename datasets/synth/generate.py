"""A scene from a spec: road, camera, simulated tracks, and the gt a benchmark scores.

gt rows: every agent whose box reaches the image by at least a pixel each way, box clipped to
the image, class = agent type id (1 pedestrian ... 6 bus/truck), visibility = visible share of
the full box (occlusion and image border, see visibility.py); boxes seen less than
`spec.min_visibility` get conf 0 (ignored by the scorer, like MOTChallenge's ignore flag) and
keep their visibility. Coordinates are rounded to 0.01 px and visibility to 0.001, so the
exported text files read back to the same numbers.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..boxes import Boxes
from ..classes import SYNTH_CLASS_MAP
from ..rules import EvalRules, rules_for
from ..seqinfo import SeqInfo
from ..sequence import Sequence, check_split
from .camera import Camera, build_camera
from .layout import Layout, build_layout
from .model import MIN_BOX_PX, Simulation, Tracks
from .presets import PRESETS, SceneSpec, preset, scene_spec
from .visibility import clip_boxes, visibility

BENCHMARK = "SYNTH"
# Every agent type is scored, boxes marked conf 0 are ignored (datasets/rules.py, SYNTH).
RULES: EvalRules = rules_for("SYNTH")
BOX_DECIMALS, VIS_DECIMALS = 2, 3
_SEED_SUFFIX = re.compile(r"^(?P<base>.+)-seed(?P<seed>\d+)$")
# Any density by name (the scaling benchmark's scenes): synth-<view>-<agents>-f<frames>.
_DENSITY_NAME = re.compile(r"^synth-(?P<view>front|top)-(?P<agents>\d+)-f(?P<frames>\d+)$")
DENSITY_NAME_FORM = "synth-<front|top>-<agents>-f<frames>[-seedN]"


@dataclass(frozen=True)
class SynthScene:
    """A generated sequence: what was asked for, the world it ran in, and its gt."""

    spec: SceneSpec
    layout: Layout
    camera: Camera
    tracks: Tracks  # world state of every agent in every frame (in view or not)
    gt: Boxes
    info: SeqInfo
    boardings: np.ndarray  # (k, 3): frame, pedestrian id, vehicle id; the track ends there

    @property
    def name(self) -> str:
        return self.info.name

    def sequence(self, root: str | Path | None = None, split: str = "train") -> Sequence:
        """As the dataset adapters hand sequences over. `path` is where an export would be;
        it does not exist until `export()` writes it (so no images, no det files)."""
        path = Path(root or ".") / BENCHMARK / check_split(split) / self.name
        return Sequence(self.name, BENCHMARK, split, path, self.info, self.gt, RULES,
                        SYNTH_CLASS_MAP)


def sequence_name(spec: SceneSpec) -> str:
    return spec.name if spec.seed == 0 else f"{spec.name}-seed{spec.seed}"


def parse_name(name: str) -> tuple[str, int]:
    """'dense-100-seed7' -> ('dense-100', 7); a plain name has seed 0."""
    match = _SEED_SUFFIX.match(name)
    if match and match["base"] in PRESETS:
        return match["base"], int(match["seed"])
    return name, 0


def density_name(agents: int, frames: int, view: str, seed: int = 0) -> str:
    """The sequence name `spec_for_name` reads back as `make_scene(agents, frames, seed, view)`."""
    base = f"synth-{view}-{int(agents)}-f{int(frames)}"
    return base if seed == 0 else f"{base}-seed{int(seed)}"


def spec_for_name(name: str) -> SceneSpec | None:
    """A preset name, or a density name (`DENSITY_NAME_FORM`), either with an optional
    `-seedN`; None for any other name."""
    match = _SEED_SUFFIX.match(name)
    base, seed = (match["base"], int(match["seed"])) if match else (name, 0)
    if base in PRESETS:
        return preset(base, seed=seed)
    density = _DENSITY_NAME.match(base)
    if density is None or int(density["agents"]) < 1 or int(density["frames"]) < 1:
        return None
    spec = scene_spec(int(density["agents"]), int(density["frames"]), seed, density["view"])
    return replace(spec, name=base)


def _readonly(*arrays: np.ndarray) -> None:
    for array in arrays:
        array.flags.writeable = False


def ground_truth(tracks: Tracks, spec: SceneSpec) -> Boxes:
    """Clip, keep what reaches the image, measure visibility, mark hidden boxes conf 0."""
    finite = np.isfinite(tracks.xywh).all(axis=1)
    clipped = np.full_like(tracks.xywh, np.nan)
    clipped[finite] = clip_boxes(tracks.xywh[finite], spec.width, spec.height)
    keep = finite & (clipped[:, 2] >= MIN_BOX_PX) & (clipped[:, 3] >= MIN_BOX_PX)
    vis = visibility(tracks.frame[keep], tracks.xywh[keep], tracks.depth[keep], spec.width,
                     spec.height, occlusion=spec.view == "front")
    vis = np.round(np.clip(vis, 0.0, 1.0), VIS_DECIMALS)
    box = clipped[keep]
    x0 = np.round(box[:, 0], BOX_DECIMALS)
    y0 = np.round(box[:, 1], BOX_DECIMALS)
    w = np.round(np.round(box[:, 0] + box[:, 2], BOX_DECIMALS) - x0, BOX_DECIMALS)
    h = np.round(np.round(box[:, 1] + box[:, 3], BOX_DECIMALS) - y0, BOX_DECIMALS)
    conf = (vis >= spec.min_visibility).astype(np.float64)
    gt = Boxes(frame=tracks.frame[keep].astype(np.int64), id=tracks.id[keep].astype(np.int64),
               xywh=np.column_stack([x0, y0, w, h]), conf=conf,
               cls=tracks.type[keep].astype(np.int64), vis=vis)
    _readonly(gt.frame, gt.id, gt.xywh, gt.conf, gt.cls, gt.vis, gt.row)
    return gt


def generate(spec: SceneSpec | str, seed: int | None = None, frames: int | None = None
             ) -> SynthScene:
    """Generate a scene: a preset name (with `seed`, `frames`) or a full SceneSpec.

    Deterministic: numpy's default_rng(spec.seed) is the only source of randomness."""
    if isinstance(spec, str):
        spec = preset(spec, seed=seed or 0, frames=frames)
    else:
        if seed is not None:
            spec = replace(spec, seed=int(seed))
        if frames is not None:
            spec = replace(spec, frames=int(frames))
    rng = np.random.default_rng(spec.seed)
    layout = build_layout(spec, rng)
    camera = build_camera(spec, layout)
    simulation = Simulation(spec, layout, camera, rng)
    tracks = simulation.run()
    boardings = simulation.boarded()
    _readonly(boardings, *(getattr(tracks, name) for name in Tracks.__dataclass_fields__))
    gt = ground_truth(tracks, spec)
    info = SeqInfo(sequence_name(spec), spec.frames, spec.width, spec.height, float(spec.fps))
    return SynthScene(spec, layout, camera, tracks, gt, info, boardings)


def make_scene(agents: int, frames: int = 300, seed: int = 0, view: str | None = None,
               **overrides: object) -> SynthScene:
    """A scene at any target density: `agents` per frame in view (10, 30, ... 3000)."""
    return generate(scene_spec(agents, frames, seed, view, **overrides))


@lru_cache(maxsize=8)
def cached_spec(spec: SceneSpec) -> SynthScene:
    """A scene generated once per process (datasets are loaded several times a run). The
    arrays are read-only, so callers cannot change what the next caller gets."""
    return generate(spec)


def cached_scene(name: str, seed: int = 0, fps: float | None = None) -> SynthScene:
    """A preset by name, through the one cache of scenes (`cached_spec`)."""
    spec = preset(name, seed=seed)
    if fps is not None:
        spec = replace(spec, fps=float(fps))
    return cached_spec(spec)
