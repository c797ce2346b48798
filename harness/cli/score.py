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
                   choices=["MOT15", "MOT16", "MOT17", "MOT20", "TRAF", "SYNTH"])
    p.add_argument("--gt-root", required=True, help="split folder holding <SEQ>/gt/gt.txt "
                   "(for TRAF also a folder of raw <SEQ>_gt.txt files)")
    p.add_argument("--tracker-dir", required=True, help="folder holding <SEQ>.txt")
    p.add_argument("--sequences", type=options.csv_list, help="comma-separated subset")
    options.add_json(p, "{sequences, combined}")
    p.add_argument("--csv", metavar="PATH", help="also write the table as CSV to PATH")
    p.add_argument("--quiet", action="store_true", help="do not print the table")
    p.set_defaults(func=cmd_score)


def cmd_score(args: argparse.Namespace) -> int:
    from roadtrack.datasets.rules import rules_for
    from roadtrack.harness.scoring.report import format_table, write_csv, write_json
    from roadtrack.harness.scoring.score import load_folder_inputs, score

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
