"""`harness run` and `harness compare`: a config (or the short form of one) into a run folder.

The short form, `--motion M[,M...] --dataset D ...`, becomes a config of one experiment,
checked exactly as a config file's is, and runs through the same plan, executor and timing as
every other tracking command. `compare` is that short form with the four motion models by
default: the paper's Table IV view, the models' COMBINED rows side by side.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

from roadtrack.harness.cli import options

if TYPE_CHECKING:
    import pandas as pd

    from roadtrack.harness.runs.config import Config
    from roadtrack.harness.runs.execute import Run, RunOptions

ALL_MOTIONS = ("constvel", "socialforce", "rvo", "simcai")
SHOWN = ("MOTA", "MOTA_noFP", "IDF1", "HOTA", "MT", "ML", "FP", "FN", "IDSW", "MOTP", "FPS")
# What the short form sets; with --config alone these belong in the config's experiments.
SHORT_FORM = ("split", "sequences", "preset", "detections", "min_score", "embedder", "weights",
              "seed", "seeds", "fps", "repeats", "motion_param", "tracker_param", "fitted")


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("run", help="run a config's experiments (or the short form: --motion "
                       "and --dataset) into results/runs/<id>/: outputs, metrics.csv, "
                       "timings.csv, tables, plots; resumes what is complete")
    options.add_data(p)
    p.add_argument("--experiments", type=options.csv_list, help="run only these of the "
                   "config's experiments")
    _add_short_form(p)
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("compare", help="the short form of run with several motion models on "
                       "the same detections (default: all four), their COMBINED MOTA / IDF1 / "
                       "HOTA / IDSW / FPS side by side (the paper's Table IV view)")
    options.add_data(p)
    _add_short_form(p, motion_default=",".join(ALL_MOTIONS))
    p.set_defaults(func=cmd_compare)


def _add_short_form(p: argparse.ArgumentParser, motion_default: str = "") -> None:
    options.add_selection(p)
    options.add_tracking(p, motion_default)
    p.add_argument("--fitted", action="append", metavar="FILE", help="a harness tune "
                   "fragment (--out): one more variant per model in it, '<model> fitted', "
                   "beside the defaults; the tables say what it was fitted on and whether "
                   "the sequences scored were held out (repeatable)")
    options.add_detections(p)
    options.add_cache(p)
    options.add_executor(p)
    options.add_json(p, "the scores and FPS of every experiment and variant")


def apply_preset(args: argparse.Namespace) -> None:
    """`--preset NAME` is the synth dataset's way of saying `--sequences NAME`."""
    preset = getattr(args, "preset", None)
    if preset is None:
        return
    if (getattr(args, "dataset", None) or "").lower() != "synth":
        raise ValueError("--preset is for --dataset synth")
    if getattr(args, "sequences", None):
        raise ValueError("give --preset or --sequences, not both")
    args.sequences = [preset]
    args.preset = None


def selected(args: argparse.Namespace, what: str) -> tuple[Any, Path, Config, str, list[str]]:
    """The dataset, data root, config, split and sequences of a command that reads one
    dataset without tracking it (`detect`, `bench --detections`)."""
    from roadtrack.datasets import registry
    from roadtrack.harness.runs.config import load_config

    if not args.dataset:
        raise ValueError(f"{what} needs --dataset")
    apply_preset(args)
    registry.discover(args.data_root)  # datasets described under it (docs/datasets.md)
    config = load_config(args.config)
    ds = registry.get_dataset(args.dataset, args.data_root)
    root = registry.resolve_data_root(args.data_root, config.data_root,
                                      must_exist=ds.needs_data_root)
    split = args.split or "train"
    return ds, root, config, split, list(args.sequences or ds.sequences(root, split))


