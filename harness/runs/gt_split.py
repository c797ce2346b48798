"""Sequences named on the command line for fitting: `harness tune` and `harness train-motion`.

Both fit on some sequences and check on others, and both need gt: the names come from the
dataset's train split (the one with gt), each named once, each there, each with gt.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

DATA_SPLIT = "train"  # fitting and checking both score against gt: the dataset's train split


def sequence_names(flag: str, names: Sequence[str] | None, required: bool = False) -> list[str]:
    """The names given to `flag`, each once (none: [] unless `required`)."""
    out = list(names or [])
    repeated = sorted({n for n in out if out.count(n) > 1})
    if repeated:
        raise ValueError(f"{flag}: {repeated[0]} is given twice")
    if required and not out:
        raise ValueError(f"{flag}: name at least one sequence")
    return out


def open_dataset(config: Any, dataset: str, data_root: str | Path | None, fps: float | None,
                 named: dict[str, list[str]]) -> tuple[Any, Any, Path, float | None]:
    """(config, dataset, data root, frame rate) for fitting: `config` a Config or what
    `load_config` takes; every list in `named` ({flag: names}) checked to be there; fps the
    given one, else the config's for the dataset."""
    from roadtrack.datasets import registry
    from roadtrack.harness.runs.config import Config, load_config

    cfg = config if isinstance(config, Config) else load_config(config)
    ds = registry.get_dataset(dataset)
    root = registry.resolve_data_root(data_root, cfg.data_root, must_exist=ds.needs_data_root)
    for flag, names in named.items():
        check_sequences(ds, root, flag, names)
    return cfg, ds, root, fps if fps is not None else cfg.fps(ds.name)


def check_sequences(ds: Any, root: Path, flag: str, names: list[str]) -> None:
    """Every name is a train-split sequence of the dataset (synth: or a density name)."""
    from roadtrack.datasets.synth.generate import DENSITY_NAME_FORM

    for name in names:
        if not ds.has_sequence(root, name, DATA_SPLIT):
            there = ", ".join(ds.sequences(root, DATA_SPLIT)) or "none"
            extra = f"; or any density: {DENSITY_NAME_FORM}" if ds.name == "synth" else ""
            raise ValueError(f"{flag}: {name!r} is not a {ds.name} {DATA_SPLIT} sequence under "
                             f"{root}; there: {there}{extra}")


def load_with_gt(ds: Any, root: Path, names: list[str], fps: float | None, why: str
                 ) -> list[Any]:
    """The sequences loaded; one without gt is an error saying `why` gt is needed."""
    seqs = []
    for name in names:
        seq = ds.load(root, name, DATA_SPLIT, fps=fps)
        if seq.gt is None:
            raise ValueError(f"{ds.name} {name}: no gt, and {why}")
        seqs.append(seq)
    return seqs
