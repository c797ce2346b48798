"""A config turned into a run folder: plan the units, run what is not done, collect.

`results/runs/<id>/` (docs/experiments.md): the id hashes the resolved config and the code,
so the same config on the same code resumes where it stopped, and nothing else mixes in.
Numbers come only from the files a run leaves (outputs are read back to be scored), so an
interrupted, resumed or distributed run scores exactly as one that ran straight through.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from datetime import datetime, timezone
from functools import lru_cache
from pathlib import Path
from typing import Any

import pandas as pd
import yaml

from roadtrack.datasets.atomic import write_text_atomic
from roadtrack.datasets.motfiles import read_results
from roadtrack.datasets.registry import get_dataset
from roadtrack.datasets.textio import DataError

from .config import Config
from .executors import execute
from .experiment import GT_NOISE
from .fingerprint import fingerprint
from .plan import Experiment, Unit, slug, variants
from .scoring import COLUMNS, SequenceInput, score
from .submission import zip_submission
from .units import detect_unit, file_sha256, groups_of, is_complete, load_sequence, run_group

COMBINED = "COMBINED"
KEY_COLUMNS = ("experiment", "label", "dataset", "split", "variant", "motion", "params",
               "detections", "sequence")
METRIC_COLUMNS = (*KEY_COLUMNS, *COLUMNS, "FPS", "agents_per_frame", "FPS_floor")
TIMING_COLUMNS = ("experiment", "dataset", "split", "variant", "motion", "sequence", "frames",
                  "detections", "agents_per_frame", "fps", "tracker_s", "predict_ms", "cost_ms",
                  "assignment_ms", "update_ms", "latency_median_ms", "latency_p95_ms", "repeats",
                  "fps_floor")


@dataclass
class RunOptions:
    executor: str = "process"
    workers: int | None = None
    scheduler: str | None = None
    progress: bool = True
    fresh: bool = False  # redo every unit, even those complete
    only: tuple[str, ...] | None = None  # a subset of the experiments


@dataclass
class Run:
    folder: Path
    units: list[Unit]
    metrics: pd.DataFrame
    timings: pd.DataFrame
    notes: dict[str, list[str]] = field(default_factory=dict)  # per experiment
    ran: int = 0  # units run now (the others were complete already)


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


def _sequences(exp: Experiment, root: Path) -> tuple[list[str], list[str]]:
    """The experiment's sequences under the root, and notes on the missing ones it skips."""
    ds = get_dataset(exp.dataset)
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
    absent = [s for s in exp.sequences if s not in present]
    if absent and exp.missing == "error":
        raise DataError(root, f"experiment {exp.name}: {', '.join(absent)} not under the data "
                              f"root ({exp.dataset} {exp.split} has: "
                              f"{', '.join(present) or 'none'}); set missing: skip to go "
                              "without")
    notes = [f"{s} not under the data root: not run" for s in absent]
    return [s for s in exp.sequences if s in present], notes


def plan(config: Config, root: Path, cache_dir: Path | None
         ) -> tuple[list[Unit], dict[str, list[str]]]:
    """Every unit of the config, in a fixed order; their files relative to the run folder."""
    units, notes = [], {}
    for name, exp in config.experiments.items():
        sequences, notes[name] = _sequences(exp, root)
        fps = config.fps(exp.dataset)
        min_score = exp.min_score if exp.min_score is not None else config.min_score(exp.dataset)
        grid = variants(config, exp)
        for seq_name in sequences:
            seq = load_sequence(exp.dataset, str(root), seq_name, exp.split, fps)
            if seq.gt is None and not seq.det_files():
                notes[name].append(f"{seq_name}: no gt and no detections, nothing to track")
                continue
            if seq.gt is None and exp.split == "train":  # e.g. MOT15's det-only copies here
                notes[name].append(f"{seq_name}: no gt in a train split, nothing to score: "
                                   "not run")
                continue
            spec = (exp.detections or config.options(exp.dataset).detections
                    or ("public" if seq.det_files() else GT_NOISE))
            for variant in grid:
                out = (Path("outputs") / name / slug(variant.name)
                       / f"{seq.benchmark}-{exp.split}" / "roadtrack" / "data" / f"{seq_name}.txt")
                units.append(Unit(
                    experiment=name, variant=variant.name, dataset=exp.dataset, split=exp.split,
                    sequence=seq_name, root=str(root), fps=fps, detections=spec, seed=exp.seed,
                    min_score=min_score, embedder=exp.embedder, weights=exp.weights,
                    cache_dir=None if cache_dir is None else str(cache_dir),
                    motion=variant.motion, motion_params=variant.motion_params,
                    tracker_params=variant.tracker_params, repeats=exp.repeats,
                    frames=seq.info.length, outputs=str(out),
                    record=str(Path("units") / f"{name}__{slug(variant.name)}__{seq_name}.json"),
                ))
    return units, notes


