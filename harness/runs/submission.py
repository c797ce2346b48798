"""Tracker outputs in the layout TrackEval and the MOTChallenge server read unchanged.

`<results>/<BENCH>-<split>/<tracker>/data/<SEQ>.txt`, plus, for test splits (KITTI-16 and
every other sequence without public gt), the zip the benchmark server takes: the same files,
flat. Their scores come from the server only; nothing here invents them.
"""

from __future__ import annotations

import os
import zipfile
from collections.abc import Mapping
from pathlib import Path

from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.motfiles import write_results


def results_dir(results_root: str | Path, benchmark: str, split: str, tracker: str) -> Path:
    return Path(results_root) / f"{benchmark.upper()}-{split}" / tracker / "data"


def write_outputs(
    outputs: Mapping[str, Boxes], results_root: str | Path, benchmark: str, split: str,
    tracker: str,
) -> Path:
    """Write one `<SEQ>.txt` per sequence; return the folder (`harness score --tracker-dir`)."""
    folder = results_dir(results_root, benchmark, split, tracker)
    for name, boxes in outputs.items():
        write_results(folder / f"{name}.txt", boxes)
    return folder


def write_submission(
    outputs: Mapping[str, Boxes], results_root: str | Path, benchmark: str, split: str,
    tracker: str,
) -> Path:
    """Write the outputs and zip them (flat `<SEQ>.txt` entries) for the benchmark server."""
    folder = write_outputs(outputs, results_root, benchmark, split, tracker)
    return zip_submission(folder, list(outputs), tracker, f"{benchmark.upper()}-{split}")


def zip_submission(folder: Path, names: list[str], tracker: str, bench_split: str) -> Path:
    """Zip `<SEQ>.txt` files of `folder` flat, beside it, as the benchmark server takes them."""
    archive = folder.parent / f"{tracker}-{bench_split}.zip"
    tmp = archive.with_name(f".{archive.name}.{os.getpid()}.tmp")
    with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name in sorted(names):
            zf.write(folder / f"{name}.txt", arcname=f"{name}.txt")
    tmp.replace(archive)
    return archive
