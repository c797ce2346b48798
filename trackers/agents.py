"""Agent types of heterogeneous traffic and how a track gets one (shared/docs/simcai.md).

Types come from the detector's class where there is one (COCO ids below), else `unknown`,
which has generic parameters. Per-type parameters (radius factor, max speed, interaction
distances) live with the motion models that use them.
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np


class AgentType(IntEnum):
    UNKNOWN = 0
    PEDESTRIAN = 1
    BICYCLE = 2
    TWO_WHEELER = 3  # motorcycle, scooter
    THREE_WHEELER = 4  # auto-rickshaw
    CAR = 5
    BUS_TRUCK = 6


AGENT_TYPES = tuple(t.name.lower() for t in AgentType)

# COCO category ids (as torchvision's detectors number them) -> agent type.
COCO_TO_AGENT = {
    1: AgentType.PEDESTRIAN,  # person
    2: AgentType.BICYCLE,
    3: AgentType.CAR,
    4: AgentType.TWO_WHEELER,  # motorcycle
    6: AgentType.BUS_TRUCK,  # bus
    8: AgentType.BUS_TRUCK,  # truck
}


def agent_types_from_classes(classes: np.ndarray, mapping: dict[int, AgentType] | None = None
                             ) -> np.ndarray:
    """Agent type per detection from a class id column (-1 or unmapped: UNKNOWN)."""
    mapping = COCO_TO_AGENT if mapping is None else mapping
    lookup = np.zeros(max(mapping, default=0) + 2, np.int64)
    for cls, agent in mapping.items():
        lookup[cls] = int(agent)
    classes = np.asarray(classes, np.int64)
    known = (classes >= 0) & (classes < len(lookup))
    out = np.zeros(len(classes), np.int64)
    out[known] = lookup[classes[known]]
    return out


def parse_agent_type(name: str) -> AgentType:
    try:
        return AgentType[name.upper()]
    except KeyError:
        raise ValueError(f"unknown agent type {name!r}; known: {', '.join(AGENT_TYPES)}") from None


# Box-geometry rule for detections without a class (shared/docs/simcai.md, "Agent types"),
# on the aspect ratio alone: without a camera model size says nothing about depth.
#   h / w >= 2.0          pedestrian   (upright person)
#   1.3 <= h / w < 2.0    two_wheeler  (a rider on a bicycle or motorcycle)
#   w / h >= 1.2          car          (wider than tall: cars, rickshaws, buses seen from the side)
#   otherwise             unknown      (generic parameters)
PEDESTRIAN_MIN_ASPECT = 2.0
TWO_WHEELER_MIN_ASPECT = 1.3
CAR_MIN_WIDTH_RATIO = 1.2


def agent_types_from_boxes(xywh: np.ndarray) -> np.ndarray:
    """Agent type per box (x, y, w, h) from its aspect ratio (the rule above)."""
    xywh = np.asarray(xywh, np.float64).reshape(-1, 4)
    w, h = np.maximum(xywh[:, 2], 1e-9), np.maximum(xywh[:, 3], 1e-9)
    out = np.full(len(xywh), int(AgentType.UNKNOWN), np.int64)
    out[h / w >= TWO_WHEELER_MIN_ASPECT] = int(AgentType.TWO_WHEELER)
    out[h / w >= PEDESTRIAN_MIN_ASPECT] = int(AgentType.PEDESTRIAN)
    out[w / h >= CAR_MIN_WIDTH_RATIO] = int(AgentType.CAR)
    return out


def agent_types(classes: np.ndarray, xywh: np.ndarray, geometry: bool = True,
                mapping: dict[int, AgentType] | None = None) -> np.ndarray:
    """The type of the detection's class where `mapping` (COCO ids by default) has it, else
    (if `geometry`) the box rule, else unknown. A class mapped to `unknown` (a dataset's
    "others") stays unknown: the shape rule is only for detections without a known class."""
    mapping = COCO_TO_AGENT if mapping is None else mapping
    classes = np.asarray(classes, np.int64)
    types = agent_types_from_classes(classes, mapping)
    if geometry:
        unclassed = ~np.isin(classes, np.fromiter(mapping, np.int64, len(mapping)))
        types[unclassed] = agent_types_from_boxes(np.asarray(xywh)[unclassed])
    return types


def per_type_table(defaults: dict[str, float], overrides: dict[str, dict] | None,
                   model: str) -> dict[str, np.ndarray]:
    """{key: (n_types,) array} from scalar defaults and {type name: {key: value}} overrides.

    Unknown type names or keys are a ValueError naming them and the model.
    """
    table = {key: np.full(len(AgentType), float(value)) for key, value in defaults.items()}
    for name, values in (overrides or {}).items():
        agent = parse_agent_type(str(name))
        for key, value in dict(values).items():
            if key not in table:
                raise ValueError(f"{model}: type_params[{name!r}] has no parameter {key!r}; "
                                 f"per-type parameters: {', '.join(sorted(table))}")
            if not np.isfinite(float(value)) or float(value) < 0:
                raise ValueError(f"{model}: type_params[{name!r}][{key!r}] must be >= 0")
            table[key][int(agent)] = float(value)
    return table
