"""A dataset's classes: id in its files -> name -> agent type, and which classes are scored.

Every dataset with classes hands its sequences one `ClassMap`, and everything downstream reads
classes through it: simulated detections keep the gt's class ids, the tracker's agent types
come from `agent_of`, tracker outputs carry the class id in the MOTChallenge class column, and
the class-wise scorer evaluates `scored` classes, forgiving tracker boxes on a scored class's
`distractors` (TrackEval's KITTI rule: a tracker box matched to a van is neither TP nor FP for
the car class).
"""

from __future__ import annotations

import hashlib
import json
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from roadtrack.trackers.agents import AGENT_TYPES, AgentType, parse_agent_type

NAME = re.compile(r"^[a-z][a-z0-9_]*$")


@dataclass(frozen=True)
class ClassSpec:
    """One class: `id` in the files' class column, lower-case `name`, tracker `agent` type."""

    id: int
    name: str
    agent: str = "unknown"

    def __post_init__(self) -> None:
        if isinstance(self.id, bool) or not isinstance(self.id, int) or self.id < 0:
            raise ValueError(f"class {self.name!r}: id must be a whole number >= 0, "
                             f"got {self.id!r}")
        if not isinstance(self.name, str) or not NAME.match(self.name):
            raise ValueError(f"class id {self.id}: name must be lower case letters, digits and "
                             f"'_', starting with a letter, got {self.name!r}")
        if self.agent not in AGENT_TYPES:
            raise ValueError(f"class {self.name!r}: unknown agent type {self.agent!r}; known: "
                             f"{', '.join(AGENT_TYPES)}")


@dataclass(frozen=True)
class ClassMap:
    """The classes of a dataset, the scored ones, and each scored class's distractor classes."""

    classes: tuple[ClassSpec, ...]
    scored: tuple[str, ...]
    distractors: Mapping[str, tuple[str, ...]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        ids = [c.id for c in self.classes]
        names = [c.name for c in self.classes]
        for what, values in (("id", ids), ("name", names)):
            repeated = sorted({v for v in values if values.count(v) > 1}, key=str)
            if repeated:
                raise ValueError(f"class {what} {repeated[0]!r} is declared twice")
        if not self.scored:
            raise ValueError("no class is scored: name at least one in `scored`")
        for name in self.scored:
            self._check_name(name, "scored")
        for name, others in self.distractors.items():
            self._check_name(name, "distractors")
            if name not in self.scored:
                raise ValueError(f"distractors of {name!r}: {name!r} is not a scored class")
            for other in others:
                self._check_name(other, f"distractors of {name!r}")
                if other == name:
                    raise ValueError(f"{name!r} cannot be a distractor of itself")
        object.__setattr__(self, "distractors", MappingProxyType(
            {k: tuple(v) for k, v in self.distractors.items()}))

    def _check_name(self, name: str, where: str) -> None:
        if name not in self.names:
            raise ValueError(f"{where}: unknown class {name!r}; classes: {', '.join(self.names)}")

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.classes)

    def id_of(self, name: str) -> int:
        """The id of class `name` (a ValueError naming the classes if there is none)."""
        for c in self.classes:
            if c.name == name:
                return c.id
        raise ValueError(f"unknown class {name!r}; classes: {', '.join(self.names)}")

    def name_of(self, class_id: int) -> str:
        for c in self.classes:
            if c.id == class_id:
                return c.name
        raise ValueError(f"unknown class id {class_id}; ids: "
                         f"{', '.join(str(c.id) for c in self.classes)}")

    def distractor_ids(self, name: str) -> tuple[int, ...]:
        return tuple(self.id_of(d) for d in self.distractors.get(name, ()))

    def agent_of(self) -> dict[int, AgentType]:
        """class id -> agent type, for `trackers.agents.agent_types_from_classes`."""
        return {c.id: parse_agent_type(c.agent) for c in self.classes}

    def class_of_agent(self, agent: int) -> int:
        """The first class (in declaration order) of agent type `agent`, -1 if none."""
        for c in self.classes:
            if int(parse_agent_type(c.agent)) == int(agent):
                return c.id
        return -1

    def check_classes(self, names: list[str] | tuple[str, ...]) -> tuple[str, ...]:
        """`names` (e.g. --classes) if every one is a scored class, else a ValueError."""
        for name in names:
            if name not in self.names:
                raise ValueError(f"unknown class {name!r}; classes: {', '.join(self.names)}")
            if name not in self.scored:
                raise ValueError(f"class {name!r} is not scored in this dataset; scored: "
                                 f"{', '.join(self.scored)}")
        return tuple(names)

    def to_dict(self) -> dict:
        return {
            "classes": [{"id": c.id, "name": c.name, "agent": c.agent} for c in self.classes],
            "scored": list(self.scored),
            "distractors": {k: list(v) for k, v in self.distractors.items()},
        }

    def fingerprint(self) -> str:
        """sha256 of the map: detection caches keyed on classes change when it does."""
        return hashlib.sha256(json.dumps(self.to_dict(), sort_keys=True).encode()).hexdigest()