def resolved(config: Config, root: Path, units: list[Unit]) -> dict[str, Any]:
    """What config.yaml records: the config as run, every unit's parameters spelled out."""
    experiments = {}
    for name, exp in config.experiments.items():
        own = [u for u in units if u.experiment == name]
        experiments[name] = {
            "dataset": exp.dataset, "label": exp.label, "split": exp.split,
            "sequences": list(dict.fromkeys(u.sequence for u in own)),
            "seed": exp.seed, "repeats": exp.repeats, "embedder": exp.embedder,
            "variants": {v.name: {"motion": v.motion, "grid": v.grid,
                                  "motion_params": v.motion_params,
                                  "tracker_params": v.tracker_params}
                         for v in variants(config, exp)},
            "detections": {u.sequence: u.detections for u in own},
            "min_score": own[0].min_score if own else None,
        }
    return {"config": config.path, "data_root": str(root), "experiments": experiments,
            "tables": {n: list(e) for n, e in config.tables.items()}}


def run_folder(config: Config, spec: dict[str, Any], out_root: Path) -> Path:
    """The run's folder: `<config name>-<hash of the resolved config and the code>`."""
    digest = hashlib.sha256(json.dumps({"spec": spec, "code": code_hash()}, sort_keys=True,
                                       default=str).encode()).hexdigest()[:10]
    stem = Path(config.path).stem if config.path else "run"
    return out_root / f"{stem}-{digest}"


def _rooted(unit: Unit, folder: Path) -> Unit:
    return replace(unit, outputs=str(folder / unit.outputs), record=str(folder / unit.record))


def _progress(total: int, frames: int, desc: str, enabled: bool) -> Any:
    from tqdm import tqdm

    # disable=None: tqdm draws only on a terminal, so CI logs get no carriage-return spam
    bar = tqdm(total=total, desc=desc, unit="unit",
               disable=None if enabled and total else True, dynamic_ncols=True)
    bar.frames_total = frames
    bar.frames_done = 0
    return bar


def _drive(fn: Callable, items: list[Any], options: RunOptions, desc: str) -> list[Any]:
    """Run `fn` on every item (a unit, or a group of units) with a bar of units and frames."""
    def units_of(item: Any) -> tuple[Unit, ...]:
        return item if isinstance(item, tuple) else (item,)

    bar = _progress(sum(len(units_of(i)) for i in items),
                    sum(u.frames for i in items for u in units_of(i)), desc, options.progress)
    results = []
    try:
        for item, result in execute(fn, items, options.executor, options.workers,
                                    options.scheduler):
            results.append(result)
            bar.frames_done += sum(u.frames for u in units_of(item))
            bar.set_postfix_str(f"frames {bar.frames_done}/{bar.frames_total}", refresh=False)
            bar.update(len(units_of(item)))
    finally:
        bar.close()
    return results


def execute_run(config: Config, root: Path, out_root: Path, cache_dir: Path | None,
                options: RunOptions) -> Run:
    """Plan, run the incomplete units (detections first, once per input), collect."""
    units, notes = plan(config, root, cache_dir)  # all of them: the folder is the config's
    spec = resolved(config, root, units)
    folder = run_folder(config, spec, out_root)
    if options.only is not None:
        unknown = [n for n in options.only if n not in config.experiments]
        if unknown:
            raise ValueError(f"no experiment {unknown[0]!r}; defined: "
                             f"{', '.join(config.experiments)}")
        units = [u for u in units if u.experiment in options.only]
        notes = {n: notes[n] for n in options.only}
    units = [_rooted(u, folder) for u in units]
    folder.mkdir(parents=True, exist_ok=True)
    write_text_atomic(folder / "config.yaml", yaml.safe_dump(spec, sort_keys=False))
    stamp = {**fingerprint(), "code_hash": code_hash(),
             "created": datetime.now(timezone.utc).isoformat(timespec="seconds")}
    write_text_atomic(folder / "fingerprint.json", json.dumps(stamp, indent=2) + "\n")
    todo = [u for u in units if options.fresh or not is_complete(u)]
    if cache_dir is not None:
        inputs = {(u.dataset, u.sequence, u.split, u.detections, u.seed, u.embedder): u
                  for u in todo}
        _drive(detect_unit, list(inputs.values()), options, "detecting")
    _drive(run_group, groups_of(todo), options, "tracking")
    metrics, timings = collect(config, units)
    run = Run(folder, units, metrics, timings, notes, len(todo))
    if len(metrics):
        write_text_atomic(folder / "metrics.csv", metrics.to_csv(index=False))  # exact floats
    write_text_atomic(folder / "timings.csv", timings.to_csv(index=False))
    for name in {u.experiment for u in units if u.split == "test"}:
        notes[name].extend(_submissions(folder, [u for u in units if u.experiment == name]))
    return run


