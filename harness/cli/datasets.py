"""`harness datasets list|verify|export-traf|export-synth`: what is on disk, and exports."""

from __future__ import annotations

import argparse
from pathlib import Path

from roadtrack.harness.cli import options

EXIT_PROBLEMS = 1  # verify found problems: a check failed, not bad input


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("datasets", help="list the known datasets, verify one on disk, export")
    dsub = p.add_subparsers(dest="datasets_command", required=True,
                            metavar="{list,verify,export-traf,export-synth}")
    lp = dsub.add_parser("list", help="known datasets and whether they are under the data root")
    options.add_data(lp)
    vp = dsub.add_parser("verify", help="per sequence: frames, size, gt boxes and ids, density, "
                         "detections, images, and every problem found (exit 1 if any)")
    vp.add_argument("dataset", help="dataset name, e.g. mot17, mot15, traf, or one described "
                    "by <data root>/<NAME>/dataset.yaml (docs/datasets.md)")
    vp.add_argument("--split", default="train", choices=["train", "test"])
    vp.add_argument("--sequences", type=options.csv_list, help="comma-separated sequence names")
    options.add_data(vp)
    vp.add_argument("--fps", type=options.positive_float, help="frame rate where the files "
                    "have none (TRAF; default: the config's, else 30)")
    options.add_json(vp, "the report")
    ep = dsub.add_parser("export-traf", help="write TRAF's raw gt in MOTChallenge layout "
                         "(<out>/TRAF/train/<SEQ>/{gt/gt.txt, seqinfo.ini})")
    options.add_data(ep)
    ep.add_argument("--fps", type=options.positive_float,
                    help="frame rate to record (default: config, else 30)")
    ep.add_argument("--out", required=True, help="data root to write TRAF/train/ under")
    sp = dsub.add_parser("export-synth", help="write a synthetic scene in MOTChallenge layout "
                         "(<out>/SYNTH/train/<SEQ>/{gt/gt.txt, seqinfo.ini[, img1/]}); run on "
                         "it with --data-root <out>")
    sp.add_argument("--preset", required=True, type=options.csv_list,
                    help="preset name(s), e.g. dense-100 (add -seedN for another seed)")
    sp.add_argument("--frames", action="store_true", help="also render the frames (img1/), "
                    "so image detectors and embedders can run on them")
    sp.add_argument("--out", required=True, help="data root to write SYNTH/train/ under")
    p.set_defaults(func=cmd_datasets)


def cmd_datasets(args: argparse.Namespace) -> int:
    from roadtrack.datasets import registry
    from roadtrack.datasets.traf import export_traf
    from roadtrack.datasets.verify import format_reports, reports_to_dicts, verify
    from roadtrack.harness.runs.config import load_config

    if args.datasets_command == "export-synth":
        from roadtrack.datasets.synth import export, preset
        from roadtrack.datasets.synth.generate import parse_name

        for name in args.preset:
            base, seed = parse_name(name)
            folder = export(preset(base, seed=seed), args.out, frames=args.frames)
            print(f"wrote {folder}")
        return 0
    registry.discover(args.data_root)  # datasets described under --data-root, for the config
    config = load_config(args.config)
    if args.datasets_command == "list":
        root = registry.resolve_data_root(args.data_root, config.data_root, must_exist=False)
        for name in registry.dataset_names(root):
            dataset = registry.get_dataset(name, root)
            here = "found" if root.is_dir() and dataset.available(root) else "not found"
            print(f"{name:<8} {here:<10} {dataset.describe()}")
        for error in registry.scan_descriptions(root).broken.values():
            print(f"{'?':<8} {'unreadable':<10} {error}")
        print(f"data root: {root}")
        return 0
    if args.datasets_command == "export-traf":
        root = registry.resolve_data_root(args.data_root, config.data_root, must_exist=True)
        written = export_traf(root, args.out, fps=args.fps or config.fps("traf"))
        print(f"wrote {len(written)} sequences under {Path(args.out) / 'TRAF' / 'train'}")
        return 0
    root = registry.resolve_data_root(args.data_root, config.data_root, must_exist=False)
    dataset = registry.get_dataset(args.dataset, root)  # an unknown name fails before any read
    if dataset.needs_data_root:
        root = registry.resolve_data_root(args.data_root, config.data_root, must_exist=True)
    reports = verify(root, dataset, split=args.split, sequences=args.sequences,
                     fps=args.fps or config.fps(args.dataset))
    print(format_reports(reports))
    if args.json:
        import json

        from roadtrack.datasets.atomic import write_text_atomic

        write_text_atomic(args.json, json.dumps(reports_to_dicts(reports), indent=2) + "\n")
    bad = [r.name for r in reports if not r.ok]
    if bad:
        print(f"{len(bad)} of {len(reports)} sequences have problems: {', '.join(bad)}")
        return EXIT_PROBLEMS
    return 0
