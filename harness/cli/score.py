"""`harness score`: tracker outputs in MOTChallenge format against gt, devkit-exact."""

from __future__ import annotations

import argparse

from roadtrack.harness.cli import options


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "score",
        help="score tracker outputs (MOTChallenge format) with CLEAR, Identity and HOTA",
        description="Score <tracker-dir>/<SEQ>.txt against <gt-root>/<SEQ>/gt/gt.txt with the "
        "benchmark's preprocessing; numbers equal the MOTChallenge devkit and TrackEval 1.3.0.",
    )
    p.add_argument("--benchmark", required=True, type=str.upper,
                   help="MOT15, MOT16, MOT17, MOT20, TRAF, SYNTH, DETRAC, KITTI, or a "
                   "dataset of your own (described by <root>/<NAME>/dataset.yaml, "
                   "docs/datasets.md)")
    p.add_argument("--gt-root", required=True, help="split folder holding <SEQ>/gt/gt.txt "
                   "(TRAF: also a folder of raw <SEQ>_gt.txt files; DETRAC: <SEQ>.xml; "
                   "KITTI: training/ or its label_02/)")
    p.add_argument("--tracker-dir", required=True, help="folder holding <SEQ>.txt (KITTI: in "
                   "KITTI's tracking format, as TrackEval reads it, or MOTChallenge's)")
    p.add_argument("--sequences", type=options.csv_list, help="comma-separated subset")
    p.add_argument("--classes", type=options.csv_list, help="score these classes one by one "
                   "(e.g. car,pedestrian), with TrackEval's class averages; default for a "
                   "benchmark with classes (DETRAC, KITTI, yours): every scored class")
    options.add_json(p, "{sequences, combined} (with classes: also classes, class_averages)")
    p.add_argument("--csv", metavar="PATH", help="also write the table as CSV to PATH")
    p.add_argument("--quiet", action="store_true", help="do not print the table")
    p.set_defaults(func=cmd_score)


def cmd_score(args: argparse.Namespace) -> int:
    from roadtrack.datasets.registry import find_benchmark
    from roadtrack.datasets.rules import CLASSWISE_RULES, rules_for

    find_benchmark(args.benchmark, args.gt_root)  # a dataset of one's own registers its rules
    rules = CLASSWISE_RULES.get(args.benchmark)
    if args.classes or (rules is not None and rules.primary):
        return _classwise(args)
    from roadtrack.harness.scoring.report import format_table, write_csv
    from roadtrack.harness.scoring.score import load_folder_inputs, score

    inputs = load_folder_inputs(args.benchmark, args.gt_root, args.tracker_dir, args.sequences)
    scores = score(inputs.sequences, rules_for(args.benchmark))
    scores.server_only = inputs.server_only
    return _report(args, scores, format_table, write_csv)


def _report(args: argparse.Namespace, scores, formatted, write_csv) -> int:
    """The table on stdout (unless --quiet), --json and --csv: one way for either scoring."""
    from roadtrack.harness.scoring.report import write_json

    if not args.quiet:
        print(formatted(scores))
    if args.json:
        write_json(scores, args.json)
    if args.csv:
        write_csv(scores, args.csv)
    return 0


def _classwise(args: argparse.Namespace) -> int:
    """Class by class (TrackEval's Kitti2DBox rules), the top rows detection-averaged."""
    from roadtrack.harness.scoring.classwise import load_classwise_inputs, score_classwise
    from roadtrack.harness.scoring.report import format_classwise, write_classwise_csv

    inputs, server_only, rules = load_classwise_inputs(args.benchmark, args.gt_root,
                                                       args.tracker_dir, args.sequences)
    scores = score_classwise(inputs, rules, args.classes)
    scores.server_only = server_only
    return _report(args, scores, format_classwise, write_classwise_csv)
