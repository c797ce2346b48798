"""Classes end to end: the dataset's class map -> detections -> agent types -> output class."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.classes import (
    DETRAC_CLASS_MAP,
    KITTI_CLASS_MAP,
    ClassMap,
    ClassSpec,
    class_map,
)
from roadtrack.datasets.motfiles import read_results, write_results
from roadtrack.datasets.registry import get_dataset
from roadtrack.datasets.rules import EvalRules
from roadtrack.datasets.seqinfo import SeqInfo
from roadtrack.datasets.sequence import Sequence
from roadtrack.harness.detection.gtnoise import GTNoise
from roadtrack.harness.runs.classes import agent_map, dataset_classes
from roadtrack.harness.runs.track import make_tracker, track_sequence
from roadtrack.trackers.agents import AgentType, agent_types


def _sequence(classes: ClassMap | None, length: int = 30) -> Sequence:
    """Four agents, each of one DETRAC class, moving right; `others` is tall and thin, which
    the shape rule would call a pedestrian."""
    frames, ids, boxes, cls = [], [], [], []
    shapes = {1: (60, 40), 2: (70, 50), 3: (120, 80), 4: (20, 60)}
    for f in range(1, length + 1):
        for k, (c, (w, h)) in enumerate(shapes.items()):
            frames.append(f)
            ids.append(k + 1)
            boxes.append([50 + 3 * f + 200 * k, 100, w, h])
            cls.append(c)
    gt = Boxes.sorted_by_frame(frame=np.array(frames), id=np.array(ids),
                               xywh=np.array(boxes, float), conf=np.ones(len(frames)),
                               cls=np.array(cls))
    info = SeqInfo("S", length, 960, 540, 25.0)
    return Sequence("S", "DETRAC", "train", Path("S.xml"), info, gt, EvalRules("DETRAC", None),
                    classes)


def test_class_map_validates_what_a_description_can_get_wrong() -> None:
    with pytest.raises(ValueError, match="declared twice"):
        class_map([(1, "car", "car"), (1, "van", "car")], scored=["car"])
    with pytest.raises(ValueError, match="unknown agent type 'lorry'"):
        ClassSpec(1, "truck", "lorry")
    with pytest.raises(ValueError, match="not a scored class"):
        class_map([(1, "car", "car"), (2, "van", "car")], scored=["car"],
                  distractors={"van": ("car",)})
    with pytest.raises(ValueError, match="unknown class 'lorry'"):
        DETRAC_CLASS_MAP.check_classes(["bus", "lorry"])
    with pytest.raises(ValueError, match="'van' is not scored"):
        KITTI_CLASS_MAP.check_classes(["car", "van"])
    assert DETRAC_CLASS_MAP.id_of("bus") == 3 and DETRAC_CLASS_MAP.name_of(4) == "others"


def test_agent_types_come_from_the_class_map_without_the_shape_rule() -> None:
    xywh = np.array([[0, 0, 20, 60], [0, 0, 20, 60], [0, 0, 20, 60]], float)
    types = agent_types(np.array([4, 3, -1]), xywh, mapping=DETRAC_CLASS_MAP.agent_of())
    # "others" is a class (agent unknown): not typed a pedestrian by its shape; no class: it is
    assert types.tolist() == [AgentType.UNKNOWN, AgentType.BUS_TRUCK, AgentType.PEDESTRIAN]


def test_simulated_detections_and_tracks_keep_the_dataset_classes() -> None:
    seq = _sequence(DETRAC_CLASS_MAP)
    detector = GTNoise(preset="clean", seed=0)
    dets = detector.detect_sequence(seq)
    assert set(np.unique(dets.cls)) <= {1, 2, 3, 4} and (dets.cls == 4).any()
    assert agent_map(seq, detector) == DETRAC_CLASS_MAP.agent_of()
    result = track_sequence(make_tracker("constvel"), seq.name, dets, seq.info.length,
                            agent_of=agent_map(seq, detector))
    out = dataset_classes(result.outputs, seq, detector)
    assert len(out) > 0
    # each output track carries the class of the gt agent it follows (box x tells which)
    expected = 1 + ((out.xywh[:, 0] - 50) // 200).astype(int)
    assert np.array_equal(out.cls, expected)


def test_a_dataset_without_classes_writes_no_class() -> None:
    seq = _sequence(None)
    detector = GTNoise(preset="clean", seed=0)
    dets = detector.detect_sequence(seq)
    assert agent_map(seq, detector) is None  # without a class map: the legacy COCO path
    result = track_sequence(make_tracker("constvel"), seq.name, dets, seq.info.length,
                            agent_of=agent_map(seq, detector))
    assert (dataset_classes(result.outputs, seq, detector).cls == -1).all()


def test_coco_detections_reach_the_dataset_classes_through_agent_types() -> None:
    class Coco(GTNoise):  # a detector speaking COCO ids (as Mask R-CNN does)
        name = "coco-test"

        def class_map(self, seq):
            return None

    seq = _sequence(DETRAC_CLASS_MAP)
    outputs = Boxes.sorted_by_frame(frame=np.array([1, 1, 1, 1]), id=np.array([1, 2, 3, 4]),
                                    xywh=np.ones((4, 4)), conf=np.ones(4),
                                    cls=np.array([3, 6, 1, -1]))  # COCO car, bus, person, none
    got = dataset_classes(outputs, seq, Coco(preset="clean"))
    assert got.cls.tolist() == [1, 3, -1, -1]  # car, bus; DETRAC has no pedestrian class


def test_results_carry_the_class_column(tmp_path) -> None:
    boxes = Boxes.sorted_by_frame(frame=np.array([1, 2]), id=np.array([5, 5]),
                                  xywh=np.array([[1, 2, 3, 4], [2, 3, 4, 5]], float),
                                  conf=np.ones(2), cls=np.array([3, -1]))
    path = tmp_path / "S.txt"
    write_results(path, boxes)
    assert path.read_text().splitlines()[0] == "1,5,1.000,2.000,3.000,4.000,1,3,-1,-1"
    assert read_results(path, classes=True).cls.tolist() == [3, -1]
    assert read_results(path).cls.tolist() == [-1, -1]  # MOT15's world x: never a class
    path.write_text("1,5,1,2,3,4,1,2.5,-1,-1\n")
    with pytest.raises(ValueError, match=r"S.txt:1: class \(8th value\)"):
        read_results(path, classes=True)


def test_synth_sequences_have_their_agent_classes() -> None:
    seq = get_dataset("synth").load("/nonexistent", "dense-100", "train")
    assert seq.classes is not None and seq.classes.name_of(4) == "three_wheeler"
    assert set(np.unique(seq.gt.cls)) <= {c.id for c in seq.classes.classes}