def class_map(rows: list[tuple[int, str, str]], scored: list[str] | tuple[str, ...],
              distractors: dict[str, tuple[str, ...]] | None = None) -> ClassMap:
    """A ClassMap from (id, name, agent) rows."""
    return ClassMap(tuple(ClassSpec(i, n, a) for i, n, a in rows), tuple(scored),
                    dict(distractors or {}))


# MOTChallenge (MOT16 paper, Table 2): only pedestrians are scored (datasets/rules.py has the
# devkit's distractors); the other classes still give agent types to simulated detections.
MOT_CLASS_MAP = class_map([
    (1, "pedestrian", "pedestrian"), (2, "person_on_vehicle", "pedestrian"),
    (3, "car", "car"), (4, "bicycle", "bicycle"), (5, "motorbike", "two_wheeler"),
    (6, "non_mot_vehicle", "car"), (7, "static_person", "pedestrian"),
    (8, "distractor", "unknown"), (9, "occluder", "unknown"),
    (10, "occluder_on_ground", "unknown"), (11, "occluder_full", "unknown"),
    (12, "reflection", "unknown"), (13, "crowd", "unknown"),
], scored=["pedestrian"])

# Synthetic scenes label gt with the agent type's own number (trackers.agents.AgentType).
SYNTH_CLASS_MAP = class_map([
    (1, "pedestrian", "pedestrian"), (2, "bicycle", "bicycle"),
    (3, "two_wheeler", "two_wheeler"), (4, "three_wheeler", "three_wheeler"),
    (5, "car", "car"), (6, "bus_truck", "bus_truck"),
], scored=["pedestrian", "bicycle", "two_wheeler", "three_wheeler", "car", "bus_truck"])

# KITTI tracking (label_02 `type` column), ids as TrackEval's Kitti2DBox numbers them; DontCare
# rows are ignored regions, not a class. TrackEval scores car and pedestrian, forgiving vans
# for cars and sitting persons ("Person") for pedestrians.
KITTI_CLASS_MAP = class_map([
    (1, "car", "car"), (2, "van", "car"), (3, "truck", "bus_truck"),
    (4, "pedestrian", "pedestrian"), (5, "person", "pedestrian"), (6, "cyclist", "bicycle"),
    (7, "tram", "bus_truck"), (8, "misc", "unknown"),
], scored=["car", "pedestrian"], distractors={"car": ("van",), "pedestrian": ("person",)})

# UA-DETRAC `vehicle_type`: every class is scored on its own; "others" (trucks, tankers,
# ...) have no agent type of their own.
DETRAC_CLASS_MAP = class_map([
    (1, "car", "car"), (2, "van", "car"), (3, "bus", "bus_truck"), (4, "others", "unknown"),
], scored=["car", "van", "bus", "others"])
