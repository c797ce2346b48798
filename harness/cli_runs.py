"""`harness run`, `table`, `regress` and `render`: the commands built on run folders."""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path
from typing import Any

import pandas as pd

from roadtrack.datasets.atomic import write_text_atomic

from .config import Config, load_config
from .executors import EXECUTORS
from .plan import parse_experiment
from .runs import COMBINED, Run, RunOptions, execute_run
from .schema import ConfigError

DEFAULT_RUNS = Path("results/runs")
DEMO_CONFIG = Path(__file__).with_name("demo.yaml")  # installed with the package
DEFAULT_TABLES = Path("results/tables")
SHOWN = ("MOTA", "MOTA_noFP", "IDF1", "HOTA", "MT", "ML", "FP", "FN", "IDSW", "MOTP", "FPS")


def add_executor_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--executor", choices=EXECUTORS, default="process",
                   help="serial, process (default: parallel over units) or dask")
    p.add_argument("--workers", type=int, help="processes (default: the cores this process may "
                   "use)")
    p.add_argument("--scheduler", help="Dask scheduler address, tcp://host:port (default with "
                   "--executor dask: a LocalCluster on this machine)")
    p.add_argument("--fresh", action="store_true", help="rerun units already complete")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--out", default=str(DEFAULT_RUNS), help="where run folders go "
                   "(<out>/<config>-<hash>/)")


def run_options(args: argparse.Namespace, only: tuple[str, ...] | None = None) -> RunOptions:
    return RunOptions(args.executor, args.workers, args.scheduler, not args.no_progress,
                      args.fresh, only)


def _roots(args: argparse.Namespace, config: Config) -> tuple[Path, Path | None]:
    from roadtrack.datasets import registry

    from .detection.cache import resolve_cache_dir

    needs = any(registry.get_dataset(e.dataset).needs_data_root
                for e in config.experiments.values())  # synth alone runs on a fresh clone
    root = registry.resolve_data_root(getattr(args, "data_root", None), config.data_root,
                                      must_exist=needs)
    cache = None if getattr(args, "no_cache", False) else resolve_cache_dir(
        getattr(args, "cache_dir", None), config.cache_dir)
    return root, cache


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


def short_form_config(args: argparse.Namespace, config: Config) -> Config:
    """`harness run --motion M[,M] --dataset D ...` as a config of one experiment, checked
    exactly as a config file's experiment is."""
    apply_preset(args)
    motions = [m.strip() for m in args.motion.split(",") if m.strip()]
    dataset = args.dataset.lower()
    section = {
        "dataset": dataset, "split": args.split, "motion": motions, "seed": args.seed,
        "repeats": args.repeats, "tracker": dict(args.tracker_param),
        "params": {m.lower(): dict(args.motion_param) for m in motions} if args.motion_param
        else {},
    }
    for key, value in (("sequences", args.sequences), ("detections", args.detections),
                       ("min_score", args.min_score), ("embedder", args.embedder),
                       ("weights", args.weights)):
        if value is not None:
            section[key] = value
    try:
        exp = parse_experiment(Path("<command line>"), dataset, section)
    except ConfigError as exc:  # name the flag, not the key of the config it became
        reason = exc.reason
        for key, flag in (("tracker", "tracker-param"), ("params", "motion-param")):
            reason = reason.replace(f"experiments.{dataset}.{key}", f"--{flag}")
        raise ValueError(reason.replace(f"experiments.{dataset}.", "--")) from None
    datasets = dict(config.datasets)
    if args.fps:
        datasets[dataset] = dataclasses.replace(config.options(dataset), fps=args.fps)
    return dataclasses.replace(config, experiments={dataset: exp}, tables={}, datasets=datasets,
                               path=f"{dataset}-{'-'.join(exp.motion)}")


def shown(metrics: pd.DataFrame) -> pd.DataFrame:
    """Per sequence for one variant, COMBINED rows side by side for several."""
    many = metrics["variant"].nunique() > 1
    rows = metrics[metrics["sequence"] == COMBINED] if many else metrics
    frame = rows.set_index(["variant"] if many else ["sequence"])
    return frame[[c for c in SHOWN if c in frame.columns]]


def print_run(run: Run) -> None:
    for name, rows in run.metrics.groupby("experiment", sort=False):
        print(f"\n{name}: {rows['label'].iloc[0]}, {rows['dataset'].iloc[0]} "
              f"{rows['split'].iloc[0]}, detections: {rows['detections'].iloc[0]}")
        counts = {"MT", "ML", "FP", "FN", "IDSW", "FPS"}
        print(shown(rows).to_string(float_format="{:.1f}".format, formatters={
            c: "{:.0f}".format for c in counts}))
    for name, notes in run.notes.items():
        for note in notes:
            print(f"{name}: {note}")
    print(f"\nrun folder: {run.folder} ({run.ran} of {len(run.units)} units run now)")


