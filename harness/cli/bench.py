"""`harness bench`: the scorer against TrackEval, tracker speed per motion model (`--motion`),
tracker cost against density (`--scaling`), the detection stage (`--detections`/`--embedder`),
or how well motion models predict gt motion, tracker-independent (`--prediction`).

`--motion` and `--scaling` plan units and run them exactly as `harness run` does (same config,
parameter precedence, cache, seed, warm-up and round-robin timing, one thread); a benchmark
always times afresh (`--fresh`), defaults to the serial executor, so no two units share the
cores, and does not score (`harness run` does; scoring is never timed). A flag that does not
apply to the chosen benchmark is an error.
"""

from __future__ import annotations

import argparse
from typing import Any

from roadtrack.harness.cli import options

# The benchmarks (modes) and what each reads; every other flag given is refused.
ACCEPTS = {
    "scorer": {"data_root", "repeats", "json"},
    "scaling": {"motion", "motion_param", "tracker_param", "repeats", "agents", "frames",
                "plot", "seed", "detections", "config", "cache_dir", "no_cache", "json",
                "executor", "workers", "scheduler", "no_progress", "out", "max_units"},
    "motion": {"motion", "motion_param", "tracker_param", "repeats", "dataset", "split",
               "sequences", "preset", "detections", "min_score", "embedder", "weights", "seed",
               "fps", "config", "data_root", "cache_dir", "no_cache", "json", "executor",
               "workers", "scheduler", "no_progress", "out", "max_units"},
    "stage": {"detections", "embedder", "weights", "seed", "dataset", "split", "sequences",
              "preset", "batch_sizes", "repeats", "config", "data_root", "json"},
    "prediction": {"motion", "motion_param", "dataset", "split", "sequences", "preset", "fps",
                   "horizons", "history", "stride", "config", "data_root", "json", "plot"},
}
CHECKED = sorted(set().union(*ACCEPTS.values()) | {"seeds"})  # a benchmark times one seed
DEFAULT_REPEATS = {"scorer": 5, "scaling": 3, "motion": 3, "stage": 3}
PREDICTION_MOTIONS = ("constvel", "socialforce", "rvo", "simcai")


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="benchmarks: the scorer (--scorer), tracker-only FPS per "
                       "motion model (--motion with --dataset), cost against density "
                       "(--scaling), the detection stage (--detections/--embedder with "
                       "--dataset)")
    p.add_argument("--scorer", action="store_true",
                   help="time our scorer against TrackEval 1.3.0 on the Lif_T MOT17 outputs")
    p.add_argument("--scaling", action="store_true", help="tracker cost against agents per "
                   "frame on synthetic scenes, per motion model and stage, with the growth "
                   "exponent (no data root needed)")
    p.add_argument("--agents", type=options.csv_list, help="with --scaling: agents a frame "
                   "(default 10,30,100,300,1000,3000)")
    p.add_argument("--frames", type=int, help="with --scaling: frames a scene (default 100)")
    p.add_argument("--prediction", action="store_true", help="closed-loop prediction error "
                   "of motion models from gt state, all agents jointly, against horizon, with "
                   "the ratio to constvel and where each model gains or loses (by type, "
                   "density, interacting or free); needs --dataset with gt")
    p.add_argument("--horizons", type=options.csv_list, help="with --prediction: frames "
                   "ahead (default 1,5,10,30)")
    p.add_argument("--history", type=int, help="with --prediction: true frames a model with "
                   "memory sees before each origin (default 15)")
    p.add_argument("--stride", type=int, help="with --prediction: frames between origins "
                   "(default 10)")
    p.add_argument("--plot", metavar="PATH", help="with --scaling or --prediction: where the "
                   "plot goes (default: beside --json, else results/bench/<benchmark>.png)")
    p.add_argument("--batch-sizes", type=options.csv_list, help="with --detections: detector "
                   "batch sizes to time (default 1,4)")
    options.add_data(p)
    options.add_selection(p)
    options.add_tracking(p)
    options.add_detections(p)
    options.add_cache(p)
    options.add_executor(p, default="serial", fresh=False)
    options.add_json(p, "the results")
    p.set_defaults(func=cmd_bench, executor=None, out=None)


def mode_of(args: argparse.Namespace) -> str:
    if sum(map(bool, (args.scorer, args.scaling, args.prediction))) > 1:
        raise ValueError("--scorer, --scaling and --prediction are three benchmarks: give one")
    if args.prediction:
        return "prediction"
    if args.scorer:
        return "scorer"
    if args.scaling:
        return "scaling"
    if args.motion:
        return "motion"
    if args.detections or args.embedder:
        return "stage"
    raise ValueError("say what to benchmark (one of): --scorer; --scaling; --motion M[,M...] "
                     "--dataset D; --detections NAME and/or --embedder NAME --dataset D; "
                     "--prediction --dataset D")