def _submissions(folder: Path, units: list[Unit]) -> list[str]:
    out = []
    for variant in dict.fromkeys(u.variant for u in units if u.split == "test"):
        own = [u for u in units if u.variant == variant and u.split == "test"]
        data = Path(own[0].outputs).parent
        archive = zip_submission(data, [u.sequence for u in own],
                                 f"roadtrack-{slug(variant)}", data.parts[-3])
        out.append(f"{variant}: submission for the benchmark server written to "
                   f"{archive.relative_to(folder)} ({', '.join(u.sequence for u in own)})")
    return out


def _record(unit: Unit) -> dict[str, Any]:
    record = json.loads(Path(unit.record).read_text(encoding="utf-8"))
    if record.get("outputs_sha256") != file_sha256(unit.outputs):
        raise DataError(unit.outputs, f"{unit.key}: outputs differ from its record; rerun with "
                                      "--fresh")
    return record


def _timing_row(unit: Unit, record: dict[str, Any]) -> dict[str, Any]:
    return {
        "experiment": unit.experiment, "dataset": unit.dataset, "split": unit.split,
        "variant": unit.variant, "motion": unit.motion, "sequence": unit.sequence,
        "frames": record["frames"], "detections": record["detections"],
        "agents_per_frame": record["detections"] / max(record["frames"], 1),
        "fps": record["fps"], "tracker_s": record["tracker_s"],
        **{f"{s}_ms": v for s, v in record["stages_ms"].items()},
        "latency_median_ms": record["latency_ms"]["median"],
        "latency_p95_ms": record["latency_ms"]["p95"], "repeats": record["repeats"],
        "fps_floor": record["fps_floor"],
    }


def _rate(frames: int, seconds: list[float]) -> float:
    total = sum(seconds)
    return frames / total if total else float("inf")


def collect(config: Config, units: list[Unit]) -> tuple[pd.DataFrame, pd.DataFrame]:
    """metrics.csv and timings.csv rows, scored from the output files on disk."""
    records = {u.key: _record(u) for u in units}
    timings = pd.DataFrame([_timing_row(u, records[u.key]) for u in units],
                           columns=list(TIMING_COLUMNS))
    rows = []
    groups: dict[tuple[str, str], list[Unit]] = {}
    for unit in units:
        groups.setdefault((unit.experiment, unit.variant), []).append(unit)
    for (name, variant), own in groups.items():
        scored = [u for u in own if u.split == "train"]
        seqs = {u.sequence: load_sequence(u.dataset, u.root, u.sequence, u.split, u.fps)
                for u in scored}
        inputs = [SequenceInput(u.sequence, seqs[u.sequence].gt,
                                read_results(u.outputs, length=u.frames), u.frames)
                  for u in scored if seqs[u.sequence].gt is not None]
        if not inputs:
            continue
        scores = score(inputs, seqs[inputs[0].name].rules)
        exp = config.experiments[name]
        grid = next(v.grid for v in variants(config, exp) if v.name == variant)
        base = {"experiment": name, "label": exp.label, "dataset": exp.dataset,
                "split": exp.split, "variant": variant, "motion": own[0].motion,
                "params": json.dumps(grid, sort_keys=True),
                "detections": records[own[0].key]["detections_caption"]}
        for u in scored:
            if u.sequence in scores.sequences:
                r = records[u.key]
                rows.append({**base, "sequence": u.sequence, **scores.sequences[u.sequence],
                             "FPS": r["fps"], "agents_per_frame": r["detections"] / r["frames"],
                             "FPS_floor": r["fps_floor"]})
        frames = sum(records[u.key]["frames"] for u in scored)
        rows.append({**base, "sequence": COMBINED, **scores.combined,
                     "FPS": _rate(frames, [records[u.key]["tracker_s"] for u in scored]),
                     "agents_per_frame": sum(records[u.key]["detections"] for u in scored)
                     / max(frames, 1),
                     "FPS_floor": _rate(frames,
                                        [records[u.key]["tracker_floor_s"] for u in scored])})
    return pd.DataFrame(rows, columns=list(METRIC_COLUMNS)), timings
