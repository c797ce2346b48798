"""`harness detect` fills the detection (and feature) cache, `detect fit` fits the simulated
detector to a real one, `detect validate` measures how far apart they are; `harness cache`
lists or clears the cache."""

from __future__ import annotations

import argparse

from roadtrack.harness.cli import options


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("detect", help="fill the detection (and feature) cache ahead of time; "
                       "`detect fit` / `detect validate`: simulated detections fitted to, and "
                       "checked against, a real detector")
    options.add_selection(p)
    p.add_argument("--detections", required=True, help="NAME[:ARG], as for run")
    p.add_argument("--embedder", help="also compute appearance features (cnn, hist)")
    p.add_argument("--weights", help="weights file of the detector (maskrcnn)")
    p.add_argument("--seed", type=int, default=0, help="seed of simulated detections")
    p.add_argument("--fps", type=options.positive_float,
                   help="frame rate where the files have none (TRAF)")
    options.add_cache(p, no_cache=False)
    options.add_data(p)
    p.set_defaults(func=cmd_detect)
    _add_fit(sub)  # `harness detect fit ...` reaches them as detect-fit (cli.main)
    _add_validate(sub)

    p = sub.add_parser("cache", help="list or clear the detection and feature cache")
    csub = p.add_subparsers(dest="cache_command", required=True, metavar="{ls,clear}")
    lp = csub.add_parser("ls", help="one line per entry: kind, sequence, source, size, age")
    options.add_json(lp, "the entries")
    options.add_cache(lp, no_cache=False)
    cp = csub.add_parser("clear", help="delete entries")
    cp.add_argument("--older-than", help="only entries older than this (90s, 30m, 12h, 7d)")
    options.add_cache(cp, no_cache=False)
    p.set_defaults(func=cmd_cache)


def _add_real(p: argparse.ArgumentParser) -> None:
    p.add_argument("--dataset", required=True, help="a dataset with gt and real detections")
    p.add_argument("--detections", required=True, help="the real detections: public[:FILE] "
                   "(or any detector that is not simulated)")
    p.add_argument("--min-score", type=options.finite_float, help="keep detections scoring >= "
                   "this (default: the dataset's, as run uses: MOT17 > 0.1, MOT15 > 0)")
    options.add_data(p)