def motion_params(motions: list[str], given: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """`--motion-param`: `model.key=v` for one model, `key=v` for every model given; a model
    that has no such parameter is an error that names the prefixed form."""
    import inspect

    from roadtrack.trackers.motion import MOTION_MODELS

    out: dict[str, dict[str, Any]] = {m: {} for m in motions}
    for key, value in given.items():
        model, dot, name = key.rpartition(".")
        if dot:
            if model.lower() not in out:
                raise ValueError(f"--motion-param {key}: {model!r} is not among --motion "
                                 f"({', '.join(motions)})")
            out[model.lower()][name] = value
            continue
        for m in motions:
            cls = MOTION_MODELS.get(m)
            if cls is not None and name not in inspect.signature(cls).parameters:
                takes = [o for o in motions if o in MOTION_MODELS
                         and name in inspect.signature(MOTION_MODELS[o]).parameters]
                hint = f"; give it to one model, e.g. {takes[0]}.{name}={value}" if takes else ""
                raise ValueError(f"--motion-param {name}={value}: {m} has no parameter "
                                 f"{name!r}{hint}")
            out[m][name] = value  # unknown models and bad values: the config check says
    return {m: p for m, p in out.items() if p}


def short_form_config(args: argparse.Namespace, config: Config, repeats: int = 1) -> Config:
    """`--motion M[,M] --dataset D ...` as a config of one experiment, checked exactly as a
    config file's experiment is; its errors name the flag."""
    from roadtrack.datasets import registry
    from roadtrack.harness.runs.experiments import parse_experiment
    from roadtrack.harness.runs.schema import ConfigError

    if not args.dataset:
        raise ValueError("--motion needs --dataset (or give --config FILE with experiments)")
    apply_preset(args)
    motions = [m.lower() for m in args.motion]
    dataset = args.dataset.lower()
    # A described dataset: found under --data-root, or its dataset.yaml's error (file, line).
    registry.get_dataset(dataset, getattr(args, "data_root", None))
    section: dict[str, Any] = {
        "dataset": dataset, "split": args.split or "train", "motion": motions,
        "repeats": repeats if args.repeats is None else args.repeats,
        "tracker": dict(args.tracker_param or {}),
        "params": motion_params(motions, args.motion_param or {}),
    }
    for key in ("sequences", "detections", "min_score", "embedder", "weights", "seed",
                "seeds", "fitted"):
        if getattr(args, key, None) is not None:  # no seed given: seed 0, as in a config
            section[key] = getattr(args, key)
    try:
        exp = parse_experiment(Path("<command line>"), dataset, section,
                               {k: v.detections for k, v in config.datasets.items()})
    except ConfigError as exc:  # name the flag, not the key of the config it became
        reason = exc.reason
        for key, name in (("tracker", "tracker-param"), ("params", "motion-param")):
            reason = reason.replace(f"experiments.{dataset}.{key}", f"--{name}")
        raise ValueError(reason.replace(f"experiments.{dataset}.", "--")) from None
    datasets = dict(config.datasets)
    if args.fps:
        datasets[dataset] = dataclasses.replace(config.options(dataset), fps=args.fps)
    return dataclasses.replace(config, experiments={dataset: exp}, tables={}, datasets=datasets,
                               path=f"{dataset}-{'-'.join(exp.motion)}")


def run_config(args: argparse.Namespace, repeats: int = 1) -> Config:
    """The config a tracking command runs: the file's experiments, or the short form."""
    from roadtrack.datasets import registry
    from roadtrack.harness.runs.config import config_names, load_config

    registry.discover(getattr(args, "data_root", None))  # datasets described under it
    config = load_config(args.config)
    if args.motion is not None or args.dataset is not None:
        if args.motion is None:
            raise ValueError("--dataset needs --motion (or give --config FILE alone)")
        options.refuse(args, ("experiments",), "selects a config's experiments; the short "
                       "form (--motion, --dataset) has one")
        return short_form_config(args, config, repeats)
    options.refuse(args, SHORT_FORM, "applies to the short form (--motion M --dataset D); "
                   "with --config FILE set it in the config's experiments "
                   "(docs/experiments.md)")
    if not config.experiments:
        raise ValueError(f"{config_names(args.config)}: no experiments to run (give a config "
                         "with experiments:, or --motion and --dataset)")
    return config


def roots(args: argparse.Namespace, config: Config) -> tuple[Path, Path | None]:
    """The data root (needed unless every experiment is generated) and the cache folder."""
    from roadtrack.datasets import registry
    from roadtrack.harness.detection.cache import resolve_cache_dir

    needs = any(registry.get_dataset(e.dataset).needs_data_root
                for e in config.experiments.values())  # synth alone runs on a fresh clone
    root = registry.resolve_data_root(getattr(args, "data_root", None), config.data_root,
                                      must_exist=needs)
    cache = None if getattr(args, "no_cache", False) else resolve_cache_dir(
        getattr(args, "cache_dir", None), config.cache_dir)
    return root, cache


def run_options(args: argparse.Namespace, only: tuple[str, ...] | None = None,
                fresh: bool | None = None, score: bool = True) -> RunOptions:
    import sys

    from roadtrack.harness.runs.execute import MAX_UNITS, RunOptions

    return RunOptions(args.executor, args.workers, args.scheduler, not args.no_progress,
                      getattr(args, "fresh", False) if fresh is None else fresh, only, score,
                      MAX_UNITS if args.max_units is None else args.max_units,
                      lambda line: print(line, file=sys.stderr))


def execute(args: argparse.Namespace, config: Config, only: tuple[str, ...] | None = None,
            fresh: bool | None = None, score: bool = True) -> Run:
    """Run (or resume) the config's units and write the folder's tables, plots and README."""
    from roadtrack.harness.report.finish import finish
    from roadtrack.harness.runs.execute import execute_run

    root, cache = roots(args, config)
    run = execute_run(config, root, Path(args.out), cache,
                      run_options(args, only, fresh, score))
    run.tables = finish(run, config)
    return run


def shown(metrics: pd.DataFrame) -> pd.DataFrame:
    """Per sequence for one variant, COMBINED rows side by side for several."""
    from roadtrack.harness.scoring.score import COMBINED

    many = metrics["variant"].nunique() > 1
    rows = metrics[metrics["sequence"] == COMBINED] if many else metrics
    frame = rows.set_index(["variant"] if many else ["sequence"])
    return frame[[c for c in SHOWN if c in frame.columns]]


def print_seeds(rows: pd.DataFrame) -> None:
    """Several seeds: each variant's COMBINED rows as mean ± SE, marked against the first."""
    from roadtrack.harness.report import seeds
    from roadtrack.harness.scoring.score import COMBINED

    print(seeds.summary(rows, [c for c in SHOWN if c in rows.columns], COMBINED).to_string())
    print(f"COMBINED over {seeds.seed_count(rows)} seeds ({seeds.seeds_text(rows['seed'])}): "
          f"{seeds.SE_TEXT}; {seeds.mark_text(str(rows['variant'].iloc[0]))}")


def print_run(run: Run) -> None:
    from roadtrack.harness.report.seeds import detections_text, seed_count
    from roadtrack.harness.report.tables import _formatted

    for name, rows in run.metrics.groupby("experiment", sort=False):
        print(f"\n{name}: {rows['label'].iloc[0]}, {rows['dataset'].iloc[0]} "
              f"{rows['split'].iloc[0]}, detections: {detections_text(rows)[0]}")
        if seed_count(rows) > 1:
            print_seeds(rows)
            continue
        counts = {"MT", "ML", "FP", "FN", "IDSW", "FPS"}
        print(shown(rows).to_string(float_format="{:.1f}".format, formatters={
            c: "{:.0f}".format for c in counts}))
    for name, notes in run.notes.items():
        for note in notes:
            print(f"{name}: {note}")
    print(f"\nrun folder: {run.folder} ({run.ran} of {len(run.units)} units run now)")
    for table in run.tables:
        print(f"table {table.number}: {run.folder / 'tables' / f'table{table.number}.md'}")
    for table in run.class_tables:
        print(f"\n{table.title} ({table.experiment}): "
              f"{run.folder / 'tables' / f'classes-{table.experiment}.md'}")
        print(_formatted(table.frame).drop(columns=["source"]).to_string(index=False))


def run_json(run: Run) -> dict[str, Any]:
    """One shape for any number of experiments and variants: per experiment, per variant, the
    `harness score` JSON (`sequences`, `combined`, and where the dataset has classes
    `classes` and `class_averages`) plus `fps` and `detections`; with several seeds, that per
    seed under the variant's `seeds` (keys: the seeds as text)."""
    from roadtrack.harness.scoring.classwise import CLASS_AVERAGED, DET_AVERAGED
    from roadtrack.harness.scoring.report import metric_dict
    from roadtrack.harness.scoring.score import COMBINED

    experiments: dict[str, Any] = {}
    entries: dict[tuple[str, str, int], dict[str, Any]] = {}  # (experiment, variant, seed)
    for unit in run.units:
        exp = experiments.setdefault(unit.experiment, {
            "dataset": unit.dataset, "split": unit.split, "variants": {}})
        record = run.records[unit.key]
        variant = exp["variants"].setdefault(unit.variant, {"motion": unit.motion})
        if unit.seed_tag:  # several seeds: one entry a seed, under "seeds"
            variant = variant.setdefault("seeds", {}).setdefault(str(unit.seed), {})
        if not variant.get("detections"):
            variant.update({"sequences": {}, "combined": {}, "fps": {},
                            "detections": {"caption": record["detections_caption"],
                                           "source": record["detection_params"]}})
        variant["fps"][unit.sequence] = record["fps"]
        entries[(unit.experiment, unit.variant, unit.seed)] = variant
    for row in run.metrics.to_dict("records"):
        variant = entries[(row["experiment"], row["variant"], int(row["seed"]))]
        if row["sequence"] == COMBINED:
            variant["combined"] = metric_dict(row)
            variant["fps"]["combined"] = float(row["FPS"])
        else:
            variant["sequences"][row["sequence"]] = metric_dict(row)
    for row in run.class_metrics.to_dict("records"):  # as `harness score` writes classes
        variant = entries[(row["experiment"], row["variant"], int(row["seed"]))]
        name = str(row["class"])
        if name in (CLASS_AVERAGED, DET_AVERAGED):
            variant.setdefault("class_averages", {})[name] = metric_dict(row)
            continue
        own = variant.setdefault("classes", {}).setdefault(name, {"sequences": {},
                                                                  "combined": {}})
        if row["sequence"] == COMBINED:
            own["combined"] = metric_dict(row)
        else:
            own["sequences"][row["sequence"]] = metric_dict(row)
    return {"run": str(run.folder), "experiments": experiments}


def write_json(path: str, payload: dict[str, Any]) -> None:
    from roadtrack.datasets.atomic import write_text_atomic

    write_text_atomic(path, json.dumps(payload, indent=2) + "\n")


def cmd_run(args: argparse.Namespace) -> int:
    config = run_config(args)
    only = tuple(args.experiments) if getattr(args, "experiments", None) else None
    run = execute(args, config, only)
    print_run(run)
    if args.json:
        write_json(args.json, run_json(run))
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    if not args.dataset:
        raise ValueError("compare needs --dataset (and optionally --motion; default all four)")
    args.motion = args.motion or list(ALL_MOTIONS)
    return cmd_run(args)
