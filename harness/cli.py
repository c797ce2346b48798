"""`harness`: the command line. Subcommands read like TrackEval's and BoxMOT's tools.

Exit codes: 0 success, 2 bad input (message on stderr, nothing half-written), 1 a check failed.
"""

from __future__ import annotations

import os
import sys

# Timed commands run on one thread a process (conventions.md); workers inherit it.
if len(sys.argv) > 1 and sys.argv[1] in ("bench", "run", "table", "regress", "demo"):
    for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "NUMBA_NUM_THREADS"):
        os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import warnings  # noqa: E402
from collections.abc import Sequence as Seq  # noqa: E402
from pathlib import Path  # noqa: E402

from roadtrack.datasets.textio import DataError  # noqa: E402

EXIT_BAD_INPUT = 2


def _csv_list(text: str) -> list[str]:
    return [s.strip() for s in text.split(",") if s.strip()]


def _add_datasets(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("datasets", help="list the known datasets or verify one on disk")
    dsub = p.add_subparsers(dest="datasets_command", required=True,
                            metavar="{list,verify,export-traf,export-synth}")
    lp = dsub.add_parser("list", help="known datasets and whether they are under the data root")
    lp.add_argument("--data-root", help="folder holding MOT15/, MOT17/, TRAF/ ... "
                    "(default: $ROADTRACK_DATA, else the config's data_root, else ./data)")
    lp.add_argument("--config", help="harness config file (YAML), e.g. configs/default.yaml")
    vp = dsub.add_parser("verify", help="per sequence: frames, size, gt boxes and ids, density, "
                         "detections, images, and every problem found")
    vp.add_argument("dataset", help="dataset name, e.g. mot17, mot15, traf")
    vp.add_argument("--split", default="train", choices=["train", "test"])
    vp.add_argument("--sequences", type=_csv_list, help="comma-separated sequence names")
    vp.add_argument("--data-root", help="as for `datasets list`")
    vp.add_argument("--config", help="harness config file (YAML): data_root, per-dataset fps")
    vp.add_argument("--fps", type=float, help="frame rate where the files have none "
                    "(TRAF; default: the config's, else 30)")
    vp.add_argument("--json", help="also write the report as JSON to this path")
    ep = dsub.add_parser("export-traf", help="write TRAF's raw gt in MOTChallenge layout "
                         "(<out>/TRAF/train/<SEQ>/{gt/gt.txt, seqinfo.ini})")
    ep.add_argument("--data-root", help="folder holding TRAF/raw/ (as for `datasets list`)")
    ep.add_argument("--config", help="harness config file (YAML)")
    ep.add_argument("--fps", type=float, help="frame rate to record (default: config, else 30)")
    ep.add_argument("--out", required=True, help="root to write TRAF/train/ under")
    sp = dsub.add_parser("export-synth", help="write a synthetic scene in MOTChallenge layout "
                         "(<out>/SYNTH/train/<SEQ>/{gt/gt.txt, seqinfo.ini[, img1/]}); run on "
                         "it with --data-root <out>")
    sp.add_argument("--preset", required=True, type=_csv_list,
                    help="preset name(s), e.g. dense-100 (add -seedN for another seed)")
    sp.add_argument("--frames", action="store_true", help="also render the frames (img1/), "
                    "so image detectors and embedders can run on them")
    sp.add_argument("--out", required=True, help="root to write SYNTH/train/ under")


def _add_score(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "score",
        help="score tracker outputs (MOTChallenge format) with CLEAR, Identity and HOTA",
        description="Score <tracker-dir>/<SEQ>.txt against <gt-root>/<SEQ>/gt/gt.txt with the "
        "benchmark's preprocessing; numbers equal the MOTChallenge devkit and TrackEval 1.3.0.",
    )
    p.add_argument("--benchmark", required=True, type=str.upper,
                   choices=["MOT15", "MOT16", "MOT17", "MOT20", "TRAF", "SYNTH"])
    p.add_argument("--gt-root", required=True, help="split folder holding <SEQ>/gt/gt.txt "
                   "(for TRAF also a folder of raw <SEQ>_gt.txt files)")
    p.add_argument("--tracker-dir", required=True, help="folder holding <SEQ>.txt")
    p.add_argument("--sequences", type=_csv_list, help="comma-separated subset of sequences")
    p.add_argument("--json", help="write {sequences, combined} JSON here")
    p.add_argument("--csv", help="write the table as CSV here")
    p.add_argument("--quiet", action="store_true", help="do not print the table")


def _params(text: str) -> dict:
    """'a=1,b=x' -> {'a': 1, 'b': 'x'} (values read as YAML scalars)."""
    import yaml

    out = {}
    for item in _csv_list(text):
        key, sep, value = item.partition("=")
        if not sep:
            raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {item!r}")
        out[key.strip()] = yaml.safe_load(value)
    return out


def _add_tracking_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--dataset", help="dataset name (harness datasets list)")
    p.add_argument("--sequences", type=_csv_list, help="comma-separated subset of sequences")
    p.add_argument("--preset", help="synth only: the scene preset (sparse-10 ... extreme-3000; "
                   "harness datasets verify synth lists them), the same as --sequences NAME")
    p.add_argument("--detections", help="NAME[:ARG]: public[:FILE] (the sequence's det/FILE, "
                   "default det.txt), gt-noise[:PRESET] (simulated from gt: maskrcnn-like, "
                   "clean, noisy), hog, maskrcnn; default: public if the sequence has det/, "
                   "else gt-noise")
    p.add_argument("--min-score", type=float, help="drop detections scoring below this")
    p.add_argument("--embedder", help="appearance features for the tracker's cosine term "
                   "(cnn, hist); weight it with --tracker-param lambda_appearance=0.3")
    p.add_argument("--weights", help="weights file of the detector (maskrcnn)")
    p.add_argument("--cache-dir", help="stage cache (default: $ROADTRACK_CACHE, else "
                   "results/cache)")
    p.add_argument("--no-cache", action="store_true", help="compute detections afresh, "
                   "store nothing")
    p.add_argument("--tracker-param", type=_params, default={}, metavar="K=V,...",
                   help="tracker parameters, e.g. n_init=3,max_age=30 (trackers/tracker.py)")
    p.add_argument("--data-root", help="folder holding the datasets "
                   "(default: $ROADTRACK_DATA, else the config's data_root, else ./data)")
    p.add_argument("--config", help="harness config file (YAML)")
    p.add_argument("--json", help="write the results as JSON here")


def _add_run(sub: argparse._SubParsersAction) -> None:
    from .cli_runs import add_executor_options

    p = sub.add_parser("run", help="run a config's experiments (or one dataset with --motion "
                       "and --dataset) into results/runs/<id>/: outputs, metrics.csv, "
                       "timings.csv, tables, plots; resumes what is complete")
    p.add_argument("--motion", help="short form: motion model(s), e.g. simcai or "
                   "constvel,simcai (instead of the config's experiments)")
    p.add_argument("--motion-param", type=_params, default={}, metavar="K=V,...",
                   help="motion model parameters (see the model's docstring)")
    p.add_argument("--experiments", type=_csv_list, help="run only these of the config's "
                   "experiments")
    p.add_argument("--split", default="train", choices=["train", "test"])
    p.add_argument("--fps", type=float, help="frame rate where the files have none (TRAF)")
    p.add_argument("--seed", type=int, default=0, help="seed of simulated detections")
    p.add_argument("--repeats", type=int, default=1, help="timed passes per unit (median FPS)")
    _add_tracking_options(p)
    add_executor_options(p)


def _add_compare(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("compare", help="run several motion models on the same detections and "
                       "print MOTA / IDF1 / HOTA / IDSW / FPS side by side (the paper's Table IV)")
    p.add_argument("--motion", type=_csv_list, default=["constvel", "socialforce", "rvo", "simcai"],
                   help="motion models (default: all four)")
    p.add_argument("--split", default="train", choices=["train", "test"])
    p.add_argument("--fps", type=float, help="frame rate where the files have none (TRAF)")
    p.add_argument("--seed", type=int, default=0, help="seed of simulated detections")
    _add_tracking_options(p)


def _add_detect(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("detect", help="fill the detection (and feature) cache ahead of time")
    p.add_argument("--dataset", required=True)
    p.add_argument("--detector", required=True, help="NAME[:ARG], as --detections of run")
    p.add_argument("--embedder", help="also compute appearance features (cnn, hist)")
    p.add_argument("--sequences", type=_csv_list)
    p.add_argument("--split", default="train", choices=["train", "test"])
    p.add_argument("--weights", help="weights file of the detector")
    p.add_argument("--seed", type=int, default=0, help="seed of simulated detections")
    p.add_argument("--cache-dir", help="default: $ROADTRACK_CACHE, else results/cache")
    p.add_argument("--data-root")
    p.add_argument("--config")


def _add_cache(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("cache", help="list or clear the detection and feature cache")
    csub = p.add_subparsers(dest="cache_command", required=True, metavar="{ls,clear}")
    lp = csub.add_parser("ls", help="one line per entry: kind, sequence, source, size, age")
    lp.add_argument("--json", action="store_true", help="print JSON instead")
    lp.add_argument("--cache-dir")
    cp = csub.add_parser("clear", help="delete entries")
    cp.add_argument("--older-than", help="only entries older than this (90s, 30m, 12h, 7d)")
    cp.add_argument("--cache-dir")


def _add_bench(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="benchmarks: tracker-only FPS per stage and motion model, "
                       "or the scorer (single thread)")
    p.add_argument("--scorer", action="store_true",
                   help="time our scorer against TrackEval 1.3.0 on the Lif_T MOT17 outputs")
    p.add_argument("--scaling", action="store_true", help="tracker cost against agents per "
                   "frame on synthetic scenes, per motion model and stage, with the growth "
                   "exponent (no data root needed)")
    p.add_argument("--agents", type=_csv_list, help="with --scaling: agents a frame "
                   "(default 10,30,100,300,1000,3000)")
    p.add_argument("--frames", type=int, default=100, help="with --scaling: frames a scene")
    p.add_argument("--plot", help="with --scaling: where the plot goes (default: beside "
                   "--json, else results/bench/scaling.png)")
    p.add_argument("--motion", type=_csv_list, help="motion models to time, e.g. "
                   "constvel,simcai (with --dataset)")
    p.add_argument("--detector", help="time a detection source on the dataset's frames "
                   "(hog, maskrcnn), per --batch-sizes")
    p.add_argument("--batch-sizes", type=_csv_list, default=["1", "4"],
                   help="detector batch sizes to time (default 1,4)")
    p.add_argument("--repeats", type=int, default=None,
                   help="timed runs after a warm-up (default: 5 for --scorer, 3 for --motion)")
    _add_tracking_options(p)


def _add_demo(sub: argparse._SubParsersAction) -> None:
    from .cli_runs import add_executor_options

    sub.add_parser("demo", help="the embedded default: the four motion models on a generated "
                   "dense traffic scene (no download needed); table with FPS, plots")
    add_executor_options(sub.choices["demo"])


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="harness",
        description="RoadTrack harness: datasets, tracking runs, devkit-exact scoring, benchmarks.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="<command>")
    _add_datasets(sub)
    _add_score(sub)
    _add_run(sub)
    _add_compare(sub)
    _add_detect(sub)
    _add_cache(sub)
    _add_bench(sub)
    _add_demo(sub)
    from .cli_runs import add_run_commands

    add_run_commands(sub)
    return parser


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("roadtrack")
    except PackageNotFoundError:  # pragma: no cover - running from a source tree
        return "unknown"


def _cmd_datasets(args: argparse.Namespace) -> int:
    from roadtrack.datasets import registry
    from roadtrack.datasets.traf import export_traf
    from roadtrack.datasets.verify import format_reports, reports_to_dicts, verify

    from .config import load_config

    config = load_config(getattr(args, "config", None))
    if args.datasets_command == "list":
        root = registry.resolve_data_root(args.data_root, config.data_root, must_exist=False)
        for name, dataset in sorted(registry.DATASETS.items()):
            here = "found" if root.is_dir() and dataset.available(root) else "not found"
            print(f"{name:<8} {here:<10} {dataset.describe()}")
        print(f"data root: {root}")
        return 0
    if args.datasets_command == "export-synth":
        from roadtrack.datasets.synth import export, preset
        from roadtrack.datasets.synth.generate import parse_name

        for name in args.preset:
            base, seed = parse_name(name)
            folder = export(preset(base, seed=seed), args.out, frames=args.frames)
            print(f"wrote {folder}")
        return 0
    needs = getattr(args, "dataset", None) is None or registry.get_dataset(
        args.dataset).needs_data_root
    root = registry.resolve_data_root(args.data_root, config.data_root, must_exist=needs)
    if args.datasets_command == "export-traf":
        fps = args.fps or config.fps("traf")
        written = export_traf(root, args.out, fps=fps)
        print(f"wrote {len(written)} sequences under {Path(args.out) / 'TRAF' / 'train'}")
        return 0
    registry.get_dataset(args.dataset)  # an unknown name is an error before anything is read
    fps = args.fps or config.fps(args.dataset)
    reports = verify(root, args.dataset, split=args.split, sequences=args.sequences, fps=fps)
    print(format_reports(reports))
    if args.json:
        import json

        from roadtrack.datasets.atomic import write_text_atomic

        write_text_atomic(args.json, json.dumps(reports_to_dicts(reports), indent=2) + "\n")
    return 0


def _cmd_score(args: argparse.Namespace) -> int:
    from roadtrack.datasets.rules import rules_for

    from .report import format_table, write_csv, write_json
    from .scoring import load_folder_inputs, score

    inputs = load_folder_inputs(args.benchmark, args.gt_root, args.tracker_dir, args.sequences)
    scores = score(inputs.sequences, rules_for(args.benchmark))
    scores.server_only = inputs.server_only
    if not args.quiet:
        print(format_table(scores))
    if args.json:
        write_json(scores, args.json)
    if args.csv:
        write_csv(scores, args.csv)
    return 0


def _data_root(args: argparse.Namespace):
    from roadtrack.datasets import registry

    from .config import load_config

    config = load_config(args.config)
    from .cli_runs import apply_preset

    apply_preset(args)
    dataset = getattr(args, "dataset", None)
    needs = dataset is None or registry.get_dataset(dataset).needs_data_root
    return registry.resolve_data_root(args.data_root, config.data_root, must_exist=needs), config


def _stage_cache(args: argparse.Namespace):
    from .config import load_config
    from .detection.cache import StageCache, resolve_cache_dir

    if getattr(args, "no_cache", False):
        return None
    config = load_config(getattr(args, "config", None))
    return StageCache(resolve_cache_dir(args.cache_dir, config.cache_dir))


def _run_one(args: argparse.Namespace, motion: str, motion_param: dict, out: Path | None):
    from .experiment import run_dataset

    if not args.dataset:
        raise ValueError("--dataset is required")
    root, config = _data_root(args)
    options = config.options(args.dataset)
    return run_dataset(
        args.dataset, root, motion, sequences=args.sequences, split=args.split,
        detections=args.detections or options.detections,
        min_score=args.min_score if args.min_score is not None else config.min_score(args.dataset),
        motion_params={**config.motion_params(motion), **motion_param},
        tracker_params={**config.tracker_params(args.dataset, args.detections),
                        **args.tracker_param},
        out=out, fps=args.fps or config.fps(args.dataset), seed=args.seed,
        cache=_stage_cache(args), weights=args.weights, embedder=args.embedder,
    )


def _cmd_compare(args: argparse.Namespace) -> int:
    import pandas as pd

    rows, payload = {}, {}
    for motion in args.motion:
        report = _run_one(args, motion, {}, None)
        combined = dict(report.scores.combined)
        combined["FPS"] = report.fps()["combined"]
        rows[motion] = {k: combined[k] for k in ("MOTA", "IDF1", "HOTA", "IDSW", "MOTA_noFP",
                                                  "FPS")}
        payload[motion] = {**report.scores.to_json(), "fps": report.fps()}
    frame = pd.DataFrame.from_dict(rows, orient="index")
    frame.index.name = "motion"
    print(f"{args.dataset}: {len(report.results)} sequences, same detections for every model "
          f"({report.detections})")
    print(frame.to_string(formatters={"IDSW": "{:d}".format, "FPS": "{:.0f}".format},
                          float_format="{:.1f}".format))
    if args.json:
        import json

        from roadtrack.datasets.atomic import write_text_atomic

        write_text_atomic(args.json, json.dumps(payload, indent=2) + "\n")
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    from .cli_runs import cmd_run

    return cmd_run(args)


def _cmd_detect(args: argparse.Namespace) -> int:
    from roadtrack.datasets.registry import get_dataset

    from .detection.stage import detect, embed, make_embedder
    from .experiment import caption, detector_for

    root, config = _data_root(args)
    cache = _stage_cache(args)
    ds = get_dataset(args.dataset)
    detector = detector_for(args.detector, args.seed, args.weights)
    embedder = make_embedder(args.embedder) if args.embedder else None
    print(f"{caption(detector)} on {ds.name}, cache {cache.root}")
    for name in args.sequences or ds.sequences(root, args.split):
        seq = ds.load(root, name, args.split, fps=config.fps(args.dataset))
        result = detect(seq, detector, cache)
        state = "reused cache entry" if result.reused else f"computed in {result.seconds:.2f} s"
        line = f"  {name:<18} {len(result.detections):>7} detections  {state}"
        if embedder is not None:
            features, reused = embed(seq, result, embedder, cache)
            line += f"; features {features.shape[1]}-d " + ("reused" if reused else "computed")
        print(line)
    return 0


def _cmd_cache(args: argparse.Namespace) -> int:
    import json
    import time as _time

    from .detection.cache import StageCache, parse_age, resolve_cache_dir

    cache = StageCache(resolve_cache_dir(args.cache_dir))
    if args.cache_command == "clear":
        older = parse_age(args.older_than) if args.older_than else None
        print(f"removed {cache.clear(older)} entries from {cache.root}")
        return 0
    entries = cache.entries()
    if args.json:
        print(json.dumps([e.__dict__ for e in entries], indent=1, default=str))
        return 0
    now = _time.time()
    for e in entries:
        source = e.key.get("source") or e.key.get("embedder") or {}
        name = source.get("detector") or source.get("embedder") or "?"
        seq = e.key.get("sequence", "")
        print(f"{e.kind:<10} {e.hash}  {seq:<18} {name:<12} {e.bytes / 1024:8.1f} KiB  "
              f"{(now - e.created) / 3600:6.1f} h ago")
    print(f"{len(entries)} entries in {cache.root}")
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    if args.scaling:
        return _bench_scaling(args)
    chosen = [bool(args.scorer), bool(args.motion), bool(args.detector or args.embedder)]
    if sum(chosen) != 1:
        raise ValueError("say what to benchmark (one of): --scorer; --scaling; --motion "
                         "M[,M...] --dataset D; --detector NAME and/or --embedder NAME "
                         "--dataset D")
    root, config = _data_root(args)
    if args.detector or args.embedder:
        from roadtrack.datasets.registry import get_dataset

        from .detection.bench import bench_detector, bench_embedder
        from .detection.stage import make_embedder
        from .experiment import detector_for
        from .fingerprint import fingerprint

        if not args.dataset:
            raise ValueError("--detector/--embedder need --dataset")
        ds = get_dataset(args.dataset)
        seqs = [ds.load(root, n) for n in args.sequences or ds.sequences(root)]
        results = []
        if args.detector:
            results += bench_detector(detector_for(args.detector, 0, args.weights), seqs,
                                      [int(b) for b in args.batch_sizes], args.repeats or 3)
        if args.embedder:
            results += bench_embedder(make_embedder(args.embedder), seqs, args.repeats or 3)
        for r in results:
            rate = (f"{r['fps']:.2f} frames/s" if "fps" in r
                    else f"{r['crops_per_s']:.0f} crops/s")
            print(f"{r['stage']:<10} {r['component']:<10} batch {r['batch_size']}  "
                  f"{r['device']:<5} {rate}")
        result = {"results": results, "fingerprint": fingerprint()}
    elif args.motion:
        from .experiment import bench_dataset
        from .fingerprint import fingerprint

        if not args.dataset:
            raise ValueError("--motion needs --dataset")
        min_score = args.min_score if args.min_score is not None else config.min_score(
            args.dataset)
        results = bench_dataset(
            args.dataset, root, args.motion, sequences=args.sequences,
            detections=args.detections or config.options(args.dataset).detections,
            min_score=min_score, repeats=args.repeats or 3,
            tracker_params={**config.tracker_params(args.dataset, args.detections),
                            **args.tracker_param},
        )
        for r in results:
            ratio = r.get("fps_ratio_to_constvel")
            print(f"{r['motion']:<12} {r['dataset']:<6} {r['frames']:>6} frames "
                  f"{r['agents_per_frame']:6.1f} det/frame {r['fps']:9.0f} FPS"
                  + (f"  x{ratio:.2f} constvel" if ratio is not None else "")
                  + "  stages ms: " + " ".join(f"{k} {v:.3f}" for k, v in r["stages_ms"].items()))
        result = {"results": results, "fingerprint": fingerprint()}
    else:
        from .bench_scorer import bench_scorer, format_bench

        result = bench_scorer(root, repeats=args.repeats or 5)
        print(format_bench(result))
    if args.json:
        import json

        from roadtrack.datasets.atomic import write_text_atomic

        write_text_atomic(args.json, json.dumps(result, indent=2) + "\n")
    return 0


def _bench_scaling(args: argparse.Namespace) -> int:
    import json

    from roadtrack.datasets.atomic import write_text_atomic

    from .bench_scaling import DEFAULT_AGENTS, DEFAULT_MOTIONS, format_scaling, scaling_bench
    from .fingerprint import fingerprint
    from .plots import plot_scaling

    try:
        agents = [int(a) for a in args.agents] if args.agents else list(DEFAULT_AGENTS)
    except ValueError:
        raise ValueError(f"--agents: whole numbers, found {','.join(args.agents)}") from None
    if any(a < 1 for a in agents) or args.frames < 2:
        raise ValueError("--agents must be positive and --frames at least 2")
    result = scaling_bench(args.motion or list(DEFAULT_MOTIONS), agents, frames=args.frames,
                           repeats=args.repeats or 3, tracker_params=args.tracker_param)
    result["fingerprint"] = fingerprint()
    print(format_scaling(result))
    plot = Path(args.plot) if args.plot else (
        Path(args.json).with_suffix(".png") if args.json else Path("results/bench/scaling.png"))
    plot_scaling([{**r, "exponent": result["exponent"][r["motion"]]} for r in result["results"]],
                 plot)
    print(f"plot: {plot}")
    if args.json:
        write_text_atomic(args.json, json.dumps(result, indent=2) + "\n")
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
    from .cli_runs import cmd_demo

    return cmd_demo(args)


def _lazy(name: str):
    def command(args: argparse.Namespace) -> int:
        from . import cli_runs

        return getattr(cli_runs, name)(args)

    return command


COMMANDS = {
    "datasets": _cmd_datasets, "score": _cmd_score, "run": _cmd_run, "compare": _cmd_compare,
    "detect": _cmd_detect, "cache": _cmd_cache, "bench": _cmd_bench,
    "demo": _cmd_demo, "table": _lazy("cmd_table"), "regress": _lazy("cmd_regress"),
    "render": _lazy("cmd_render"),
}


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    print(f"warning: {message}", file=sys.stderr)


def main(argv: Seq[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("default")
            warnings.showwarning = _show_warning  # restored when the block ends
            return COMMANDS[args.command](args)
    except (DataError, ValueError) as exc:
        print(f"harness {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
