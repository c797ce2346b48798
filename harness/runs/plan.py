"""Plan a run: the units a config describes, the resolved config, and the run folder's name.

`results/runs/<id>/` (docs/experiments.md): the id hashes the resolved config and the code,
so the same config on the same code resumes where it stopped, and nothing else mixes in.
Config fragments merged into a config (`--config A --config B`) are resolved into the
variants' parameters like everything else, so they hash too.
Each unit also carries the fingerprint of its sequence's data (`input_fingerprint`), checked
against its record: data changed in place reruns the units that read it.
Several seeds plan one unit per (variant, seed, sequence), the seed in their keys and paths
(`experiments.seed_tag`); one seed plans exactly what it always did.
Every parameter is resolved here, once, by one precedence (docs/experiments.md): detections
(the experiment's, else the dataset's option, else public where the sequence has det files,
else gt-noise), min_score, motion and tracker parameters (`variants`).
"""

from __future__ import annotations

import hashlib
import json
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from roadtrack.datasets.registry import get_dataset
from roadtrack.datasets.sequence import Sequence
from roadtrack.datasets.textio import DataError
from roadtrack.harness.detection.stage import default_detections
from roadtrack.harness.runs.config import Config
from roadtrack.harness.runs.experiments import (
    Experiment,
    Unit,
    check_seeded,
    fitted_note,
    held_out,
    seed_tag,
    slug,
    variants,
)
from roadtrack.harness.runs.units import load_sequence


@lru_cache(maxsize=1)
def code_hash() -> str:
    """The package's own sources: changed code is a new run, never a resumed one."""
    import roadtrack.datasets
    import roadtrack.harness
    import roadtrack.trackers

    digest = hashlib.sha256()
    for package in (roadtrack.datasets, roadtrack.harness, roadtrack.trackers):
        base = Path(package.__file__).parent
        for path in sorted(base.rglob("*.py")):
            digest.update(f"{package.__name__}/{path.relative_to(base)}\0".encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _has_sequence(ds: Any, root: Path, name: str, split: str) -> bool:
    try:
        return ds.has_sequence(root, name, split)
    except DataError:
        return False


def _sequences(exp: Experiment, root: Path) -> tuple[list[str], list[str]]:
    """The experiment's sequences under the root, and notes on the missing ones it skips."""
    ds = get_dataset(exp.dataset, root)  # root: a dataset described under it is found too
    try:
        present = ds.sequences(root, exp.split)
    except DataError:
        if exp.missing == "error":
            raise
        present = []
    if exp.sequences is None:
        if not present and exp.missing == "skip":
            return [], [f"no {exp.dataset} {exp.split} sequence under {root}"]
        return present, []
    absent = [s for s in exp.sequences if s not in present
              and not _has_sequence(ds, root, s, exp.split)]
    if absent and exp.missing == "error":
        raise DataError(root, f"experiment {exp.name}: {', '.join(absent)} not under the data "
                              f"root ({exp.dataset} {exp.split} has: "
                              f"{', '.join(present) or 'none'}); set missing: skip to go "
                              "without")
    notes = [f"{s} not under the data root: not run" for s in absent]
    return [s for s in exp.sequences if s not in absent], notes


def _digest_file(digest: Any, path: Path) -> None:
    digest.update(f"{path.name}\0{path.stat().st_size}\0".encode())
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)


def input_fingerprint(seq: Sequence) -> str:
    """What a unit's numbers depend on in the data: the gt as loaded (so raw TRAF and
    generated synth count too), every det file's bytes, the frames (name, size and mtime:
    hashing every image each plan would cost seconds a sequence; the detection cache hashes
    their bytes) and the meta data."""
    digest = hashlib.sha256()
    info = seq.info
    digest.update(f"{info.length}\0{info.width}\0{info.height}\0{info.fps}\0".encode())
    if seq.classes is not None:  # detections carry the classes, agent types follow them
        digest.update(f"classes {seq.classes.fingerprint()}\0".encode())
    if seq.gt is not None:
        for column in (seq.gt.frame, seq.gt.id, seq.gt.xywh, seq.gt.conf, seq.gt.cls,
                       seq.gt.vis):
            digest.update(np.ascontiguousarray(column).tobytes())
    if seq.ignored is not None and len(seq.ignored):  # class-wise scoring forgives in them
        digest.update(b"ignored\0" + np.ascontiguousarray(seq.ignored.frame).tobytes()
                      + np.ascontiguousarray(seq.ignored.xywh).tobytes())
    if seq.folder is not None:
        for name in seq.det_files():
            _digest_file(digest, seq.folder / "det" / name)
    for image in seq.images:
        stat = image.stat()
        digest.update(f"{image.name}\0{stat.st_size}\0{stat.st_mtime_ns}\0".encode())
    return digest.hexdigest()[:16]


