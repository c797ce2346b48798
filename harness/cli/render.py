"""`harness render`: a run's tracks drawn with their ids on the sequences' frames."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from roadtrack.harness.cli import options


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("render", help="draw a run's tracks with their ids on the sequences' "
                       "frames (PNG frames, or an MP4 each)")
    p.add_argument("run", help="the run folder (results/runs/<id>)")
    p.add_argument("--sequences", type=options.csv_list, required=True,
                   help="comma-separated sequences of the run")
    p.add_argument("--experiment", help="default: the only one that has the sequences")
    p.add_argument("--variant", help="default: simcai, else the first")
    p.add_argument("--mp4", action="store_true", help="one MP4 per sequence instead of PNGs")
    p.add_argument("--gt", action="store_true", help="also draw ground truth (thin white)")
    p.add_argument("--out", help="folder written under: <out>/<SEQ>/ (PNGs) or <out>/<SEQ>.mp4 "
                   "(default: <run>/render/<experiment>/<variant>)")
    p.add_argument("--data-root", help="default: the data root the run used")
    p.set_defaults(func=cmd_render)


def _pick(folder: Path, records: list[dict[str, Any]], sequence: str, experiment: str | None,
          variant: str | None) -> dict[str, Any]:
    from roadtrack.datasets.textio import DataError

    mine = [r for r in records if r["sequence"] == sequence
            and (experiment is None or r["experiment"] == experiment)]
    if not mine:
        raise DataError(folder, f"no unit of sequence {sequence!r}"
                        + (f" in experiment {experiment!r}" if experiment else ""))
    experiments = sorted({r["experiment"] for r in mine})
    if len(experiments) > 1:
        raise ValueError(f"{sequence} is in experiments {', '.join(experiments)}: "
                         "choose one with --experiment")
    variants = [r["variant"] for r in mine]
    chosen = variant or ("simcai" if "simcai" in variants else variants[0])
    if chosen not in variants:
        raise ValueError(f"no variant {chosen!r}; this run has {', '.join(variants)}")
    return next(r for r in mine if r["variant"] == chosen)


def cmd_render(args: argparse.Namespace) -> int:
    import yaml

    from roadtrack.datasets.textio import DataError
    from roadtrack.harness.report.render import render_tracks
    from roadtrack.harness.runs.experiments import slug
    from roadtrack.harness.runs.units import load_sequence
    from roadtrack.harness.scoring.score import read_tracker_file

    folder = Path(args.run)
    spec_path = folder / "config.yaml"
    if not spec_path.is_file():
        raise DataError(folder, "not a run folder (no config.yaml)")
    spec = yaml.safe_load(spec_path.read_text(encoding="utf-8"))
    records = [json.loads(p.read_text(encoding="utf-8"))
               for p in sorted((folder / "units").glob("*.json"))]
    picked = [_pick(folder, records, s, args.experiment, args.variant) for s in args.sequences]
    root = args.data_root or spec["data_root"]
    for record in picked:  # all checked before anything is drawn
        seq = load_sequence(record["dataset"], str(root), record["sequence"], record["split"],
                            None)
        if not seq.images:
            raise DataError(seq.path, f"{seq.name} has no frames (img1/) to draw on")
    for record in picked:
        seq = load_sequence(record["dataset"], str(root), record["sequence"], record["split"],
                            None)
        outputs = read_tracker_file(folder / record["outputs"], seq.benchmark,
                                    seq.info.length, classes=seq.classes is not None)
        base = (Path(args.out) if args.out else
                folder / "render" / record["experiment"] / slug(record["variant"]))
        out = base / (f"{seq.name}.mp4" if args.mp4 else seq.name)
        by_frame = {seq.frame_of(p): p for p in seq.images}
        images = [by_frame.get(f) for f in range(1, seq.info.length + 1)]
        written = render_tracks(images, outputs, out, mp4=args.mp4, fps=seq.info.fps or 10.0,
                                gt=seq.gt if args.gt else None, classes=seq.classes,
                                ignored=seq.ignored)
        print(f"{seq.name}: {len(written)} file(s) written: {out}")
    return 0