def _short_json(run: Run, path: str) -> None:
    """The issue-3 interface: the score JSON of `harness score` plus "fps" (one variant)."""
    payload: dict[str, Any] = {}
    for variant, rows in run.metrics.groupby("variant", sort=False):
        seqs = {r["sequence"]: _metric_dict(r) for _, r in rows.iterrows()}
        combined = seqs.pop(COMBINED)
        payload[variant] = {
            "sequences": seqs, "combined": combined,
            "fps": {**{k: v["FPS"] for k, v in seqs.items()}, "combined": combined["FPS"]},
            "detections": {"caption": rows["detections"].iloc[0],
                           "source": _first_record(run, variant)["detection_params"]},
            "run": str(run.folder),
        }
    data = next(iter(payload.values())) if len(payload) == 1 else payload
    write_text_atomic(path, json.dumps(data, indent=2) + "\n")


def _first_record(run: Run, variant: str) -> dict[str, Any]:
    unit = next(u for u in run.units if u.variant == variant)
    return json.loads(Path(unit.record).read_text(encoding="utf-8"))


def _metric_dict(row: pd.Series) -> dict[str, Any]:
    from .scoring import COLUMNS

    out = {}
    for c in (*COLUMNS, "FPS"):
        v = row[c]
        out[c] = int(v) if c in {"MT", "PT", "ML", "FP", "FN", "IDSW", "Frag", "GT_Dets",
                                 "GT_IDs"} else float(v)
    return out


def cmd_run(args: argparse.Namespace) -> int:
    from .runreport import finish

    config = load_config(args.config)
    short = args.motion is not None or args.dataset is not None
    if short:
        if args.motion is None:
            raise ValueError("--dataset needs --motion (or give --config FILE alone)")
        config = short_form_config(args, config)
    elif not config.experiments:
        raise ValueError(f"{args.config or 'no --config'}: no experiments to run (give a config "
                         "with experiments:, or --motion and --dataset)")
    root, cache = _roots(args, config)
    only = tuple(args.experiments) if args.experiments else None
    run = execute_run(config, root, Path(args.out), cache, run_options(args, only))
    tables = finish(run, config)
    print_run(run)
    for table in tables:
        print(f"table {table.number}: {run.folder / 'tables' / f'table{table.number}.md'}")
    if args.json:
        _short_json(run, args.json)
    return 0


def add_run_commands(sub: argparse._SubParsersAction) -> None:
    """`table`, `regress` and `render` (`run` lives with the tracking options in cli.py)."""
    p = sub.add_parser("table", help="run what the paper's Table N needs (resuming) and write "
                       "results/tables/tableN.{md,csv,tex}; prints the Markdown")
    p.add_argument("number", type=int, choices=[1, 2, 3, 4])
    p.add_argument("--config", default="configs/paper.yaml", help="default configs/paper.yaml")
    p.add_argument("--data-root", help="default: $ROADTRACK_DATA, else the config's data_root")
    p.add_argument("--cache-dir", help="stage cache (default: $ROADTRACK_CACHE, else the "
                   "config's)")
    p.add_argument("--tables-dir", default=str(DEFAULT_TABLES), help="default results/tables")
    add_executor_options(p)

    p = sub.add_parser("regress", help="run a config and compare it with a committed baseline: "
                       "accuracy to 1e-6, FPS ratios to constvel >= 0.8 x baseline; exit 1 if not")
    p.add_argument("--baseline", required=True, help="e.g. results/baselines/ci.json")
    p.add_argument("--config", help="default: the config the baseline names")
    p.add_argument("--data-root")
    p.add_argument("--cache-dir")
    p.add_argument("--update", action="store_true", help="write the baseline from this run "
                   "instead of comparing (the only way a baseline changes)")
    add_executor_options(p)
    p.set_defaults(executor="serial")  # timings compared: one unit at a time

    p = sub.add_parser("render", help="draw a run's tracks with their ids on the sequence's "
                       "frames (PNG frames, or an MP4)")
    p.add_argument("run", help="the run folder (results/runs/<id>)")
    p.add_argument("--sequence", required=True)
    p.add_argument("--experiment", help="default: the only one that has the sequence")
    p.add_argument("--variant", help="default: simcai, else the first")
    p.add_argument("--mp4", action="store_true", help="one MP4 instead of PNG frames")
    p.add_argument("--gt", action="store_true", help="also draw ground truth (thin white)")
    p.add_argument("--out", help="default: <run>/render/<experiment>/<variant>/<SEQ>[.mp4]")
    p.add_argument("--data-root", help="default: the data root the run used")


