"""`harness tune`: fit a motion model's (and the tracker's) parameters on train sequences,
report them on held-out ones (docs/tuning.md)."""

from __future__ import annotations

import argparse

from roadtrack.harness.cli import options

DEFAULT_TUNE_DIR = "results/tune"  # harness/tune/search.py's; not imported here (optuna)


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "tune", help="fit a motion model's (and the tracker's) parameters on train sequences "
        "with a seeded, resumable optuna search; report them on held-out sequences",
        description="Search a motion model's parameters (prediction objective) or the model's "
        "and the tracker's (MOTA, IDF1, HOTA) on --train-sequences, then score the best, the "
        "defaults and constvel on the train and on the held-out --test-sequences. The same "
        "command resumes its study. Writes <tune dir>/<motion>-<dataset>-<objective>-<hash>/ "
        "(study.db, tune.json, best.yaml: a config fragment for --config).")
    p.add_argument("--motion", required=True, help="the motion model to tune (simcai, rvo, "
                   "socialforce)")
    p.add_argument("--dataset", required=True, help="dataset name (harness datasets list)")
    p.add_argument("--train-sequences", required=True, type=options.csv_list, metavar="A,B",
                   help="tune on these (train split sequences with gt)")
    p.add_argument("--test-sequences", type=options.csv_list, metavar="C,D",
                   help="held out: never searched on, only reported (none: only the train "
                   "sequences are reported, labelled as tuned on)")
    p.add_argument("--objective", required=True, metavar="prediction[:k]|MOTA|IDF1|HOTA",
                   help="prediction[:k]: mean closed-loop prediction error at horizon k "
                   "(default 10) in box heights, minimized, motion parameters only; MOTA, IDF1, "
                   "HOTA: tracking score COMBINED over the train sequences, maximized, motion "
                   "and tracker parameters")
    p.add_argument("--trials", required=True, type=int, metavar="N",
                   help="trials in all (trial 0: the defaults); a rerun runs only the missing")
    p.add_argument("--seed", type=int, default=0, help="seed of the TPE sampler (default 0): "
                   "the same command and seed give the same trials")
    p.add_argument("--params", type=options.csv_list, metavar="P1,P2", help="search only "
                   "these (default: every searchable one); tracker ones as tracker.NAME, e.g. "
                   "tau,tracker.max_age")
    p.add_argument("--out", metavar="FILE.yaml", help="also write the config fragment here "
                   "(always written as best.yaml in the tune folder)")
    p.add_argument("--tune-dir", default=DEFAULT_TUNE_DIR, help="folder the tune folders go "
                   f"under (default {DEFAULT_TUNE_DIR})")
    p.add_argument("--detections", help="tracking objectives: NAME[:ARG] as for run (default: "
                   "the config's, else public where the sequence has det/, else gt-noise)")
    p.add_argument("--seeds", type=int, metavar="N", help="tracking objectives: mean over "
                   "seeds 0..N-1 of simulated detections (default 1)")
    p.add_argument("--min-score", type=options.finite_float, help="tracking objectives: keep "
                   "detections scoring >= this (default: the dataset's, as run uses)")
    p.add_argument("--fps", type=options.positive_float, help="frame rate where the files "
                   "have none (TRAF)")
    options.add_cache(p, no_cache=True)
    options.add_data(p)
    options.add_json(p, "the result (as tune.json)")
    p.set_defaults(func=cmd_tune)


def cmd_tune(args: argparse.Namespace) -> int:
    from roadtrack.harness.tune import format_tune, tune

    result = tune(
        args.motion, args.dataset, args.train_sequences, args.test_sequences, args.objective,
        args.trials, seed=args.seed, params=args.params, config=args.config,
        data_root=args.data_root, detections=args.detections, seeds=args.seeds,
        min_score=args.min_score, fps=args.fps,
        cache_dir=False if args.no_cache else args.cache_dir, tune_dir=args.tune_dir,
        out=args.out, json_path=args.json)
    print()
    print(format_tune(result))
    print(f"\nwrote {result['folder']}/tune.json and {result['fragment']}: use it with "
          f"harness run --config <your config> --config {result['fragment']}")
    return 0