def cmd_bench(args: argparse.Namespace) -> int:
    from roadtrack.harness.runs.fingerprint import fingerprint

    mode = mode_of(args)
    options.refuse(args, [d for d in CHECKED if d not in ACCEPTS[mode]],
                   f"does not apply to bench {'--' + mode if mode != 'stage' else '--detections'}")
    if args.repeats is not None and args.repeats < 1:
        raise ValueError("--repeats must be at least 1")
    if isinstance(args.seed, list):
        raise ValueError("--seed: a benchmark times one seed, not a list (seed lists are for "
                         "harness run: error bars)")
    args.executor = args.executor or "serial"
    args.out = args.out or options.DEFAULT_RUNS
    result: dict[str, Any] = {"scorer": _scorer, "scaling": _scaling, "motion": _motion,
                              "stage": _stage, "prediction": _prediction}[mode](args)
    result["fingerprint"] = fingerprint()
    if args.json:
        from roadtrack.harness.cli.run import write_json

        write_json(args.json, result)
    return 0


def _repeats(args: argparse.Namespace, mode: str) -> int:
    return args.repeats if args.repeats is not None else DEFAULT_REPEATS[mode]


def _motion(args: argparse.Namespace) -> dict[str, Any]:
    from roadtrack.harness.bench.motion import format_motion, motion_results
    from roadtrack.harness.cli.run import execute, run_config

    run = execute(args, run_config(args, repeats=_repeats(args, "motion")), fresh=True,
                  score=False)
    results = motion_results([run.records[u.key] for u in run.units])
    print(format_motion(results))
    print(f"run folder: {run.folder}")
    return {"results": results, "run": str(run.folder)}


def _scaling(args: argparse.Namespace) -> dict[str, Any]:
    from pathlib import Path

    from roadtrack.datasets.registry import get_dataset
    from roadtrack.harness.bench.scaling import (
        DEFAULT_AGENTS,
        DEFAULT_DETECTIONS,
        DEFAULT_MOTIONS,
        format_scaling,
        scaling_results,
        scene_names,
    )
    from roadtrack.harness.cli.run import execute, short_form_config
    from roadtrack.harness.report.plots import plot_scaling
    from roadtrack.harness.runs.config import load_config

    try:
        agents = [int(a) for a in args.agents] if args.agents else list(DEFAULT_AGENTS)
    except ValueError:
        raise ValueError(f"--agents: whole numbers, found {','.join(args.agents)}") from None
    frames = 100 if args.frames is None else args.frames
    if any(a < 1 for a in agents) or frames < 2:
        raise ValueError("--agents must be positive and --frames at least 2")
    seed = args.seed or 0
    names = scene_names(agents, frames, seed)
    args.dataset, args.sequences = "synth", names
    args.motion = args.motion or list(DEFAULT_MOTIONS)
    args.detections = args.detections or DEFAULT_DETECTIONS
    config = short_form_config(args, load_config(args.config), _repeats(args, "scaling"))
    run = execute(args, config, fresh=True, score=False)
    synth = get_dataset("synth")
    gt = {n: len(s.gt) / max(s.info.length, 1)
          for n, s in ((n, synth.load(".", n)) for n in names)}
    result = {**scaling_results([run.records[u.key] for u in run.units], agents, names, gt),
              "detections": args.detections, "seed": seed, "run": str(run.folder)}
    print(format_scaling(result))
    plot = Path(args.plot) if args.plot else (
        Path(args.json).with_suffix(".png") if args.json else Path("results/bench/scaling.png"))
    plot_scaling([{**r, "exponent": result["exponent"][r["motion"]]} for r in result["results"]],
                 plot)
    print(f"plot: {plot}")
    return result


def whole_numbers(flag: str, values: list[str] | None, default: tuple[int, ...],
                  low: int = 1) -> list[int]:
    """A comma list flag of whole numbers >= low (the default when not given)."""
    if values is None:
        return list(default)
    try:
        out = [int(v) for v in values]
    except ValueError:
        raise ValueError(f"{flag}: whole numbers, found {','.join(values)}") from None
    if not out or min(out) < low:
        raise ValueError(f"{flag}: whole numbers >= {low}, found {','.join(values)}")
    return out