def cmd_table(args: argparse.Namespace) -> int:
    from .runreport import finish, run_tables
    from .tables import write_table

    config = load_config(args.config)
    if args.number not in config.tables:
        raise ValueError(f"{args.config}: no table {args.number} under tables:")
    root, cache = _roots(args, config)
    only = config.tables[args.number]
    run = execute_run(config, root, Path(args.out), cache, run_options(args, only))
    finish(run, config)
    (table,) = run_tables(run, config, [args.number])
    write_table(table, Path(args.tables_dir))
    print(table.markdown())
    return 0


def cmd_regress(args: argparse.Namespace) -> int:
    from .regress import compare, make_baseline, read_baseline, write_baseline
    from .runreport import finish

    baseline = None if args.update else read_baseline(args.baseline)
    path = args.config or (baseline or {}).get("config")
    if path is None:
        raise ValueError("--update needs --config FILE")
    config = load_config(path)
    root, cache = _roots(args, config)
    run = execute_run(config, root, Path(args.out), cache, run_options(args))
    finish(run, config)
    print(f"run folder: {run.folder} ({run.ran} of {len(run.units)} units run now)")
    if args.update:
        stamp = json.loads((run.folder / "fingerprint.json").read_text(encoding="utf-8"))
        write_baseline(args.baseline, make_baseline(run.metrics, str(path), stamp))
        print(f"baseline written: {args.baseline}")
        return 0
    report = compare(baseline, run.metrics)
    print(report.text())
    return 0 if report.ok else 1


def cmd_render(args: argparse.Namespace) -> int:
    import yaml

    from roadtrack.datasets.motfiles import read_results
    from roadtrack.datasets.textio import DataError

    from .plan import slug
    from .render import render_tracks
    from .units import load_sequence

    folder = Path(args.run)
    spec_path = folder / "config.yaml"
    if not spec_path.is_file():
        raise DataError(folder, "not a run folder (no config.yaml)")
    spec = yaml.safe_load(spec_path.read_text(encoding="utf-8"))
    records = [json.loads(p.read_text(encoding="utf-8"))
               for p in sorted((folder / "units").glob("*.json"))]
    mine = [r for r in records if r["sequence"] == args.sequence
            and (args.experiment is None or r["experiment"] == args.experiment)]
    if not mine:
        raise DataError(folder, f"no unit of sequence {args.sequence!r}"
                        + (f" in experiment {args.experiment!r}" if args.experiment else ""))
    experiments = sorted({r["experiment"] for r in mine})
    if len(experiments) > 1:
        raise ValueError(f"{args.sequence} is in experiments {', '.join(experiments)}: "
                         "choose one with --experiment")
    variants = [r["variant"] for r in mine]
    variant = args.variant or ("simcai" if "simcai" in variants else variants[0])
    if variant not in variants:
        raise ValueError(f"no variant {variant!r}; this run has {', '.join(variants)}")
    record = next(r for r in mine if r["variant"] == variant)
    root = args.data_root or spec["data_root"]
    seq = load_sequence(record["dataset"], str(root), args.sequence, record["split"], None)
    if not seq.images:
        raise DataError(seq.path, f"{args.sequence} has no frames (img1/) to draw on")
    outputs = read_results(folder / record["outputs"], length=seq.info.length)
    base = folder / "render" / experiments[0] / slug(variant) / args.sequence
    out = Path(args.out) if args.out else (base.with_suffix(".mp4") if args.mp4 else base)
    by_frame = {int(p.stem): p for p in seq.images if p.stem.isdigit()}
    images = [by_frame.get(f) for f in range(1, seq.info.length + 1)]
    written = render_tracks(images, outputs, out, mp4=args.mp4, fps=seq.info.fps or 10.0,
                            gt=seq.gt if args.gt else None)
    print(f"{len(written)} file(s) written: {out}")
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    """`make demo`: the packaged demo config, run like any other (resumable, same folder)."""
    from .runreport import finish

    config = load_config(DEMO_CONFIG)
    root, cache = _roots(args, config)
    run = execute_run(config, root, Path(args.out), cache, run_options(args))
    finish(run, config)
    print_run(run)
    for plot in sorted((run.folder / "plots").glob("*.png")):
        print(f"plot: {plot}")
    return 0