def plan(config: Config, root: Path, cache_dir: Path | None
         ) -> tuple[list[Unit], dict[str, list[str]]]:
    """Every unit of the config, in a fixed order; their files relative to the run folder."""
    load_sequence.cache_clear()  # a run reads the data as it is now, not as a past run saw it
    units, notes = [], {}
    for name, exp in config.experiments.items():
        sequences, notes[name] = _sequences(exp, root)
        fps = config.fps(exp.dataset)
        min_score = exp.min_score if exp.min_score is not None else config.min_score(exp.dataset)
        grid = variants(config, exp)
        cache = None if cache_dir is None else str(cache_dir)
        for seq_name in sequences:
            seq = load_sequence(exp.dataset, str(root), seq_name, exp.split, fps)
            if seq.gt is None and not seq.det_files():
                notes[name].append(f"{seq_name}: no gt and no detections, nothing to track")
                continue
            if seq.gt is None and exp.split == "train":  # e.g. MOT15's det-only copies here
                notes[name].append(f"{seq_name}: no gt in a train split, nothing to score: "
                                   "not run")
                continue
            given = exp.detections or config.options(exp.dataset).detections
            spec = given or default_detections(seq)
            # a default source is known only now, per sequence (public where det files are)
            what = "detections" if given else "default detections"
            check_seeded(config.path or "<command line>",
                         f"experiments.{name} ({seq_name}'s {what})", exp.seeds, spec)
            inputs = input_fingerprint(seq)
            for seed in exp.seeds:
                tag = seed_tag(seed, len(exp.seeds))
                for variant in grid:
                    units.append(Unit(
                        experiment=name, variant=variant.name, dataset=exp.dataset,
                        split=exp.split, sequence=seq_name, root=str(root), fps=fps,
                        detections=spec, seed=seed, min_score=min_score, embedder=exp.embedder,
                        weights=exp.weights, cache_dir=cache,
                        motion=variant.motion, motion_params=variant.motion_params,
                        tracker_params=variant.tracker_params, repeats=exp.repeats,
                        frames=seq.info.length, inputs=inputs, seed_tag=tag,
                        **_paths(name, variant.name, tag, f"{seq.benchmark}-{exp.split}", seq_name),
                    ))
        ran = list(dict.fromkeys(u.sequence for u in units if u.experiment == name))
        notes[name] += fitted_note(exp, ran) + tuned_note(config, exp, ran)
    return units, notes


def tuned_note(config: Config, exp: Experiment, sequences: list[str]) -> list[str]:
    """A fragment merged into the config (`--config main --config best.yaml`) changes the
    model's parameters in every experiment: say so, and whether this one was held out."""
    tuned = config.tuned
    if not tuned or tuned.get("motion") not in exp.motion:
        return []
    train = ", ".join(tuned.get("train_sequences", []))
    return [f"{tuned['motion']}'s parameters come from a harness tune fragment "
            f"({tuned.get('objective', '?')} on {tuned.get('dataset')} {train}); "
            f"this experiment's sequences: {held_out(tuned, sequences, 'they were')}"]


def _paths(experiment: str, variant: str, tag: str, benchmark: str, sequence: str
           ) -> dict[str, str]:
    """A unit's output file and record, relative to the run folder. Several seeds add a
    `seed<N>` folder below the variant's (TrackEval's tracker folder is then the variant's
    seed) and a `__seed<N>` part to the record's name; one seed adds nothing."""
    folder = Path("outputs") / experiment / slug(variant)
    if tag:
        folder = folder / tag
    stem = "__".join([experiment, slug(variant), *([tag] if tag else []), sequence])
    return {"outputs": str(folder / benchmark / "roadtrack" / "data" / f"{sequence}.txt"),
            "record": str(Path("units") / f"{stem}.json")}


def resolved(config: Config, root: Path, units: list[Unit]) -> dict[str, Any]:
    """What config.yaml records: the config as run, every unit's parameters spelled out."""
    experiments = {}
    for name, exp in config.experiments.items():
        own = [u for u in units if u.experiment == name]
        experiments[name] = {
            "dataset": exp.dataset, "label": exp.label, "split": exp.split,
            "sequences": list(dict.fromkeys(u.sequence for u in own)),
            # one seed as the int it always was: a single-seed run keeps its folder's hash
            "seed": exp.seeds[0] if len(exp.seeds) == 1 else list(exp.seeds),
            "repeats": exp.repeats, "embedder": exp.embedder,
            "variants": {v.name: {"motion": v.motion, "grid": v.grid,
                                  "motion_params": v.motion_params,
                                  "tracker_params": v.tracker_params}
                         for v in variants(config, exp)},
            "detections": {u.sequence: u.detections for u in own},
            "min_score": own[0].min_score if own else None,
        }
        description = getattr(get_dataset(exp.dataset, root), "description", None)
        if description is not None:  # a dataset of one's own: what it says is in the hash
            experiments[name]["description"] = description.to_dict()
    # Several files merged (config fragments): every one, in order. Their merged content is
    # in the experiments' variants, so different fragments hash to different run folders.
    merged = {"configs": list(config.paths)} if len(config.paths) > 1 else {}
    return {"config": config.path, **merged, "data_root": str(root),
            "experiments": experiments, "tables": {n: list(e) for n, e in config.tables.items()}}


def run_folder(config: Config, spec: dict[str, Any], out_root: Path) -> Path:
    """The run's folder: `<config name>-<hash of the resolved config and the code>`."""
    digest = hashlib.sha256(json.dumps({"spec": spec, "code": code_hash()}, sort_keys=True,
                                       default=str).encode()).hexdigest()[:10]
    stem = Path(config.path).stem if config.path else "run"
    return out_root / f"{stem}-{digest}"