def motion_factories(args: argparse.Namespace, config: Any, motions: list[str]
                     ) -> dict[str, Any]:
    """name -> a fresh model each call, with the config's `motion:` parameters, then
    --motion-param's; every model is built once here, so a bad parameter fails first."""
    from roadtrack.harness.cli.run import motion_params
    from roadtrack.trackers.motion import get_motion_model

    given = motion_params(motions, args.motion_param or {})
    params = {m: {**config.motion_params(m), **given.get(m, {})} for m in motions}
    for m in motions:
        get_motion_model(m, **params[m])
    return {m: (lambda m=m: get_motion_model(m, **params[m])) for m in motions}


def _prediction(args: argparse.Namespace) -> dict[str, Any]:
    import time
    from pathlib import Path

    from roadtrack.harness.bench.prediction import (
        DEFAULT_HISTORY,
        DEFAULT_HORIZONS,
        DEFAULT_STRIDE,
        format_prediction,
        prediction_benchmark,
        sequence_tracks,
    )
    from roadtrack.harness.cli.run import selected
    from roadtrack.harness.report.plots import plot_prediction
    from roadtrack.harness.runs.plan import input_fingerprint

    horizons = whole_numbers("--horizons", args.horizons, DEFAULT_HORIZONS)
    history = DEFAULT_HISTORY if args.history is None else args.history
    stride = DEFAULT_STRIDE if args.stride is None else args.stride
    if history < 0 or stride < 1:
        raise ValueError("--history must be >= 0 and --stride >= 1")
    ds, root, config, split, names = selected(args, "bench --prediction")
    from roadtrack.harness.bench.prediction import BASELINES

    # both baselines always run, with the config's parameters (a fitted window) like the rest
    motions = list(dict.fromkeys([*BASELINES, *(m.lower() for m in
                                                (args.motion or PREDICTION_MOTIONS))]))
    factories = motion_factories(args, config, motions)
    seqs = [ds.load(root, n, split, fps=args.fps or config.fps(ds.name)) for n in names]
    start = time.perf_counter()
    rows = prediction_benchmark([sequence_tracks(s) for s in seqs], factories, horizons,
                                history, stride)
    seconds = time.perf_counter() - start
    print(format_prediction(rows))
    print(f"{len(seqs)} sequences, {len(factories)} models, {len(horizons)} horizons in "
          f"{seconds:.1f} s")
    plot = Path(args.plot) if args.plot else (
        Path(args.json).with_suffix(".png") if args.json else Path("results/bench/prediction.png"))
    plot_prediction(rows, plot)
    print(f"plot: {plot}")
    return {"results": rows, "dataset": ds.name, "split": split, "sequences": names,
            "horizons": horizons, "history": history, "stride": stride, "seconds": seconds,
            "inputs": {s.name: input_fingerprint(s) for s in seqs}}


def _scorer(args: argparse.Namespace) -> dict[str, Any]:
    from roadtrack.datasets import registry
    from roadtrack.harness.bench.scorer import bench_scorer, format_bench

    root = registry.resolve_data_root(args.data_root, None, must_exist=True)
    result = bench_scorer(root, repeats=_repeats(args, "scorer"))
    print(format_bench(result))
    return result


def _stage(args: argparse.Namespace) -> dict[str, Any]:
    from roadtrack.harness.bench.detection import (
        bench_detector,
        bench_embedder,
        bench_sequences,
    )
    from roadtrack.harness.cli.run import selected
    from roadtrack.harness.detection.stage import detector_for, make_embedder

    ds, root, config, split, names = selected(args, "bench --detections/--embedder")
    seqs = [ds.load(root, n, split, fps=args.fps or config.fps(ds.name)) for n in names]
    try:
        batch_sizes = [int(b) for b in args.batch_sizes or ["1", "4"]]
    except ValueError:
        raise ValueError(f"--batch-sizes: whole numbers, found {args.batch_sizes}") from None
    repeats = _repeats(args, "stage")
    results = []
    if args.detections:
        detector = detector_for(args.detections, args.seed or 0, args.weights)
        if detector.needs_images:
            results += bench_detector(detector, seqs, batch_sizes, repeats)
        else:
            results += bench_sequences(detector, seqs, repeats)
    if args.embedder:
        results += bench_embedder(make_embedder(args.embedder), seqs, repeats)
    for r in results:
        if "seconds" in r:
            print(f"{r['stage']:<10} {r['component']}: {r['sequences']} sequences, "
                  f"{r['frames']} frames in {r['seconds']:.3f} s ({r['fps']:.0f} frames/s)")
            continue
        rate = (f"{r['fps']:.2f} frames/s" if "fps" in r else f"{r['crops_per_s']:.0f} crops/s")
        print(f"{r['stage']:<10} {r['component']:<10} batch {r['batch_size']}  "
              f"{r['device']:<5} {rate}")
    return {"results": results}
