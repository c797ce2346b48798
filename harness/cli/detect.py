"""`harness detect` fills the detection (and feature) cache; `harness cache` lists or clears it."""

from __future__ import annotations

import argparse

from roadtrack.harness.cli import options


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("detect", help="fill the detection (and feature) cache ahead of time")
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

    p = sub.add_parser("cache", help="list or clear the detection and feature cache")
    csub = p.add_subparsers(dest="cache_command", required=True, metavar="{ls,clear}")
    lp = csub.add_parser("ls", help="one line per entry: kind, sequence, source, size, age")
    options.add_json(lp, "the entries")
    options.add_cache(lp, no_cache=False)
    cp = csub.add_parser("clear", help="delete entries")
    cp.add_argument("--older-than", help="only entries older than this (90s, 30m, 12h, 7d)")
    options.add_cache(cp, no_cache=False)
    p.set_defaults(func=cmd_cache)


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
