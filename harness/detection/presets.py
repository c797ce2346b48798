"""Named detection-error models for `gt-noise[:PRESET]`: built in, shipped as fitted YAML files
(harness/detection/presets/*.yaml), or a user's file (`gt-noise:path/to/preset.yaml`).

A preset file is what `harness detect fit` writes:

```yaml
name: mot17-frcnn
provenance: {data: ..., detector: ..., command: ..., date: ..., sequences: [...]}
model: {...}        # NoiseModel.to_dict(): what the simulation reads
uncertainty: {...}  # standard errors of the fitted parameters (informational)
```
Only `model` changes the detections (and the cache key); the rest documents where it came
from. Unknown keys are refused, as everywhere.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from roadtrack.harness.detection.noise_model import (
    BetaScores,
    BoxError,
    IndependentMisses,
    NoiseModel,
    ScatteredFalsePositives,
)

# The original hand-set presets (gtnoise.py documents each), as flat parameters.
PARAMETER_PRESETS: dict[str, dict[str, float]] = {
    "maskrcnn-like": {
        "base_miss": 0.05, "occlusion_miss": 0.6, "small_miss": 0.2, "small_height": 20.0,
        "jitter": 0.04, "fp_per_frame": 0.5, "tp_score_a": 5.0, "tp_score_b": 1.5,
        "fp_score_a": 1.5, "fp_score_b": 4.0, "occlusion_score": 0.5,
    },
    "clean": {
        "base_miss": 0.0, "occlusion_miss": 0.0, "small_miss": 0.0, "small_height": 20.0,
        "jitter": 0.01, "fp_per_frame": 0.0, "tp_score_a": 5.0, "tp_score_b": 1.5,
        "fp_score_a": 1.5, "fp_score_b": 4.0, "occlusion_score": 0.5,
    },
    "noisy": {
        "base_miss": 0.15, "occlusion_miss": 0.8, "small_miss": 0.35, "small_height": 30.0,
        "jitter": 0.08, "fp_per_frame": 2.0, "tp_score_a": 3.0, "tp_score_b": 2.0,
        "fp_score_a": 1.5, "fp_score_b": 4.0, "occlusion_score": 0.5,
    },
}
PARAMS = tuple(PARAMETER_PRESETS["maskrcnn-like"])
MISS_PARAMS = ("base_miss", "occlusion_miss", "small_miss", "small_height")
SCORE_PARAMS = {"tp_score_a": "tp_a", "tp_score_b": "tp_b", "fp_score_a": "fp_a",
                "fp_score_b": "fp_b", "occlusion_score": "occlusion_score"}
FILE_KEYS = {"name", "provenance", "model", "uncertainty", "fit"}


def model_from_parameters(p: dict[str, float]) -> NoiseModel:
    """The original model's flat parameters as a NoiseModel (independent misses, fresh
    Gaussian jitter, scattered false positives, Beta scores, geometric occlusion)."""
    return NoiseModel(
        misses=IndependentMisses(**{k: p[k] for k in MISS_PARAMS}),
        box=BoxError(sigma=(p["jitter"],) * 4),
        false_positives=ScatteredFalsePositives(p["fp_per_frame"]),
        scores=BetaScores(**{v: p[k] for k, v in SCORE_PARAMS.items()}),
    )


def shipped_presets() -> dict[str, Path]:
    """The fitted presets that ship with the package, by name."""
    folder = resources.files("roadtrack.harness.detection") / "presets"
    return {Path(str(f)).stem: Path(str(f)) for f in folder.iterdir()
            if str(f).endswith(".yaml")}


def preset_names() -> list[str]:
    return sorted([*PARAMETER_PRESETS, *shipped_presets()])


def is_file_spec(preset: str) -> bool:
    return preset.endswith((".yaml", ".yml")) or "/" in preset or "\\" in preset


def read_preset_file(path: str | Path) -> dict[str, Any]:
    """A preset file's contents, checked: its `model` is a valid NoiseModel (under 'model')."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: no such gt-noise preset file")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ValueError(f"{path}: not valid YAML ({exc})") from None
    if not isinstance(data, dict) or "model" not in data:
        raise ValueError(f"{path}: a gt-noise preset is a mapping with a 'model' "
                         "(as `harness detect fit` writes)")
    unknown = sorted(set(map(str, data)) - FILE_KEYS)
    if unknown:
        raise ValueError(f"{path}: unknown key {unknown[0]!r}; known: "
                         f"{', '.join(sorted(FILE_KEYS))}")
    try:
        data["model"] = NoiseModel.from_dict(data["model"])
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
    return data


def load_preset(preset: str) -> tuple[str, NoiseModel, dict[str, Any]]:
    """(caption name, model, file contents or {}) of a preset name or file."""
    if preset in PARAMETER_PRESETS:
        return preset, model_from_parameters(PARAMETER_PRESETS[preset]), {}
    shipped = shipped_presets()
    if preset in shipped:
        data = read_preset_file(shipped[preset])
        return preset, data["model"], data
    if is_file_spec(preset):
        data = read_preset_file(preset)
        return Path(preset).name, data["model"], data
    raise ValueError(f"unknown gt-noise preset {preset!r}; known: {', '.join(preset_names())}, "
                     "or a preset file (name.yaml) that `harness detect fit` wrote")


def write_preset(path: str | Path, name: str, model: NoiseModel, provenance: dict[str, Any],
                 uncertainty: dict[str, Any], fit: dict[str, Any] | None = None,
                 header: str = "") -> None:
    """Write a preset file (atomically), readable back by `load_preset`."""
    from roadtrack.datasets.atomic import write_text_atomic

    body = {"name": name, "provenance": provenance, "model": model.to_dict(),
            "uncertainty": uncertainty, **({"fit": fit} if fit else {})}
    text = yaml.safe_dump(body, sort_keys=False, default_flow_style=None, width=100)
    comment = "".join(f"# {line}\n" if line else "#\n" for line in header.splitlines())
    write_text_atomic(path, comment + text)
    read_preset_file(path)  # what was written reads back
