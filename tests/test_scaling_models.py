"""Motion-model changes for the scaling work (issue 6), checked at crowd size: what was made
linear still gives the reference's results where the old code paths were only tested small."""

from __future__ import annotations

import numpy as np

from roadtrack.trackers.motion import MotionState, get_motion_model
from roadtrack.trackers.motion.interaction_kernel import interaction_step_fast
from roadtrack.trackers.motion.interactions import interaction_step
from roadtrack.trackers.tracker import RoadTrack
from tests.scaling_profile import profile_config, synthetic_scene


def _crowd_state(n: int, frames: int) -> tuple[MotionState, object, object]:
    """The tracks of the profiling crowd after `frames` frames of simcai tracking."""
    model = get_motion_model("simcai")
    tracker = RoadTrack(model, profile_config())
    for boxes, scores in synthetic_scene(n, frames):
        tracker.update(boxes, scores)
    t = tracker.tracks
    state = MotionState(t.ids, t.mean[:, 0:2], t.mean[:, 4:6],
                        np.column_stack([t.mean[:, 2] * t.mean[:, 3], t.mean[:, 3]]), t.types)
    return state, model, tracker.carry


def test_partner_choice_in_a_crowd_equals_the_numpy_reference() -> None:
    """Hundreds of able pairs (the merge sorts that replaced an O(n^2) insertion sort)."""
    state, model, carry = _crowd_state(1200, 25)
    params = model.table.per_agent(state.types, state.sizes[:, 1])
    fast = interaction_step_fast(state.ids, state.positions, state.velocities, params, 1.0,
                                 carry, model.max_candidates)
    ref = interaction_step(state.ids, state.positions, state.velocities, params, 1.0, carry,
                           model.max_candidates)
    assert (fast.partner >= 0).sum() > 300
    assert np.array_equal(fast.partner, ref.partner)
    assert np.array_equal(fast.merged, ref.merged)
    np.testing.assert_array_equal(fast.pref_velocities, ref.pref_velocities)
    assert np.array_equal(fast.carry.intent_pairs, ref.carry.intent_pairs)
    assert np.array_equal(fast.carry.merged_pairs, ref.carry.merged_pairs)
