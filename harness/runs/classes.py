"""Classes from detections to outputs: which agent types the tracker sees, which class an
output track carries.

A detector reports either the dataset's own class ids (`Detector.class_map(seq)` is the
sequence's class map: gt-noise, a dataset's own detection files) or COCO ids (None: the
torchvision detectors). Agent types come from whichever it is; an output track's class is the
dataset's class of its last matched detection, through the agent type where the detector spoke
COCO, and -1 where the dataset is not scored by class (TRAF, MOT15, MOT16/17/20), so their
files stay as they were.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from roadtrack.datasets import kitti
from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.classes import KITTI_CLASS_MAP
from roadtrack.datasets.motfiles import write_results
from roadtrack.datasets.sequence import Sequence
from roadtrack.harness.detection.base import Detector
from roadtrack.harness.scoring.classwise import classwise_rules
from roadtrack.trackers.agents import AgentType, agent_types_from_classes


def agent_map(seq: Sequence, detector: Detector) -> dict[int, AgentType] | None:
    """class id -> agent type for the detections' class column (None: COCO ids)."""
    vocabulary = detector.class_map(seq)
    return None if vocabulary is None else vocabulary.agent_of()


def dataset_classes(outputs: Boxes, seq: Sequence, detector: Detector) -> Boxes:
    """`outputs` with `cls` in the dataset's class ids (-1: none, or not scored by class).

    MOT16/17/20 have a class map (their gt's classes give agent types) but are scored for
    pedestrians only, and TrackEval refuses their tracker files with a class above 1: their
    outputs keep -1, as before."""
    if classwise_rules(seq) is None:
        return replace(outputs, cls=np.full(len(outputs), -1, np.int64))
    if detector.class_map(seq) is not None:
        return outputs
    lookup = np.array([seq.classes.class_of_agent(int(a)) for a in AgentType], np.int64)
    cls = lookup[agent_types_from_classes(outputs.cls)]
    cls[outputs.cls < 0] = -1
    return replace(outputs, cls=cls)


def write_outputs(path: str | Path, outputs: Boxes, seq: Sequence) -> None:
    """A unit's outputs in its benchmark's tracker format, as TrackEval reads it: KITTI's own
    tracking format for KITTI (a track without a class is written `Misc`, which no class
    scores), MOTChallenge's everywhere else."""
    if seq.benchmark.upper() != "KITTI":
        write_results(path, outputs)
        return
    misc = KITTI_CLASS_MAP.id_of("misc")
    kitti.write_results(path, replace(outputs, cls=np.where(outputs.cls < 0, misc, outputs.cls)))
