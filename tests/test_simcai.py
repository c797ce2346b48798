"""SimCAI: the interaction model (trackers/motion/interactions.py), branch by branch on hand-built
scenes, and the `simcai` motion model (ORCA + interactions). Spec: shared/docs/simcai.md.

Unless a test says otherwise every agent is a pedestrian with box height H = 10 px and the test
table: d_pub = 5 h = 50 px, d_soc = 3 h = 30 px, tau = 1 frame, phi = 30 deg, rho = 0.2 h = 2 px.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from roadtrack.trackers.agents import AGENT_TYPES, AgentType
from roadtrack.trackers.motion.interactions import (
    DEFAULT_TYPE_PARAMS,
    InteractionCarry,
    Interactions,
    candidate_pairs,
    in_cone,
    interaction_step,
    match_pairs,
    omega1,
    omega2,
    resolve_type_params,
    steering_cone,
)

H = 10.0
BASE = dict(d_pub=5.0, d_soc=3.0, tau=1, phi=30.0, rho=0.2)


def table(**over):
    return resolve_type_params({name: {**BASE, **over} for name in AGENT_TYPES})


def step(p, v, ids=None, carry=None, tab=None, types=None, h=H, dt=1.0,
         max_candidates=None) -> Interactions:
    p = np.asarray(p, np.float64).reshape(-1, 2)
    n = len(p)
    ids = np.arange(n, dtype=np.int64) if ids is None else np.asarray(ids, np.int64)
    types = np.full(n, int(AgentType.PEDESTRIAN)) if types is None else np.asarray(types)
    heights = np.full(n, h) if np.ndim(h) == 0 else np.asarray(h, np.float64)
    params = (tab or table()).per_agent(types, heights)
    return interaction_step(ids, p, np.asarray(v, np.float64).reshape(n, 2), params, dt, carry,
                            max_candidates)


def carry_of(pairs, frames, merged=()):
    return InteractionCarry(np.asarray(pairs, np.int64).reshape(-1, 2),
                            np.asarray(frames, np.float64),
                            np.asarray(merged, np.int64).reshape(-1, 2))


def cone(v, phi_deg):
    return steering_cone(np.asarray([v], np.float64), np.asarray([math.radians(phi_deg)]))


def omegas(v, phi_deg, d, rho):
    _, e1, e2, _ = cone(v, phi_deg)
    d = np.asarray([d], np.float64)
    return bool(omega1(e1, e2, d, np.array([rho]))[0]), bool(omega2(e1, e2, d,
                                                                      np.array([rho]))[0])


def rot(v, deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


# ---------------------------------------------------------------------------------------------
# parameters


def test_type_params_defaults_cover_every_agent_type_and_key():
    assert set(DEFAULT_TYPE_PARAMS) == set(AGENT_TYPES)
    for values in DEFAULT_TYPE_PARAMS.values():
        assert set(values) == {"radius_factor", "max_speed_factor", "d_pub", "d_soc", "tau",
                               "phi", "rho"}
    tab = resolve_type_params({"car": {"phi": 45}})
    assert tab.phi[AgentType.CAR] == pytest.approx(math.pi / 4)  # degrees in, radians inside
    assert tab.phi[AgentType.BUS_TRUCK] == pytest.approx(math.radians(
        DEFAULT_TYPE_PARAMS["bus_truck"]["phi"]))


@pytest.mark.parametrize("over, word", [
    ({"lorry": {"phi": 10}}, "lorry"),
    ({"car": {"angle": 10}}, "angle"),
    ({"car": {"phi": 91}}, "phi"),
    ({"car": {"phi": -1}}, "phi"),
    ({"car": {"d_soc": 5.0}}, "d_pub"),  # d_soc >= d_pub (4)
    ({"car": {"rho": 0}}, "rho"),
    ({"car": {"tau": 0}}, "tau"),
])
def test_type_params_errors_name_the_culprit(over, word):
    with pytest.raises(ValueError, match=word):
        resolve_type_params(over)


def test_distances_scale_with_box_height_and_own_type():
    tab = resolve_type_params({"car": {"d_soc": 2.0, "d_pub": 4.0, "rho": 0.5}})
    prm = tab.per_agent(np.array([AgentType.CAR, AgentType.CAR]), np.array([10.0, 40.0]))
    np.testing.assert_array_equal(prm.d_soc, [20.0, 80.0])
    np.testing.assert_array_equal(prm.d_pub, [40.0, 160.0])
    np.testing.assert_array_equal(prm.rho, [5.0, 20.0])
    with pytest.raises(ValueError, match="type code 9"):
        tab.per_agent(np.array([9]), np.array([1.0]))


# ---------------------------------------------------------------------------------------------
# candidates and intent

FACING = dict(p=[[0.0, 0.0], [20.0, 0.0]], v=[[1.0, 0.0], [-1.0, 0.0]])


def test_intent_below_and_at_tau():
    tab = table(tau=3)
    carry = None
    for frame in (1, 2, 3, 4):
        out = step(**FACING, carry=carry, tab=tab)
        carry = out.carry
        np.testing.assert_array_equal(carry.intent_frames, [frame, frame])
        expected = [-1, -1] if frame < 3 else [1, 0]
        np.testing.assert_array_equal(out.partner, expected, err_msg=f"frame {frame}")


def test_intent_counts_frames_with_dt():
    out = step(**FACING, carry=carry_of([[0, 1], [1, 0]], [1.0, 1.0]), tab=table(tau=3), dt=2.0)
    np.testing.assert_array_equal(out.carry.intent_frames, [3.0, 3.0])
    np.testing.assert_array_equal(out.partner, [1, 0])


@pytest.mark.parametrize("gap", [35.0, 80.0])  # beyond d_soc but within d_pub; beyond d_pub
def test_intent_resets_on_separation(gap):
    tab = table(tau=3)
    carry = step(**FACING, tab=tab).carry
    carry = step(**FACING, carry=carry, tab=tab).carry  # 2 frames within d_soc
    apart = step([[0.0, 0.0], [gap, 0.0]], FACING["v"], carry=carry, tab=tab)
    assert len(apart.carry.intent_pairs) == 0
    again = step(**FACING, carry=apart.carry, tab=tab)  # counting starts over: 1 < 3
    np.testing.assert_array_equal(again.carry.intent_frames, [1, 1])
    np.testing.assert_array_equal(again.partner, [-1, -1])


def test_intent_pair_identity_survives_reordering():
    # A (id 10) and B (id 20) face each other; C (id 30) is far. The track order changes every
    # frame: a counter keyed by row index would be lost (or given to the wrong pair).
    tab = table(tau=3)
    rows = {10: ([0.0, 0.0], [1.0, 0.0]), 20: ([20.0, 0.0], [-1.0, 0.0]),
            30: ([500.0, 0.0], [1.0, 0.0])}
    carry = None
    for frame, order in enumerate([(10, 20, 30), (30, 10, 20), (20, 30, 10)], start=1):
        out = step([rows[i][0] for i in order], [rows[i][1] for i in order], ids=order,
                   carry=carry, tab=tab)
        carry = out.carry
        partner_ids = {order[j]: (order[q] if q >= 0 else None)
                       for j, q in enumerate(out.partner)}
        expected = {10: 20, 20: 10, 30: None} if frame == 3 else dict.fromkeys(order)
        assert partner_ids == expected, frame


def test_intent_uses_own_type_parameters():
    # The pedestrian (d_soc 3 h = 30 px) intends the car at 25 px; the car (d_soc 2 h) does not.
    tab = resolve_type_params({"pedestrian": {**BASE, "d_soc": 3.0}, "car": {**BASE,
                                                                           "d_soc": 2.0}})
    out = step([[0.0, 0.0], [25.0, 0.0]], FACING["v"], ids=[1, 2],
               types=[AgentType.PEDESTRIAN, AgentType.CAR], tab=tab)
    np.testing.assert_array_equal(out.carry.intent_pairs, [[1, 2]])
    np.testing.assert_array_equal(out.partner, [1, 0])  # one direction suffices for a pair


def test_candidate_cap_keeps_nearest_ties_by_id():
    p = np.array([[0.0, 0.0], [3.0, 0.0], [-3.0, 0.0], [0.0, 1.0]])
    ids = np.array([5, 9, 7, 1])
    i, k, dist = candidate_pairs(ids, p, np.full(4, 10.0), max_candidates=2)
    from_0 = k[i == 0]
    np.testing.assert_array_equal(from_0, [3, 2])  # id 1 at 1, then id 7 (not 9) at 3
    assert dist[i == 0].tolist() == [1.0, 3.0]
    i, k, _ = candidate_pairs(ids, p, np.array([0.5, 10, 10, 10]))
    assert 0 not in i  # per-agent public distance


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.integers(-12, 12), st.integers(-12, 12), st.integers(1, 12)),
                max_size=14), st.sampled_from([None, 1, 2, 3, 5]),
       st.randoms(use_true_random=False))
def test_property_candidates_equal_brute_force(rows, cap, rnd):
    # small integer grid: many exact distance ties at the cut (the redo path)
    n = len(rows)
    p = np.array([r[:2] for r in rows], np.float64).reshape(-1, 2)
    d_pub = np.array([r[2] for r in rows], np.float64)
    ids = np.array(rnd.sample(range(1000), n), np.int64)
    i, k, dist = candidate_pairs(ids, p, d_pub, cap)
    got = sorted(zip(i.tolist(), k.tolist(), dist.tolist(), strict=True))
    want = []
    for a in range(n):
        dist_to = [float(np.hypot(*(p[b] - p[a]))) for b in range(n)]
        near = sorted((dist_to[b], int(ids[b]), b) for b in range(n)
                      if b != a and dist_to[b] <= d_pub[a])
        want += [(a, b, d) for d, _, b in near[:cap]]
    assert got == sorted(want)
    assert (np.diff(i) >= 0).all()


# ---------------------------------------------------------------------------------------------
# ability: Omega1, Omega2, neither, blocking


def test_omega1_each_ray_and_inside_rho():
    v, rho = (1.0, 0.0), 2.0
    for sign in (-1, +1):  # e1 is the axis rotated by -phi, e2 by +phi
        ray = rot(v, sign * 30)
        outward = rot(ray, sign * 90)
        near = 20 * ray + 1.5 * outward  # centre outside the cone, disc meets this ray
        assert omegas(v, 30, near, rho) == (True, False)
        assert omegas(v, 30, 20 * ray + 2.5 * outward, rho) == (False, False)
        assert omegas(v, 30, -20 * ray + 1.0 * outward, rho)[0] is False  # behind the apex
    _, e1, e2, _ = cone(v, 30)
    np.testing.assert_allclose(e1[0], rot(v, -30))
    np.testing.assert_allclose(e2[0], rot(v, 30))
    assert omegas(v, 30, (-1.5, 0.0), rho) == (True, False)  # |d| <= rho, behind i
    assert omegas(v, 30, (-2.0, 0.0), rho)[0] is True  # |d| = rho (closed)


def test_omega2_disc_inside_cone():
    assert omegas((1.0, 0.0), 30, (20.0, 0.0), 2.0) == (False, True)
    # inside but within rho of ray e2 (distance cos 30): Omega1, not Omega2
    assert omegas((1.0, 0.0), 30, (20.0, 20 * math.tan(math.radians(30)) - 1.0), 2.0) == (
        True, False)
    assert omegas((0.6, 0.8), 30, (12.0, 16.0), 2.0) == (False, True)  # oblique axis
    assert omegas((1.0, 0.0), 30, (-20.0, 0.0), 2.0) == (False, False)  # the backward wedge
    assert omegas((1.0, 0.0), 30, (0.0, 20.0), 2.0) == (False, False)  # beside: neither


def _stationary_target(pk, carry_frames=5.0, extra=(), tab=None):
    """i (id 0) at the origin moving +x with a long intent toward k (id 1, at rest); extra
    agents (ids 2, ...) at rest, with no intent counters yet."""
    p = [[0.0, 0.0], list(pk), *[list(e) for e in extra]]
    v = [[2.0, 0.0]] + [[0.0, 0.0]] * (1 + len(extra))
    return step(p, v, carry=carry_of([[0, 1]], [carry_frames]), tab=tab or table(tau=5))


def test_ability_end_to_end_omega1_omega2_neither():
    ray = rot((1.0, 0.0), 30)
    for pk in ([20.0, 0.0],  # Omega2
               list(20 * ray + 1.5 * rot(ray, 90)),  # Omega1 only
               [-1.5, 0.0]):  # |d| <= rho
        out = _stationary_target(pk)
        np.testing.assert_array_equal(out.partner[:2], [1, 0], err_msg=str(pk))
    for pk in ([0.0, 20.0], [-20.0, 0.0], list(20 * ray + 2.5 * rot(ray, 90))):  # neither
        np.testing.assert_array_equal(_stationary_target(pk).partner, [-1, -1], err_msg=str(pk))


def test_intent_without_enough_frames_is_not_ability():
    np.testing.assert_array_equal(_stationary_target([20.0, 0.0], carry_frames=3).partner,
                                  [-1, -1])  # 3 + 1 < tau = 5


def test_blocking_third_agent_in_cone_and_closer():
    blocked = _stationary_target([20.0, 0.0], extra=[[10.0, 1.0]])
    np.testing.assert_array_equal(blocked.partner, [-1, -1, -1])
    # in the cone but farther; closer but outside (38.7 deg > 30); on the apex; behind; beside
    for j in ([25.0, 1.0], [10.0, -8.0], [0.0, 0.0], [-5.0, 0.0], [0.0, 20.0]):
        out = _stationary_target([20.0, 0.0], extra=[j])
        np.testing.assert_array_equal(out.partner, [1, 0, -1], err_msg=str(j))


def test_blocking_equally_far_does_not_block():
    out = _stationary_target([25.0, 0.0], extra=[[24.0, 7.0]])  # |d_j| = 25 = |d_k|, 16 deg
    np.testing.assert_array_equal(out.partner, [1, 0, -1])


def test_in_cone_direction_vectors():
    axis, phi = np.array([[0.0, 1.0]]), np.array([math.radians(30)])
    assert in_cone(axis, phi, np.array([[0.0, 5.0]]))[0]
    assert not in_cone(axis, phi, np.array([[0.0, -5.0]]))[0]
    assert not in_cone(axis, phi, np.array([[0.0, 0.0]]))[0]  # the apex points nowhere


# ---------------------------------------------------------------------------------------------
# partner choice and matching


def test_partner_is_nearest_predicted_not_nearest_now():
    # k (id 0) at rest at the origin; w1 (id 1) 20 px left moving 3 px/frame toward k
    # (predicted 17 px away), w2 (id 2) 19 px right moving 1.5 toward k (predicted 17.5 px).
    p = [[0.0, 0.0], [-20.0, 0.0], [19.0, 0.0]]
    v = [[0.0, 0.0], [3.0, 0.0], [-1.5, 0.0]]
    out = step(p, v, carry=carry_of([[1, 0], [2, 0]], [5, 5]), tab=table(tau=5))
    np.testing.assert_array_equal(out.partner, [1, 0, -1])


@pytest.mark.parametrize("ids, winner", [([0, 4, 9], 1), ([0, 9, 4], 2), ([3, 8, 1], 2)])
def test_partner_exact_tie_broken_by_track_id(ids, winner):
    p = [[0.0, 0.0], [-20.0, 0.0], [20.0, 0.0]]
    v = [[0.0, 0.0], [2.0, 0.0], [-2.0, 0.0]]
    out = step(p, v, ids=ids, carry=carry_of([[ids[1], ids[0]], [ids[2], ids[0]]], [5, 5]),
               tab=table(tau=5))
    assert out.partner[0] == winner and out.partner[winner] == 0
    assert out.partner[3 - winner] == -1


def test_match_pairs_is_greedy_in_key_order():
    # chain 0-1 (rank 2), 1-2 (rank 0), 2-3 (rank 1), 3-4 (rank 3): 1-2 first, then 3-4
    partner = match_pairs(np.array([0, 1, 2, 3]), np.array([1, 2, 3, 4]),
                          np.array([2, 0, 1, 3]), 5)
    np.testing.assert_array_equal(partner, [-1, 2, 1, 4, 3])


def test_pairs_are_pairwise_and_turn_toward_each_other():
    # a line of walkers, all intending their neighbours: each in at most one pair, mutual
    p = [[0.0, 0.0], [10.0, 0.0], [20.0, 0.0], [30.0, 0.0]]
    v = [[1.0, 0.0], [-1.0, 0.5], [1.0, 0.0], [-3.0, 0.0]]
    out = step(p, v, tab=table(rho=0.05))
    matched = np.nonzero(out.partner >= 0)[0]
    assert len(matched) >= 2
    np.testing.assert_array_equal(out.partner[out.partner[matched]], matched)
    for i in matched:
        k = out.partner[i]
        d = np.subtract(p[k], p[i])
        np.testing.assert_allclose(out.pref_velocities[i],
                                   np.hypot(*v[i]) * d / np.hypot(*d))
        rel = np.hypot(*np.subtract(v[i], v[k]))
        assert out.meeting_time[i] == pytest.approx(np.hypot(*d) / rel)


# ---------------------------------------------------------------------------------------------
# merge


def test_merge_mean_velocity_persists_then_separates():
    # overlapping personal spaces (3 px < 2 + 2): merged, both move with the mean velocity
    v = [[2.0, 0.0], [0.0, 1.0]]
    out = step([[0.0, 0.0], [3.0, 0.0]], v, ids=[8, 3])
    np.testing.assert_array_equal(out.merged, [True, True])
    np.testing.assert_array_equal(out.pref_velocities, [[1.0, 0.5], [1.0, 0.5]])
    np.testing.assert_array_equal(out.carry.merged_pairs, [[3, 8]])
    # still overlapping, no longer able (both at rest, no cone) and in the other order: merged
    out = step([[3.5, 0.0], [0.0, 0.0]], [[0.0, 0.0], [0.0, 0.0]], ids=[3, 8], carry=out.carry)
    np.testing.assert_array_equal(out.merged, [True, True])
    # separated (4 px = rho + rho): individual again, still a pair turning toward each other
    out = step([[0.0, 0.0], [4.0, 0.0]], v, ids=[8, 3], carry=out.carry)
    np.testing.assert_array_equal(out.merged, [False, False])
    assert len(out.carry.merged_pairs) == 0
    np.testing.assert_allclose(out.pref_velocities, [[2.0, 0.0], [-1.0, 0.0]])


def test_merged_pair_takes_no_other_partner():
    carry = carry_of([[2, 0]], [5], merged=[[0, 1]])
    p = [[0.0, 0.0], [1.0, 0.0], [-15.0, 0.0]]
    v = [[0.0, 0.0], [0.0, 0.0], [1.0, 0.0]]
    out = step(p, v, carry=carry, tab=table(tau=5))
    np.testing.assert_array_equal(out.partner, [1, 0, -1])
    # a track of the merged pair ends: the survivor is free again
    out = step([p[0], p[2]], [v[0], v[2]], ids=[0, 2], carry=carry, tab=table(tau=5))
    np.testing.assert_array_equal(out.partner, [1, 0])
    assert len(out.carry.merged_pairs) == 0


# ---------------------------------------------------------------------------------------------
# edge cases: vertical rays, phi 0 and 90, coincident agents, zero velocity


@pytest.mark.parametrize("up", [1.0, -1.0])
def test_vertical_axis_phi_zero_is_the_ray(up):
    tab = table(phi=0.0)
    for dx, expected in [(0.0, [1, 0]), (1.5, [1, 0]), (2.5, [-1, -1])]:
        out = step([[0.0, 0.0], [dx, 20.0 * up]], [[0.0, 3.0 * up], [0.0, 0.0]], tab=tab)
        np.testing.assert_array_equal(out.partner, expected, err_msg=f"dx={dx}")
    _, e1, e2, _ = cone((0.0, up), 0.0)
    np.testing.assert_array_equal(e1, [[0.0, up]])  # exact, no rounding of cos/sin
    np.testing.assert_array_equal(e2, [[0.0, up]])


def test_phi_ninety_vertical_rays_and_empty_omega2():
    tab = table(phi=90.0)
    _, e1, e2, _ = cone((1.0, 0.0), 90.0)
    np.testing.assert_array_equal(e1, [[0.0, -1.0]])
    np.testing.assert_array_equal(e2, [[0.0, 1.0]])
    for dy in (20.0, -20.0):  # on a (vertical) boundary ray: Omega1
        out = step([[0.0, 0.0], [1.0, dy]], [[3.0, 0.0], [0.0, 0.0]], tab=tab)
        np.testing.assert_array_equal(out.partner, [1, 0])
    # Straight ahead: Omega2 as specified is empty at 90 deg (cross(e1, e2) = 0)
    assert omegas((1.0, 0.0), 90.0, (20.0, 0.0), 2.0) == (False, False)
    out = step([[0.0, 0.0], [20.0, 0.0]], [[3.0, 0.0], [0.0, 0.0]], tab=tab)
    np.testing.assert_array_equal(out.partner, [-1, -1])
    # the blocking cone at 90 deg is the closed front half-plane
    axis = np.array([[1.0, 0.0]])
    half = np.array([math.pi / 2])
    assert in_cone(axis, half, np.array([[0.0, 5.0]]))[0]
    assert not in_cone(axis, half, np.array([[-1e-9, 5.0]]))[0]


def test_coincident_agents_interact_and_merge_without_nan():
    out = step([[5.0, 5.0], [5.0, 5.0]], [[2.0, 0.0], [0.0, 0.0]])
    np.testing.assert_array_equal(out.partner, [1, 0])  # Omega1 by |d| = 0 <= rho
    np.testing.assert_array_equal(out.merged, [True, True])
    np.testing.assert_array_equal(out.pref_velocities, [[1.0, 0.0], [1.0, 0.0]])
    assert out.meeting_time.tolist() == [0.0, 0.0]


def test_coincident_pair_turning_gets_zero_direction():
    # d = 0 but not merged would need rho = 0; unit(0) = 0 is used for turning
    from roadtrack.trackers.motion.interactions import unit
    np.testing.assert_array_equal(unit(np.zeros((3, 2))), np.zeros((3, 2)))


def test_zero_velocity_has_no_cone():
    axis, e1, e2, has_axis = cone((0.0, 0.0), 30.0)
    assert not has_axis[0] and np.isfinite(np.r_[axis[0], e1[0], e2[0]]).all()
    # two agents at rest within d_soc for long: neither can initiate
    out = step([[0.0, 0.0], [20.0, 0.0]], [[0.0, 0.0], [0.0, 0.0]],
               carry=carry_of([[0, 1], [1, 0]], [9, 9]), tab=table(tau=5))
    np.testing.assert_array_equal(out.partner, [-1, -1])
    np.testing.assert_array_equal(out.pref_velocities, np.zeros((2, 2)))
    # a mover can still pick one at rest; the resting one keeps a zero preferred velocity
    out = step([[0.0, 0.0], [20.0, 0.0]], [[2.0, 1.0], [0.0, 0.0]])
    np.testing.assert_array_equal(out.partner, [1, 0])
    np.testing.assert_allclose(out.pref_velocities, [[math.hypot(2, 1), 0.0], [0.0, 0.0]])


def test_duplicate_ids_rejected():
    with pytest.raises(ValueError, match="unique"):
        step([[0.0, 0.0], [1.0, 0.0]], [[0.0, 0.0]] * 2, ids=[4, 4])


def test_empty_and_single_agent_frames():
    out = step(np.zeros((0, 2)), np.zeros((0, 2)))
    assert out.partner.shape == (0,) and out.pref_velocities.shape == (0, 2)
    out = step([[1.0, 2.0]], [[3.0, 4.0]], carry=carry_of([[0, 5]], [3], merged=[[0, 5]]))
    np.testing.assert_array_equal(out.partner, [-1])
    np.testing.assert_array_equal(out.pref_velocities, [[3.0, 4.0]])
    assert len(out.carry.intent_pairs) == 0 and len(out.carry.merged_pairs) == 0


# ---------------------------------------------------------------------------------------------
# properties of the interaction step

# Positions on a 0.25 px grid (differences exact, so translation is exact too), few distinct
# values so coincident points, ties and close pairs are common.
coord = st.integers(-160, 160).map(lambda x: x / 4)
speed = st.sampled_from([0.0, 0.0, 1.0, -1.0, 2.5, -3.0, 0.5])
agent = st.tuples(coord, coord, speed, speed, st.sampled_from(list(AgentType)),
                  st.sampled_from([5.0, 10.0, 20.0]))
scene = st.lists(agent, min_size=0, max_size=9)
TAB = table(tau=1, phi=40.0, rho=0.4)


def _arrays(rows):
    a = np.array([r[:4] for r in rows], np.float64).reshape(-1, 4)
    types = np.array([int(r[4]) for r in rows], np.int64)
    h = np.array([r[5] for r in rows], np.float64)
    return a[:, :2], a[:, 2:], types, h


def _run(p, v, types, h, ids, carry=None):
    return interaction_step(ids, p, v, TAB.per_agent(types, h), 1.0, carry)


def _two_frames(p, v, types, h, ids, shift):
    first = _run(p, v, types, h, ids)
    return first, _run(p + shift, v, types, h, ids, first.carry)


def _check(out: Interactions, n):
    assert out.partner.shape == (n,) and out.pref_velocities.shape == (n, 2)
    assert np.isfinite(out.pref_velocities).all()
    assert not np.isnan(out.meeting_time).any()
    matched = np.nonzero(out.partner >= 0)[0]
    np.testing.assert_array_equal(out.partner[out.partner[matched]], matched)
    assert not (out.partner == np.arange(n)).any()
    assert not (out.merged & (out.partner < 0)).any()


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scene, st.randoms(use_true_random=False))
def test_property_permutation_equivariance(rows, rnd):
    p, v, types, h = _arrays(rows)
    n = len(p)
    ids = np.arange(100, 100 + n, dtype=np.int64)
    perm = np.array(rnd.sample(range(n), n), np.int64)
    shift = np.array([0.5, -0.25])
    a1, a2 = _two_frames(p, v, types, h, ids, shift)
    first = _run(p[perm], v[perm], types[perm], h[perm], ids[perm])
    # the second frame in yet another order, carrying the first frame's (id-keyed) carry
    perm2 = perm[::-1].copy()
    b2 = _run(p[perm2] + shift, v[perm2], types[perm2], h[perm2], ids[perm2], first.carry)
    for out in (a1, a2, first, b2):
        _check(out, n)
    inv = np.argsort(perm)
    np.testing.assert_array_equal(np.where(first.partner >= 0, perm[np.maximum(first.partner,
                                                                                0)], -1)[inv],
                                  a1.partner)
    np.testing.assert_array_equal(first.pref_velocities[inv], a1.pref_velocities)
    inv2 = np.argsort(perm2)
    mapped = np.where(b2.partner >= 0, perm2[np.maximum(b2.partner, 0)], -1)[inv2]
    np.testing.assert_array_equal(mapped, a2.partner)
    np.testing.assert_array_equal(b2.pref_velocities[inv2], a2.pref_velocities)
    np.testing.assert_array_equal(b2.merged[inv2], a2.merged)


@settings(max_examples=60, deadline=None)
@given(scene, st.integers(-4000, 4000), st.integers(-4000, 4000))
def test_property_translation_invariance(rows, dx, dy):
    p, v, types, h = _arrays(rows)
    ids = np.arange(len(p), dtype=np.int64)[::-1].copy()
    a1, a2 = _two_frames(p, v, types, h, ids, np.array([1.0, 0.0]))
    b1, b2 = _two_frames(p + [dx, dy], v, types, h, ids, np.array([1.0, 0.0]))
    for a, b in ((a1, b1), (a2, b2)):
        np.testing.assert_array_equal(a.partner, b.partner)
        np.testing.assert_array_equal(a.merged, b.merged)
        np.testing.assert_array_equal(a.pref_velocities, b.pref_velocities)


finite = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(finite, finite, finite, finite, st.sampled_from(list(AgentType)),
                          st.floats(0.0, 1e3)), max_size=8), st.booleans())
def test_property_finite_for_any_finite_input(rows, collapse):
    p, v, types, h = _arrays(rows)
    if collapse and len(p):
        p[:] = p[0]  # all coincident
        v[::2] = 0.0
    ids = np.arange(len(p), dtype=np.int64)
    a1, a2 = _two_frames(p, v, types, h, ids, np.zeros(2))
    _check(a1, len(p))
    _check(a2, len(p))


# ---------------------------------------------------------------------------------------------
# the simcai motion model

from roadtrack.trackers.motion import MotionState, get_motion_model  # noqa: E402
from roadtrack.trackers.motion.orca import orca_velocities  # noqa: E402
from roadtrack.trackers.motion.rvo import RVO  # noqa: E402
from roadtrack.trackers.motion.simcai import SimCAI  # noqa: E402

ALL_BASE = {name: dict(BASE) for name in AGENT_TYPES}


def state(p, v, ids=None, w=10.0, h=10.0, types=None, dt=1.0) -> MotionState:
    p = np.asarray(p, np.float64).reshape(-1, 2)
    n = len(p)
    sizes = np.column_stack([np.broadcast_to(w, n), np.broadcast_to(h, n)]).astype(np.float64)
    return MotionState(np.arange(n, dtype=np.int64) if ids is None else np.asarray(ids, np.int64),
                       p, np.asarray(v, np.float64).reshape(n, 2), sizes,
                       np.full(n, int(AgentType.PEDESTRIAN), np.int64) if types is None
                       else np.asarray(types, np.int64), dt)


def orca(p, v, pref, radii, vmax, neighbor_dist=30.0):
    f = np.asarray
    return orca_velocities(f(p, float), f(v, float), f(pref, float), f(radii, float),
                           f(vmax, float), neighbor_dist, 10, 10.0, 1.0)


def test_simcai_registered_with_rvo_orca_names_and_defaults():
    import inspect
    model = get_motion_model("simcai", eps=0.5, orca_for_interacting=True)
    assert isinstance(model, SimCAI) and model.eps == 0.5 and model.orca_for_interacting
    rvo = inspect.signature(RVO).parameters
    ours = inspect.signature(SimCAI).parameters
    for name, param in rvo.items():
        assert ours[name].default == param.default, name
    with pytest.raises(ValueError, match="lorry"):
        get_motion_model("simcai", type_params={"lorry": {}})
    with pytest.raises(ValueError, match="eps"):
        SimCAI(eps=-1.0)
    with pytest.raises(ValueError, match="no parameter 'steering'"):
        get_motion_model("simcai", steering=10)
    assert isinstance(model.initial_carry(), InteractionCarry)
    # scalars set every type; a type's own value in type_params wins
    model = SimCAI(tau=3, phi=45, type_params={"car": {"tau": 7}})
    assert model.table.tau[AgentType.BUS_TRUCK] == 3 and model.table.tau[AgentType.CAR] == 7
    assert model.table.phi[AgentType.PEDESTRIAN] == pytest.approx(math.pi / 4)
    with pytest.raises(ValueError, match="d_pub"):
        SimCAI(d_soc=10.0)  # above the default d_pub


def test_interaction_step_rejects_non_finite_and_hand_made_double_merges():
    with pytest.raises(ValueError, match="finite"):
        step([[0.0, np.nan]], [[0.0, 0.0]])
    # a carry naming track 0 in two merged pairs (only a hand-made one can): neither is kept
    out = step([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], np.zeros((3, 2)),
               carry=carry_of([], [], merged=[[0, 1], [0, 2]]))
    assert not out.merged.any() and len(out.carry.merged_pairs) == 0


def test_simcai_without_interactions_is_rvo():
    rng = np.random.default_rng(7)
    n = 80
    st_ = MotionState(np.arange(n) * 3 + 1, rng.uniform(0, 400, (n, 2)), rng.normal(0, 2, (n, 2)),
                      np.column_stack([rng.uniform(5, 30, n), rng.uniform(10, 60, n)]),
                      rng.integers(0, len(AgentType), n))
    never = SimCAI(type_params={t: {"tau": 1e9} for t in AGENT_TYPES})
    expected = RVO().predict(st_)[0]
    carry = never.initial_carry()
    for _ in range(2):
        got, carry = never.predict(st_, carry)
        np.testing.assert_array_equal(got, expected)
    assert len(carry.intent_pairs) > 0  # counters did run
    # the same scene with interactions changes some tracks, all finite
    got, _ = SimCAI(type_params={t: {"tau": 1} for t in AGENT_TYPES}).predict(st_)
    assert np.isfinite(got).all() and (np.abs(got - expected).max(axis=1) > 0).any()


# i (0) and k (1) face each other; j (2), a car that never intends (tau out of reach), catches
# up with i from behind, close enough for ORCA (radii 2.5 px). k's cone holds j, but i (nearer)
# blocks it. rho 0.5 px.
PAIR_P = [[0.0, 0.0], [20.0, 0.0], [-6.0, -3.0]]
PAIR_V = [[1.0, 0.0], [-1.0, 0.0], [1.5, 0.0]]
PAIR_T = [AgentType.PEDESTRIAN, AgentType.PEDESTRIAN, AgentType.CAR]
PAIR_VMAX = [1.2, 1.2, 1.8]  # max(1.2 |v|, 0.02 h)
SMALL_RHO = {name: dict(BASE, rho=0.05) for name in AGENT_TYPES}
SMALL_RHO["car"]["tau"] = 1e9


def test_interacting_take_turned_velocity_without_orca_by_default():
    out, carry = SimCAI(type_params=SMALL_RHO).predict(state(PAIR_P, PAIR_V, types=PAIR_T))
    np.testing.assert_array_equal(out[:2], [[1.0, 0.0], [-1.0, 0.0]])  # v_pref, no ORCA
    full = orca(PAIR_P, PAIR_V, PAIR_V, [2.5] * 3, PAIR_VMAX)
    np.testing.assert_array_equal(out[2], full[2])  # j: ORCA in the whole scene
    assert not np.allclose(full[2], PAIR_V[2])  # (j does get pushed)
    # a turned (not head-on) pair
    p = [[0.0, 0.0], [20.0, 10.0]]
    out, _ = SimCAI(type_params=SMALL_RHO).predict(state(p, [[2.0, 0.0], [0.0, -1.0]]))
    np.testing.assert_allclose(out, [[2 * 2 / 5 ** 0.5, 2 / 5 ** 0.5],
                                     [-2 / 5 ** 0.5, -1 / 5 ** 0.5]])


def test_orca_for_interacting_drops_only_the_partner_constraint():
    model = SimCAI(type_params=SMALL_RHO, orca_for_interacting=True)
    out, _ = model.predict(state(PAIR_P, PAIR_V, types=PAIR_T))
    without_k = orca([PAIR_P[0], PAIR_P[2]], [PAIR_V[0], PAIR_V[2]], [PAIR_V[0], PAIR_V[2]],
                     [2.5, 2.5], [1.2, 1.8])
    without_i = orca(PAIR_P[1:], PAIR_V[1:], PAIR_V[1:], [2.5, 2.5], [1.2, 1.8])
    full = orca(PAIR_P, PAIR_V, PAIR_V, [2.5] * 3, PAIR_VMAX)
    np.testing.assert_array_equal(out[0], without_k[0])
    np.testing.assert_array_equal(out[1], without_i[0])
    np.testing.assert_array_equal(out[2], full[2])
    # meaningful: j bends i's velocity, and keeping k's constraint would give another one
    assert not np.allclose(out[0], PAIR_V[0]) and not np.allclose(out[0], full[0])


def test_merged_pair_is_one_agent_for_orca():
    # a (0) and b (1) overlap (1 px < 2 + 2) and merge; j (2) comes at them from the right
    p = [[0.0, 0.0], [1.0, 0.0], [8.0, 0.0]]
    v = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]]
    model = SimCAI(type_params=ALL_BASE, eps=0.25)
    out, carry = model.predict(state(p, v))
    np.testing.assert_array_equal(carry.merged_pairs, [[0, 1]])
    np.testing.assert_array_equal(out[:2], [[0.5, 0.5], [0.5, 0.5]])  # mean velocity
    merged = dict(p=[[8.0, 0.0], [0.5, 0.0]], v=[[-1.0, 0.0], [0.5, 0.5]],
                  radii=[2.5, 0.25 * 20], vmax=[1.2, 1.2])  # radius 2 eps (h = 10)
    expected = orca(merged["p"], merged["v"], merged["v"], merged["radii"], merged["vmax"])
    np.testing.assert_array_equal(out[2], expected[0])
    separate = orca(p, v, v, [2.5] * 3, [1.2] * 3)
    assert not np.allclose(out[2], separate[2])
    # with ORCA for interacting agents the pair moves as the merged agent's ORCA velocity
    out, _ = SimCAI(type_params=ALL_BASE, orca_for_interacting=True).predict(state(p, v))
    np.testing.assert_array_equal(out[0], expected[1])
    np.testing.assert_array_equal(out[1], expected[1])
    np.testing.assert_array_equal(out[2], expected[0])


def test_simcai_carry_across_frames_and_reordering():
    model = SimCAI(type_params={name: dict(BASE, tau=2) for name in AGENT_TYPES})
    p = np.array([[0.0, 0.0], [20.0, 10.0], [300.0, 0.0]])
    v = np.array([[2.0, 0.0], [0.0, -1.0], [1.0, 0.0]])
    ids = np.array([11, 22, 33])
    out1, carry = model.predict(state(p, v, ids=ids), model.initial_carry())
    np.testing.assert_array_equal(out1[:2], RVO().predict(state(p, v, ids=ids))[0][:2])
    order = [2, 0, 1]
    out2, carry = model.predict(state(p[order], v[order], ids=ids[order]), carry)
    np.testing.assert_allclose(out2[1:], [[4 / 5 ** 0.5, 2 / 5 ** 0.5],
                                          [-2 / 5 ** 0.5, -1 / 5 ** 0.5]])


def test_simcai_empty_and_single():
    out, carry = SimCAI().predict(MotionState.empty(), None)
    assert out.shape == (0, 2) and isinstance(carry, InteractionCarry)
    out, _ = SimCAI().predict(state([[5.0, 5.0]], [[1.0, -2.0]]))
    np.testing.assert_array_equal(out, [[1.0, -2.0]])


def _model_state(rows, ids=None, jitter=False):
    p, v, types, h = _arrays(rows)
    n = len(p)
    ids = np.arange(n, dtype=np.int64) if ids is None else ids
    if jitter:  # per agent, so that no two distances tie (ORCA breaks ties by index)
        p = p + np.column_stack([(ids * 0.6180339887) % 1, (ids * 0.7548776662) % 1]) * 0.01
    return MotionState(ids, p, v, np.column_stack([0.6 * h, h]), types)


MODELS = [SimCAI(type_params={t: dict(BASE, tau=1, phi=40.0, rho=0.4) for t in AGENT_TYPES}),
          SimCAI(type_params={t: dict(BASE, tau=1, phi=40.0, rho=0.4) for t in AGENT_TYPES},
                 orca_for_interacting=True)]


@settings(max_examples=40, deadline=None)
@given(scene, st.randoms(use_true_random=False), st.sampled_from([0, 1]))
def test_property_simcai_permutation_equivariance(rows, rnd, which):
    model = MODELS[which]
    n = len(rows)
    ids = np.arange(50, 50 + n, dtype=np.int64)
    s = _model_state(rows, ids, jitter=True)
    perm = np.array(rnd.sample(range(n), n), np.int64)
    sp = MotionState(s.ids[perm], s.positions[perm], s.velocities[perm], s.sizes[perm],
                     s.types[perm])
    a, ca = model.predict(s)
    b, cb = model.predict(sp)
    np.testing.assert_allclose(b[np.argsort(perm)], a, rtol=1e-9, atol=1e-9)
    a2, _ = model.predict(s, ca)
    b2, _ = model.predict(sp, cb)
    np.testing.assert_allclose(b2[np.argsort(perm)], a2, rtol=1e-9, atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(scene, st.integers(-4000, 4000), st.integers(-4000, 4000), st.sampled_from([0, 1]))
def test_property_simcai_translation_invariance(rows, dx, dy, which):
    model = MODELS[which]
    s = _model_state(rows)
    t = MotionState(s.ids, s.positions + [dx, dy], s.velocities, s.sizes, s.types)
    a, ca = model.predict(s)
    b, cb = model.predict(t)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(model.predict(s, ca)[0], model.predict(t, cb)[0])


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(finite, finite, st.floats(-1e3, 1e3), st.floats(-1e3, 1e3),
                          st.sampled_from(list(AgentType)), st.floats(0.0, 1e3)), max_size=8),
       st.booleans(), st.sampled_from([0, 1]))
def test_property_simcai_finite_for_any_finite_input(rows, collapse, which):
    s = _model_state(rows)
    if collapse and len(s):
        s.positions[:] = s.positions[0]
        s.velocities[::2] = 0.0
    out, carry = MODELS[which].predict(s)
    out2, _ = MODELS[which].predict(s, carry)
    assert out.shape == (len(s), 2) and np.isfinite(out).all() and np.isfinite(out2).all()


# --- departures from the spec (issue 13), each off by default --------------------------------


def _closing_pair(v_b: tuple[float, float]):
    """Agent 1 at the origin moving +x, agent 2 ahead at 30 px moving with v_b; eager intent."""
    eager = {"unknown": {"tau": 1, "phi": 60, "d_soc": 3.0, "d_pub": 5.0, "rho": 0.1}}
    table = resolve_type_params(eager)
    ids = np.array([1, 2])
    p = np.array([[0.0, 0.0], [30.0, 0.0]])
    v = np.array([[2.0, 0.0], list(v_b)])
    return ids, p, v, table.per_agent(np.zeros(2, np.int64), np.full(2, 20.0))


def test_converging_only_pairs_agents_closing_in_and_not_those_moving_apart() -> None:
    ids, p, v, params = _closing_pair((-2.0, 0.0))  # head on
    assert (interaction_step(ids, p, v, params, converging_only=True).partner >= 0).all()
    ids, p, v, params = _closing_pair((3.0, 0.0))  # the one ahead is faster: moving apart
    assert (interaction_step(ids, p, v, params).partner >= 0).all()  # the spec pairs them
    assert (interaction_step(ids, p, v, params, converging_only=True).partner < 0).all()


def test_steer_blends_own_velocity_and_the_full_turn() -> None:
    ids, p, v, params = _closing_pair((0.0, 2.0))
    full = interaction_step(ids, p, v, params).pref_velocities
    assert np.array_equal(interaction_step(ids, p, v, params, steer=0.0).pref_velocities, v)
    half = interaction_step(ids, p, v, params, steer=0.5).pref_velocities
    np.testing.assert_allclose(half, 0.5 * v + 0.5 * full, rtol=0, atol=1e-12)


@pytest.mark.parametrize("model", ["rvo", "simcai", "socialforce"])
def test_vertical_scale_is_the_model_in_stretched_image_space(model: str) -> None:
    """Predicting with vertical_scale s == predicting on y * s, then dividing y by s."""
    rng = np.random.default_rng(3)
    n = 25
    ids = np.arange(n)
    p, v = rng.uniform(0, 200, (n, 2)), rng.normal(0, 2, (n, 2))
    sizes = np.column_stack([rng.uniform(10, 30, n), rng.uniform(30, 60, n)])
    types = np.zeros(n, np.int64)
    got, _ = get_motion_model(model, vertical_scale=4.0).predict(
        MotionState(ids, p, v, sizes, types))
    k = np.array([1.0, 4.0])
    want, _ = get_motion_model(model).predict(MotionState(ids, p * k, v * k, sizes, types))
    np.testing.assert_allclose(got, want / k, rtol=1e-12, atol=1e-12)
    plain, _ = get_motion_model(model).predict(MotionState(ids, p, v, sizes, types))
    assert not np.allclose(got, plain)  # the stretch changed who counts as near
