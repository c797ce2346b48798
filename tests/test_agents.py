"""Agent types: the detector's class first, then the documented box-geometry rule."""

from __future__ import annotations

import numpy as np

from roadtrack.trackers.agents import (
    AgentType,
    agent_types,
    agent_types_from_boxes,
    agent_types_from_classes,
    parse_agent_type,
)


def test_coco_classes_map_to_agent_types() -> None:
    got = agent_types_from_classes(np.array([1, 2, 3, 4, 6, 8, 5, -1, 99]))
    want = [AgentType.PEDESTRIAN, AgentType.BICYCLE, AgentType.CAR, AgentType.TWO_WHEELER,
            AgentType.BUS_TRUCK, AgentType.BUS_TRUCK, AgentType.UNKNOWN, AgentType.UNKNOWN,
            AgentType.UNKNOWN]
    assert got.tolist() == [int(t) for t in want]


def test_geometry_rule_boundaries() -> None:
    boxes = np.array([[0, 0, 10, 20], [0, 0, 10, 19.9], [0, 0, 10, 13], [0, 0, 10, 12.9],
                      [0, 0, 12, 10], [0, 0, 11.9, 10]], float)
    assert agent_types_from_boxes(boxes).tolist() == [
        AgentType.PEDESTRIAN, AgentType.TWO_WHEELER, AgentType.TWO_WHEELER, AgentType.UNKNOWN,
        AgentType.CAR, AgentType.UNKNOWN]


def test_class_wins_over_geometry_and_geometry_can_be_off() -> None:
    boxes = np.array([[0, 0, 10, 30], [0, 0, 10, 30]], float)
    assert agent_types(np.array([3, -1]), boxes).tolist() == [AgentType.CAR, AgentType.PEDESTRIAN]
    assert agent_types(np.array([3, -1]), boxes, geometry=False).tolist() == [
        AgentType.CAR, AgentType.UNKNOWN]
    assert parse_agent_type("Two_Wheeler") is AgentType.TWO_WHEELER


def test_per_type_parameters_reach_the_models() -> None:
    import pytest

    from roadtrack.trackers.motion import MotionState, get_motion_model

    # two agents heading for each other; one of them is a bus whose max speed we cap at 0
    state = MotionState(np.array([1, 2]), np.array([[0.0, 0.0], [30.0, 0.0]]),
                        np.array([[2.0, 0.0], [-2.0, 0.0]]), np.array([[20.0, 40.0]] * 2),
                        np.array([int(AgentType.PEDESTRIAN), int(AgentType.BUS_TRUCK)]))
    for name in ("rvo", "socialforce"):
        plain, _ = get_motion_model(name).predict(state)
        capped, _ = get_motion_model(
            name, type_params={"bus_truck": {"max_speed_factor": 0.0}}, **(
                {"max_speed_floor": 0.0})).predict(state)
        assert np.linalg.norm(capped[1]) == 0.0 and np.linalg.norm(plain[1]) > 0, name
        with pytest.raises(ValueError, match="unknown agent type 'lorry'"):
            get_motion_model(name, type_params={"lorry": {"radius_factor": 1.0}})
        with pytest.raises(ValueError, match="no parameter 'mass'"):
            get_motion_model(name, type_params={"car": {"mass": 1.0}})
