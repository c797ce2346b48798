"""The registered dataset `synth`: the presets, generated in memory, no data root needed.

A fresh clone has no (licensed) data, yet the main job must run: `synth` is always available.
`load` generates the preset (cached per process), unless `<root>/SYNTH/<split>/<name>/` holds an
export, which is then read like any MOTChallenge sequence (so rendered frames are found).
Names may carry a seed: `dense-100-seed3`. Besides the presets, any density has a name,
`synth-<front|top>-<agents>-f<frames>` (what `harness bench --scaling` runs), e.g.
`synth-top-300-f100`.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from .. import mot
from ..registry import Dataset
from ..sequence import Sequence, check_split
from ..textio import DataError
from .generate import BENCHMARK, DENSITY_NAME_FORM, cached_spec, spec_for_name
from .presets import PRESET_NAMES


class Synth(Dataset):
    name = "synth"
    benchmark = BENCHMARK
    needs_data_root = False  # generated: a fresh clone without any data root runs it

    def describe(self) -> str:
        return (f"{BENCHMARK}: generated dense heterogeneous traffic with exact gt, presets "
                f"{', '.join(PRESET_NAMES)} (in memory; <root>/{BENCHMARK}/<split>/<SEQ>/ "
                "once exported)")

    def _exported(self, root: str | Path, split: str) -> list[str]:
        folder = mot.split_dir(root, BENCHMARK, split)
        if not folder.is_dir():
            return []
        return mot.list_sequences(root, BENCHMARK, split)

    def sequences(self, root: str | Path, split: str = "train") -> list[str]:
        """The presets (train split), then any other sequence exported under the root."""
        names = list(PRESET_NAMES) if check_split(split) == "train" else []
        return names + [n for n in self._exported(root, split) if n not in names]

    def has_sequence(self, root: str | Path, name: str, split: str = "train") -> bool:
        """Listed ones, and any density name (generated on demand)."""
        return name in self.sequences(root, split) or (
            split == "train" and spec_for_name(name) is not None)

    def load(self, root: str | Path, name: str, split: str = "train",
             fps: float | None = None) -> Sequence:
        check_split(split)
        folder = mot.split_dir(root, BENCHMARK, split) / name
        if folder.is_dir():
            return mot.load_sequence(folder, BENCHMARK, split, fps=fps)
        spec = spec_for_name(name) if split == "train" else None
        if spec is None:
            known = ", ".join(self.sequences(root, split)) or "none"
            raise DataError(folder, f"no such synth sequence; {split} has: {known}"
                            + (f"; or any density: {DENSITY_NAME_FORM}" if split == "train"
                               else ""))
        if fps is not None:
            spec = replace(spec, fps=float(fps))
        return cached_spec(spec).sequence(root, split)

    def available(self, root: str | Path) -> bool:
        """Always: the presets are generated, nothing has to be on disk."""
        return True

    def _has_split(self, root: str | Path, split: str) -> bool:
        return split == "train" or mot.split_dir(root, BENCHMARK, split).is_dir()
