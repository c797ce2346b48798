"""Write a scene in MOTChallenge layout, so any MOT tool (TrackEval, the devkit) can read it.

`<out_root>/SYNTH/<split>/<name>/{seqinfo.ini, gt/gt.txt[, img1/000001.jpg ...]}`; gt is the
9-column MOT16 form `frame,id,x,y,w,h,conf,class,visibility` with class = agent type id.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from ..atomic import write_text_atomic
from ..boxes import Boxes
from ..sequence import check_split
from ..traf import seqinfo_text
from .generate import BENCHMARK, BOX_DECIMALS, VIS_DECIMALS, SynthScene, generate
from .presets import SceneSpec


def gt_text(gt: Boxes) -> str:
    """The gt as text, with as many decimals as the scene keeps (it reads back identical)."""
    rows = np.column_stack([gt.frame, gt.id, gt.xywh, gt.conf, gt.cls, gt.vis])
    box = f"%.{BOX_DECIMALS}f"
    text = io.StringIO()
    np.savetxt(text, rows, fmt=["%d", "%d", box, box, box, box, "%d", "%d",
                                f"%.{VIS_DECIMALS}f"], delimiter=",")
    return text.getvalue()


def export(scene: SynthScene | SceneSpec | str, out_root: str | Path, *, frames: bool = False,
           split: str = "train") -> Path:
    """Write `scene` (a SynthScene, a spec, or a preset name) and return its folder.

    frames=True also renders img1/ (OpenCV, a few ms a frame)."""
    if not isinstance(scene, SynthScene):
        scene = generate(scene)
    folder = Path(out_root) / BENCHMARK / check_split(split) / scene.name
    spec = scene.spec
    note = (f"written by roadtrack.datasets.synth: {spec.agents} agents a frame, view "
            f"{spec.view}, seed {spec.seed}; class = agent type id (1 pedestrian, 2 bicycle, "
            f"3 two-wheeler, 4 three-wheeler, 5 car, 6 bus/truck)")
    write_text_atomic(folder / "gt" / "gt.txt", gt_text(scene.gt))
    if frames:
        from .render import write_frames

        write_frames(scene, folder / scene.info.im_dir)
    write_text_atomic(folder / "seqinfo.ini", seqinfo_text(scene.info, note))
    return folder
