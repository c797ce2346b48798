"""`harness regress` (CI): run a config and compare it with a committed baseline."""

from __future__ import annotations

import argparse
import json

from roadtrack.harness.cli import options


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("regress", help="run a config and compare it with a committed baseline: "
                       "accuracy to 1e-6, FPS ratios to constvel >= 0.8 x baseline; exit 1 if not")
    p.add_argument("--baseline", required=True, help="e.g. results/baselines/ci.json")
    options.add_config(p, default="the config(s) the baseline names")
    p.add_argument("--data-root", help="default: $ROADTRACK_DATA, else the config's data_root")
    options.add_cache(p, no_cache=False)
    p.add_argument("--update", action="store_true", help="write the baseline from this run "
                   "instead of comparing (the only way a baseline changes)")
    options.add_executor(p, default="serial")  # timings compared: one unit at a time
    p.set_defaults(func=cmd_regress)


def cmd_regress(args: argparse.Namespace) -> int:
    from roadtrack.harness.cli.run import execute
    from roadtrack.harness.report.regress import (
        compare,
        make_baseline,
        read_baseline,
        write_baseline,
    )
    from roadtrack.harness.runs.config import load_config

    baseline = None if args.update else read_baseline(args.baseline)
    # the baseline names one file as text, several (a config and fragments) as a list
    path = args.config or (baseline or {}).get("config")
    if path is None:
        raise ValueError("--update needs --config FILE")
    if isinstance(path, list) and len(path) == 1:
        path = path[0]
    run = execute(args, load_config(path))
    print(f"run folder: {run.folder} ({run.ran} of {len(run.units)} units run now)")
    if args.update:
        stamp = json.loads((run.folder / "fingerprint.json").read_text(encoding="utf-8"))
        write_baseline(args.baseline, make_baseline(run.metrics, path, stamp))
        print(f"baseline written: {args.baseline}")
        return 0
    report = compare(baseline, run.metrics)
    print(report.text())
    return 0 if report.ok else 1