def _add_fit(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("detect-fit", prog="harness detect fit",
                       help=argparse.SUPPRESS, description="fit gt-noise's temporal error model "
                       "to real detections and write it as a preset (gt-noise:PRESET.yaml)")
    _add_real(p)
    p.add_argument("--sequences", type=options.csv_list, help="fit on these (default: every "
                   "train sequence with gt and the detections)")
    p.add_argument("--out", required=True, metavar="PRESET.yaml", help="the preset to write")
    p.add_argument("--name", help="the preset's name (default: the file's stem)")
    p.set_defaults(func=cmd_fit)


def _add_validate(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("detect-validate", prog="harness detect validate",
                       help=argparse.SUPPRESS, description="fit on some sequences, simulate "
                       "others, compare detection statistics and tracking on real vs simulated "
                       "detections")
    _add_real(p)
    p.add_argument("--fit-sequences", type=options.csv_list, help="fit on these")
    p.add_argument("--test-sequences", type=options.csv_list, help="simulate and compare these")
    p.add_argument("--loso", action="store_true", help="leave one sequence out: each sequence "
                   "(of --test-sequences, default every one) is simulated by a model fitted on "
                   "all the others")
    p.add_argument("--seeds", type=int, default=3, metavar="N", help="simulate seeds 0..N-1 "
                   "(the simulated numbers are their mean; default 3)")
    p.add_argument("--motion", type=options.csv_list, default=["constvel", "simcai"],
                   help="motion models to track with (default constvel,simcai)")
    p.add_argument("--no-tracking", action="store_true", help="detection statistics only")
    p.add_argument("--out", default="results/validate", help="folder for the fitted presets, "
                   "the tracking config and its run (default results/validate)")
    options.add_cache(p, no_cache=False)
    options.add_json(p, "the comparison")
    p.set_defaults(func=cmd_validate)


def _real_sequences(args: argparse.Namespace) -> tuple[object, object, dict, float | None]:
    """The dataset, data root, its train sequences with gt and the detections (loaded, by
    name), and the min_score to apply."""
    from roadtrack.datasets import registry
    from roadtrack.harness.detection.stage import parse_spec
    from roadtrack.harness.runs.config import load_config

    name, _ = parse_spec(args.detections)
    if name == "gt-noise":
        raise ValueError("--detections: fit and validate need real detections (public[:FILE] "
                         "or a detector), not simulated ones")
    config = load_config(args.config)
    ds = registry.get_dataset(args.dataset)
    root = registry.resolve_data_root(args.data_root, config.data_root,
                                      must_exist=ds.needs_data_root)
    min_score = args.min_score if args.min_score is not None else config.min_score(ds.name)
    from roadtrack.harness.detection.stage import detector_for

    detector = detector_for(args.detections)
    loaded = {n: ds.load(root, n, "train") for n in ds.sequences(root, "train")}
    seqs = {n: seq for n, seq in loaded.items() if usable(seq, detector)}
    if not seqs:
        raise ValueError(f"{ds.name}: no train sequence under {root} has gt and "
                         f"{args.detections} detections")
    return ds, root, seqs, min_score


def usable(seq, detector) -> bool:
    """Whether a sequence has gt and what the (public) detector reads."""
    file = getattr(detector, "file", None)
    return seq.gt is not None and (file is None or file in seq.det_files())


def _command_line() -> str:
    import shlex
    import sys

    return "harness " + " ".join(shlex.quote(a) for a in sys.argv[1:])


def cmd_fit(args: argparse.Namespace) -> int:
    from pathlib import Path

    from roadtrack.harness.bench.validate import provenance
    from roadtrack.harness.detection.fit import fit_input, fit_model
    from roadtrack.harness.detection.presets import write_preset
    from roadtrack.harness.detection.stage import detector_for

    ds, root, available, min_score = _real_sequences(args)
    names = list(args.sequences or available)
    unknown = [n for n in names if n not in available]
    if unknown:
        raise ValueError(f"--sequences: {unknown[0]!r} is not a {ds.name} train sequence with "
                         f"gt and these detections under {root}; there: {', '.join(available)}")
    detector = detector_for(args.detections)
    inputs = []
    for n in names:
        seq = available[n]
        inputs.append(fit_input(seq, detector.detect_sequence(seq), min_score))
    names = [i.name for i in inputs]
    model, uncertainty, summary = fit_model(inputs)
    out = Path(args.out)
    name = args.name or out.stem
    write_preset(out, name, model, provenance(ds.name, args.detections, min_score, names,
                                              _command_line()), uncertainty, summary,
                 header=f"gt-noise preset {name}: fitted by `harness detect fit` "
                        "(docs/detections.md)")
    m = model.misses
    print(f"fitted on {len(names)} sequences, {summary['frames']} frames, "
          f"{summary['gt_boxes']} gt boxes ({summary['matched']} detected), "
          f"{summary['clutter_chains']} clutter chains")
    print(f"  P(stay detected) intercept {m.stay[0]:+.2f}, P(recover) intercept "
          f"{m.recover[0]:+.2f}; box sigma {', '.join(f'{s:.3f}' for s in model.box.sigma)}, "
          f"rho {', '.join(f'{r:.2f}' for r in model.box.rho)}")
    print(f"wrote {out}: use --detections gt-noise:{out}")
    return 0


def cmd_validate(args: argparse.Namespace) -> int:
    from pathlib import Path

    from roadtrack.harness.bench.validate import format_validation, validate
    from roadtrack.harness.detection.cache import resolve_cache_dir

    ds, root, available, min_score = _real_sequences(args)
    if args.seeds < 1:
        raise ValueError("--seeds must be at least 1")
    tests = list(args.test_sequences or (available if args.loso else []))
    for flag, names in (("--test-sequences", tests), ("--fit-sequences",
                                                      args.fit_sequences or [])):
        unknown = [n for n in names if n not in available]
        if unknown:
            raise ValueError(f"{flag}: {unknown[0]!r} is not a {ds.name} train sequence with "
                             f"gt and these detections under {root}; there: "
                             f"{', '.join(available)}")
    if args.loso:
        if args.fit_sequences:
            raise ValueError("--loso fits on every other sequence: give --test-sequences "
                             "(or nothing), not --fit-sequences")
        folds = [([n for n in available if n != t], [t]) for t in tests]
    else:
        if not tests or not args.fit_sequences:
            raise ValueError("give --fit-sequences and --test-sequences (or --loso)")
        overlap = sorted(set(tests) & set(args.fit_sequences))
        if overlap:
            raise ValueError(f"{overlap[0]} is in both --fit-sequences and --test-sequences: "
                             "a held-out sequence must not be fitted on")
        folds = [(list(args.fit_sequences), tests)]
    cache = resolve_cache_dir(args.cache_dir, None)
    result = validate(ds, Path(root), available, folds, args.detections, min_score,
                      Path(args.out), cache, args.seeds, tuple(m.lower() for m in args.motion),
                      not args.no_tracking, _command_line())
    print(format_validation(result))
    if args.json:
        from roadtrack.harness.cli.run import write_json

        write_json(args.json, result)
    return 0


def cmd_detect(args: argparse.Namespace) -> int:
    from roadtrack.harness.cli.run import selected
    from roadtrack.harness.detection.cache import StageCache, resolve_cache_dir
    from roadtrack.harness.detection.stage import (
        caption,
        detect,
        detector_for,
        embed,
        make_embedder,
    )

    ds, root, config, split, names = selected(args, "detect")
    cache = StageCache(resolve_cache_dir(args.cache_dir, config.cache_dir))
    detector = detector_for(args.detections, args.seed, args.weights)
    embedder = make_embedder(args.embedder) if args.embedder else None
    print(f"{caption(detector)} on {ds.name}, cache {cache.root}")
    for name in names:
        seq = ds.load(root, name, split, fps=args.fps or config.fps(args.dataset))
        result = detect(seq, detector, cache)
        state = "reused cache entry" if result.reused else f"computed in {result.seconds:.2f} s"
        line = f"  {name:<18} {len(result.detections):>7} detections  {state}"
        if embedder is not None:
            features, reused = embed(seq, result, embedder, cache)
            line += f"; features {features.shape[1]}-d " + ("reused" if reused else "computed")
        print(line)
    return 0


def cmd_cache(args: argparse.Namespace) -> int:
    import json
    import time

    from roadtrack.datasets.atomic import write_text_atomic
    from roadtrack.harness.detection.cache import StageCache, parse_age, resolve_cache_dir

    cache = StageCache(resolve_cache_dir(args.cache_dir))
    if args.cache_command == "clear":
        older = parse_age(args.older_than) if args.older_than else None
        print(f"removed {cache.clear(older)} entries from {cache.root}")
        return 0
    entries = cache.entries()
    now = time.time()
    for e in entries:
        key = e.key if isinstance(e.key, dict) else {}
        source = key.get("source") or key.get("embedder")
        source = source if isinstance(source, dict) else {}
        name = "corrupt" if e.corrupt else str(source.get("detector") or source.get("embedder")
                                               or "?")
        seq = str(key.get("sequence", ""))
        print(f"{e.kind:<10} {e.hash}  {seq:<18} {name:<12} {e.bytes / 1024:8.1f} KiB  "
              f"{(now - e.created) / 3600:6.1f} h ago"
              + (f"  ({e.corrupt}; harness cache clear removes it)" if e.corrupt else ""))
    print(f"{len(entries)} entries in {cache.root}")
    if args.json:
        write_text_atomic(args.json, json.dumps([e.__dict__ for e in entries], indent=1,
                                                default=str) + "\n")
    return 0
