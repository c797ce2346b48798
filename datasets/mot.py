"""MOTChallenge layout: `<root>/<BENCH>/<split>/<SEQ>/{seqinfo.ini, gt/gt.txt, det/*.txt, img1/}`.

Used for MOT15, MOT16, MOT17, MOT20 and for TRAF once exported to this layout. Test splits have
no public gt: their sequences load with `gt=None` and are scored by the benchmark server only.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from .boxes import Boxes
from .classes import MOT_CLASS_MAP, SYNTH_CLASS_MAP
from .folders import sequence_dirs
from .motfiles import read_detections, read_gt
from .rules import rules_for
from .seqinfo import PLAIN_LENGTH, check_length, infer_seqinfo, read_seqinfo
from .sequence import Sequence, check_split
from .textio import DataError

# Test sequences of each benchmark (motchallenge.net). Their gt is not public; naming one under
# train is a mistake worth a clear message. MOT17 names carry a detector suffix (-DPM, ...).
_MOT16_TEST = ("01", "03", "06", "07", "08", "12", "14")
KNOWN_TEST_SEQUENCES: dict[str, frozenset[str]] = {
    "MOT15": frozenset(
        {
            "ADL-Rundle-1",
            "ADL-Rundle-3",
            "AVG-TownCentre",
            "ETH-Crossing",
            "ETH-Jelmoli",
            "ETH-Linthescher",
            "KITTI-16",
            "KITTI-19",
            "PETS09-S2L2",
            "TUD-Crossing",
            "Venice-1",
        }
    ),
    "MOT16": frozenset(f"MOT16-{n}" for n in _MOT16_TEST),
    "MOT17": frozenset(f"MOT17-{n}" for n in _MOT16_TEST),
    "MOT20": frozenset(f"MOT20-{n}" for n in ("04", "06", "07", "08")),
}
CLASS_BENCHMARKS = ("MOT16", "MOT17", "MOT20")  # gt must have the 9-column class layout
# The class map of a benchmark's gt class column (MOT15 and TRAF have none).
CLASS_MAPS = {**dict.fromkeys(CLASS_BENCHMARKS, MOT_CLASS_MAP), "SYNTH": SYNTH_CLASS_MAP}


def known_test_sequences(benchmark: str) -> frozenset[str]:
    return KNOWN_TEST_SEQUENCES.get(benchmark.upper(), frozenset())


def is_known_test_sequence(benchmark: str, name: str) -> bool:
    base = name[:8] if benchmark.upper() == "MOT17" else name  # MOT17-01-FRCNN -> MOT17-01
    return base in known_test_sequences(benchmark)


def split_dir(root: str | Path, benchmark: str, split: str) -> Path:
    return Path(root) / benchmark.upper() / check_split(split)


def list_sequences(root: str | Path, benchmark: str, split: str) -> list[str]:
    """Names of the sequence folders under `<root>/<BENCH>/<split>/`, sorted."""
    folder = split_dir(root, benchmark, split)
    if not folder.is_dir():
        raise DataError(
            folder,
            f"no such folder: expected the {benchmark.upper()} {split} "
            f"sequences as {folder}/<SEQ>/ (MOTChallenge layout)",
        )
    return [p.name for p in sequence_dirs(folder)]


def find_sequence(root: str | Path, benchmark: str, split: str, name: str) -> Path:
    """The folder of one sequence, or a DataError that says why it is not there."""
    folder = split_dir(root, benchmark, split)
    bench = benchmark.upper()
    if split == "train" and is_known_test_sequence(bench, name):
        test_folder = split_dir(root, bench, "test") / name
        where = (
            f"; its folder is at {test_folder}"
            if test_folder.is_dir()
            else f"; put it under {test_folder.parent}/"
        )
        raise DataError(
            folder / name,
            f"{name} is a {bench} test sequence: its gt is not public, so it can only be scored "
            f"by the benchmark server (server only); load it with split='test'{where}",
        )
    path = folder / name
    if not path.is_dir():
        present = list_sequences(root, bench, split)
        listing = ", ".join(present) if present else "none"
        raise DataError(path, f"no such sequence folder; {bench} {split} has: {listing}")
    return path


def _gt_columns(path: Path) -> tuple[int, int]:
    """(number of values, line number) of the first data line: read_gt checks the rest agree."""
    with open(path, encoding="utf-8-sig") as handle:
        for number, raw in enumerate(handle, start=1):
            if raw.strip():
                parts = raw.strip().split(",") if "," in raw else raw.split()
                if len(parts) > 1 and parts[-1].strip() == "":
                    parts = parts[:-1]
                return len(parts), number
    return 0, 1


def _read_all_detections(folder: Path) -> list[Boxes]:
    return [read_detections(p) for p in sorted((folder / "det").glob("*.txt")) if p.is_file()]


def _last_frame_seen(folder: Path, gt: Boxes | None, im_dir: str) -> tuple[int, str]:
    """(last frame, where it was seen) over gt, every det file and the images in `im_dir`."""
    boxes = [b for b in (gt, *_read_all_detections(folder)) if b is not None and len(b)]
    last_box = max((int(b.frame.max()) for b in boxes), default=0)
    image_dir = folder / im_dir
    images = sum(1 for p in image_dir.iterdir() if p.is_file()) if image_dir.is_dir() else 0
    return max(last_box, images), f"last frame with a box {last_box}, {images} images"


def load_sequence(
    path: str | Path, benchmark: str, split: str, fps: float | None = None
) -> Sequence:
    """Load one MOTChallenge sequence folder: meta data, gt (if any); detections stay lazy.

    Without seqinfo.ini, length and size are inferred from gt, detections and images (with an
    InferredInfoWarning). `fps`, if given, overrides the file's frame rate.
    """
    path = Path(path)
    bench = benchmark.upper()
    rules = rules_for(bench)
    check_split(split)
    if not path.is_dir():
        state = "sequence folder not found" if not path.exists() else "is not a folder"
        raise DataError(path, state)

    gt_path = path / "gt" / "gt.txt"
    has_gt_file = gt_path.is_file()
    if has_gt_file and bench in CLASS_BENCHMARKS:
        ncols, line = _gt_columns(gt_path)
        if ncols not in (0, 9):  # 0: empty, read_gt says so
            raise DataError(
                gt_path,
                f"{bench} requires the 9-column gt layout with classes "
                f"(frame,id,x,y,w,h,conf,class,visibility), found {ncols} values",
                line,
            )

    seqinfo_path = path / "seqinfo.ini"
    if seqinfo_path.exists():
        info = read_seqinfo(seqinfo_path)
        if fps is not None:
            info = replace(info, fps=float(fps))
        gt = read_gt(gt_path, length=info.length) if has_gt_file else None
        if info.length > PLAIN_LENGTH:  # only then is the data read to back it
            check_length(seqinfo_path, info.length, *_last_frame_seen(path, gt, info.im_dir))
    else:
        gt = read_gt(gt_path) if has_gt_file else None
        image_dir = path / "img1"
        images = sorted(image_dir.glob("*.jpg")) if image_dir.is_dir() else []
        info = infer_seqinfo(
            path.name, [gt, *_read_all_detections(path)], images, fps, benchmark=bench
        )
    return Sequence(path.name, bench, split, path, info, gt, rules, CLASS_MAPS.get(bench))
