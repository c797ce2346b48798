"""Synthetic dense heterogeneous traffic with exact gt, at any density (docs/synth.md).

`generate(preset_or_spec)` and `make_scene(agents, frames, seed, view)` return a SynthScene
(its `.sequence()` is a roadtrack Sequence); `export(...)` writes MOTChallenge layout; the
dataset `synth` is registered by importing `roadtrack.datasets.registry`.
"""

from .export import export
from .generate import SynthScene, cached_scene, generate, make_scene
from .presets import PRESET_NAMES, PRESETS, SceneSpec, preset, scene_spec

__all__ = [
    "PRESETS",
    "PRESET_NAMES",
    "SceneSpec",
    "SynthScene",
    "cached_scene",
    "export",
    "generate",
    "make_scene",
    "preset",
    "scene_spec",
]
