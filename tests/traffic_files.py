"""A synthetic traffic scene written in UA-DETRAC's and KITTI's own file formats, for tests
that run the harness end to end on those adapters (no licensed data: the scene is generated).

Synth agent types map to the benchmarks' classes: DETRAC car <- car, van <- three-wheeler,
bus <- bus/truck, others <- two-wheeler (pedestrians and bicycles are not annotated in
DETRAC); KITTI Car <- car, Van <- three-wheeler, Truck <- bus/truck, Pedestrian <- pedestrian,
Cyclist <- bicycle and two-wheeler.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from roadtrack.datasets.registry import get_dataset

DETRAC_OF_SYNTH = {5: "car", 4: "van", 6: "bus", 3: "others"}
KITTI_OF_SYNTH = {5: "Car", 4: "Van", 6: "Truck", 1: "Pedestrian", 2: "Cyclist", 3: "Cyclist"}


def scene(preset: str = "urban-30", frames: int = 60):
    """The first `frames` frames of a synth preset: (gt boxes, width, height)."""
    seq = get_dataset("synth").load("/nonexistent", preset, "train")
    gt = seq.gt.select((seq.gt.frame <= frames) & (seq.gt.conf != 0))
    return gt, seq.info.width, seq.info.height


def write_frames(folder: Path, names: list[str], width: int, height: int) -> None:
    """Plain grey frames (the size is what the adapters read from them)."""
    folder.mkdir(parents=True, exist_ok=True)
    image = np.full((height, width, 3), 90, np.uint8)
    for name in names:
        cv2.imwrite(str(folder / name), image)


def write_detrac(split_dir: Path, name: str, region: tuple[float, float, float, float],
                 frames: int = 60, images: int = 0) -> Path:
    """`<split_dir>/<name>.xml` with one ignored region, and `images` frames in `<name>/`."""
    gt, width, height = scene(frames=frames)
    keep = np.isin(gt.cls, list(DETRAC_OF_SYNTH))
    gt = gt.select(keep)
    lines = [f'<sequence name="{name}">',
             '  <sequence_attribute camera_state="unstable" sence_weather="sunny"/>',
             "  <ignored_region>",
             '    <box left="{}" top="{}" width="{}" height="{}"/>'.format(*region),
             "  </ignored_region>"]
    for f in range(1, frames + 1):
        rows = np.flatnonzero(gt.frame == f)
        lines.append(f'  <frame density="{len(rows)}" num="{f}">')
        lines.append("    <target_list>")
        for r in rows:
            x, y, w, h = (f"{v:.2f}" for v in gt.xywh[r])
            lines += [f'      <target id="{gt.id[r]}">',
                      f'        <box left="{x}" top="{y}" width="{w}" height="{h}"/>',
                      '        <attribute orientation="0" speed="1" trajectory_length="5" '
                      f'truncation_ratio="0" vehicle_type="{DETRAC_OF_SYNTH[int(gt.cls[r])]}"/>',
                      "      </target>"]
        lines += ["    </target_list>", "  </frame>"]
    lines.append("</sequence>")
    split_dir.mkdir(parents=True, exist_ok=True)
    path = split_dir / f"{name}.xml"
    path.write_text("\n".join(lines) + "\n")
    if images:
        write_frames(split_dir / name, [f"img{f:05d}.jpg" for f in range(1, images + 1)],
                     width, height)
    return path


def write_kitti(training: Path, name: str, dontcare: tuple[float, float, float, float],
                frames: int = 60, images: int = 0) -> Path:
    """`<training>/label_02/<name>.txt` with a DontCare region on every frame, a seqmap, and
    `images` frames in `image_02/<name>/` (KITTI's 0-based names)."""
    gt, width, height = scene(frames=frames)
    gt = gt.select(np.isin(gt.cls, list(KITTI_OF_SYNTH)))
    lines = []
    for f in range(1, frames + 1):
        for r in np.flatnonzero(gt.frame == f):
            x, y, w, h = gt.xywh[r]
            lines.append(f"{f - 1} {gt.id[r]} {KITTI_OF_SYNTH[int(gt.cls[r])]} 0 0 -10 "
                         f"{x:.6f} {y:.6f} {x + w:.6f} {y + h:.6f} -1 -1 -1 -1000 -1000 -1000 -10")
        left, top, right, bottom = dontcare
        lines.append(f"{f - 1} -1 DontCare -1 -1 -10 {left:.6f} {top:.6f} {right:.6f} "
                     f"{bottom:.6f} -1 -1 -1 -1000 -1000 -1000 -10")
    labels = training / "label_02"
    labels.mkdir(parents=True, exist_ok=True)
    path = labels / f"{name}.txt"
    path.write_text("\n".join(lines) + "\n")
    (training / "evaluate_tracking.seqmap.training").write_text(
        f"{name} empty 000000 {frames:06d}\n")
    if images:
        write_frames(training / "image_02" / name, [f"{f:06d}.png" for f in range(images)],
                     width, height)
    return path
