"""Any density by name: what `bench --scaling` plans as ordinary units of the synth dataset."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from roadtrack.datasets.registry import get_dataset
from roadtrack.datasets.synth import make_scene
from roadtrack.datasets.synth.generate import density_name, spec_for_name
from roadtrack.datasets.textio import DataError


def test_a_density_name_loads_the_scene_make_scene_makes(tmp_path: Path) -> None:
    name = density_name(60, 40, "top", seed=2)
    assert name == "synth-top-60-f40-seed2"
    synth = get_dataset("synth")
    assert synth.has_sequence(tmp_path, name) and name not in synth.sequences(tmp_path)
    seq = synth.load(tmp_path, name)
    direct = make_scene(60, frames=40, seed=2, view="top")
    assert seq.name == name and seq.info.length == 40
    assert np.array_equal(seq.gt.xywh, direct.gt.xywh) and np.array_equal(seq.gt.id, direct.gt.id)


@pytest.mark.parametrize("name", ["synth-top-0-f40", "synth-side-10-f40", "synth-top-10",
                                  "synth-top-10-f0"])
def test_other_names_are_errors(tmp_path: Path, name: str) -> None:
    assert spec_for_name(name) is None
    assert not get_dataset("synth").has_sequence(tmp_path, name)
    with pytest.raises(DataError, match=r"or any density: synth-<front\|top>-<agents>-f<frames>"):
        get_dataset("synth").load(tmp_path, name)


def test_presets_keep_their_names() -> None:
    spec = spec_for_name("dense-100-seed4")
    assert spec is not None and (spec.name, spec.seed, spec.agents) == ("dense-100", 4, 100)
