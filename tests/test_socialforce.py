"""The social force motion model (trackers/motion/socialforce.py, Helbing & Molnar 1995)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roadtrack.trackers.motion import MOTION_MODELS, MotionState, get_motion_model
from roadtrack.trackers.motion.socialforce import SocialForce, circular_b, elliptical_b

POTENTIALS = ["elliptical", "circular"]


def make_state(positions, velocities, sizes, dt=1.0) -> MotionState:
    positions = np.asarray(positions, float).reshape(-1, 2)
    n = len(positions)
    return MotionState(np.arange(n, dtype=np.int64), positions,
                       np.asarray(velocities, float).reshape(n, 2),
                       np.asarray(sizes, float).reshape(n, 2), np.zeros(n, np.int64), dt)


def test_registered_and_config_errors():
    assert MOTION_MODELS["socialforce"] is SocialForce
    model = get_motion_model("socialforce", potential="circular", neighbor_dist=2.0)
    assert model.potential == "circular" and model.neighbor_dist == 2.0
    with pytest.raises(ValueError, match="potential"):
        SocialForce(potential="square")
    with pytest.raises(ValueError, match="sigma"):
        SocialForce(sigma=0.0)
    with pytest.raises(ValueError, match="fov_weight"):
        SocialForce(fov_weight=1.5)
    with pytest.raises(ValueError, match="no parameter"):
        get_motion_model("socialforce", tau=1.0)


# -- the potential and its gradient ---------------------------------------------------------


def well_conditioned_pairs(rng, k, h):
    """r, s with p_i at least 0.1 h from the segment [p_j, p_j + s] (b smooth there)."""
    r = rng.normal(size=(4 * k, 2)) * 2 * h
    s = rng.normal(size=(4 * k, 2)) * 1.5 * h
    t = np.clip(np.einsum("ij,ij->i", r, s) / np.einsum("ij,ij->i", s, s), 0, 1)
    far = np.hypot(*(r - t[:, None] * s).T) > 0.1 * h
    return r[far][:k], s[far][:k]


def test_elliptical_b_is_the_papers_formula():
    rng = np.random.default_rng(0)
    r, s = well_conditioned_pairs(rng, 200, 50.0)
    b, _ = elliptical_b(r, s)
    a, c, m = np.hypot(*r.T), np.hypot(*(r - s).T), np.hypot(*s.T)
    np.testing.assert_allclose(2 * b, np.sqrt((a + c) ** 2 - m**2), rtol=1e-9)
    # no step: b = |r|; on the segment: b = 0; circular: |r| - radii
    np.testing.assert_allclose(elliptical_b(r, 0 * s)[0], a, rtol=1e-12)
    np.testing.assert_allclose(elliptical_b(0.3 * s, s)[0], 0.0, atol=1e-9 * m.max())
    np.testing.assert_allclose(circular_b(r, 7.0)[0], a - 7.0, rtol=1e-12)


@pytest.mark.parametrize("potential", POTENTIALS)
def test_analytic_gradient_matches_finite_differences(potential):
    model = SocialForce(potential=potential)
    rng = np.random.default_rng(1)
    h = 50.0
    r, s = well_conditioned_pairs(rng, 300, h)
    radius_sum = rng.uniform(0, 0.4 * h, len(r))
    potential_value = model.pair_potential(r, s, h, radius_sum)
    a, c = np.hypot(*r.T), np.hypot(*(r - s).T)
    b = (np.sqrt((a + c) ** 2 - np.hypot(*s.T) ** 2) / 2 if potential == "elliptical"
         else a - radius_sum)
    np.testing.assert_allclose(potential_value, model.v0 * h**2 * np.exp(-b / (model.sigma * h)),
                               rtol=1e-9)
    force = model.pair_force(r, s, h, radius_sum)
    eps = 1e-4 * h
    numeric = np.empty_like(force)
    for axis in range(2):
        step = np.zeros(2)
        step[axis] = eps
        numeric[:, axis] = -(model.pair_potential(r + step, s, h, radius_sum)
                             - model.pair_potential(r - step, s, h, radius_sum)) / (2 * eps)
    scale = np.abs(force).max()
    assert scale > 0
    np.testing.assert_allclose(force, numeric, rtol=1e-5, atol=1e-7 * scale)
    # repulsive: the force increases b, i.e. points away from the other agent's ellipse
    assert np.all(np.einsum("ij,ij->i", force, numeric) > 0)


# -- pairs of agents ------------------------------------------------------------------------


@pytest.mark.parametrize("potential", POTENTIALS)
def test_head_on_agents_push_apart_symmetrically(potential):
    model = SocialForce(potential=potential)
    state = make_state([[0, 0], [60, 10]], [[3, 0], [-3, 0]], [[40, 100], [40, 100]])
    new, carry = model.predict(state)
    assert carry is None
    delta = new - state.velocities
    np.testing.assert_allclose(delta[0], -delta[1], atol=1e-12)
    assert np.hypot(*delta[0]) > 0.05  # a real correction, but modest (< 1/6 of the speed)
    assert np.hypot(*delta[0]) < 0.5
    assert delta[0, 1] < 0 < delta[1, 1]  # i is below j and turns down, j turns up
    assert delta[0] @ (state.positions[0] - state.positions[1]) > 0


@pytest.mark.parametrize("angle_deg, seen", [(0, True), (60, True), (-95, True), (105, False),
                                             (180, False), (-150, False)])
@pytest.mark.parametrize("fov_weight", [0.5, 0.2])
def test_field_of_view_weight(angle_deg, seen, fov_weight):
    """i walks along +x; a standing j 50 px away at angle_deg: outside +-100 deg it counts c."""
    model = SocialForce(fov_weight=fov_weight)
    theta = math.radians(angle_deg)
    p_j = 50.0 * np.array([math.cos(theta), math.sin(theta)])
    state = make_state([[0, 0], p_j], [[2, 0], [0, 0]], [[40, 100], [40, 100]])
    delta = model.predict(state)[0][0] - state.velocities[0]
    full = model.pair_force(-p_j, np.zeros(2), 100.0)[0]
    assert full @ p_j < 0  # pushed away from j
    np.testing.assert_allclose(delta, full * (1.0 if seen else fov_weight), rtol=1e-12)


def test_no_heading_sees_all_round():
    model = SocialForce()
    state = make_state([[0, 0], [-50, 0]], [[0, 0], [0, 0]], [[40, 100], [40, 100]])
    new = model.velocity_update(state, np.zeros((2, 2)))
    full = model.pair_force(np.array([50.0, 0.0]), np.zeros(2), 100.0)[0]
    np.testing.assert_allclose(new[0], full, rtol=1e-12)


def test_beyond_cut_off_nothing_changes():
    model = SocialForce(neighbor_dist=3.0)
    v = np.array([[2.5, -1.0], [-1.0, 0.5]])
    for n, positions in ((1, [[10, 20]]), (2, [[0, 0], [300.5, 0]])):
        state = make_state(positions, v[:n], [[40, 100]] * n)
        np.testing.assert_array_equal(model.predict(state)[0], v[:n])
    # exactly at the cut-off (3 h = 300 px) is beyond it; just inside: a (tiny) correction
    state = make_state([[0, 0], [300, 0]], v, [[40, 100]] * 2)
    np.testing.assert_array_equal(model.predict(state)[0], v)
    state = make_state([[0, 0], [290, 0]], v, [[40, 100]] * 2)
    assert np.all(model.predict(state)[0] != v)


def test_cut_off_and_strength_scale_with_the_height_of_the_agent_feeling_it():
    """A tall i sees a small j 100 px away (3 h_i = 300 px); j does not see i (3 h_j = 60 px)."""
    model = SocialForce(neighbor_dist=3.0)
    v = np.array([[1.0, 0.0], [0.0, 1.0]])
    state = make_state([[0, 0], [0, 100]], v, [[40, 100], [8, 20]])
    new = model.predict(state)[0]
    assert new[0, 1] < v[0, 1]  # i pushed away from j
    np.testing.assert_array_equal(new[1], v[1])
    i, j = model.neighbours(state.positions, state.sizes[:, 1])
    assert list(zip(i, j, strict=True)) == [(0, 1)]


@pytest.mark.parametrize("potential", POTENTIALS)
def test_prediction_is_the_weighted_sum_of_pair_forces(potential):
    """Brute force over all pairs: i's height, j's step v_j * step_time, both widths, weight c."""
    model = SocialForce(potential=potential, radius_factor=0.8, max_speed_factor=100.0)
    rng = np.random.default_rng(4)
    n = 15
    positions = rng.uniform(0, 250, (n, 2))
    velocities = rng.uniform(-3, 3, (n, 2))
    sizes = np.column_stack([rng.uniform(10, 60, n), rng.uniform(30, 150, n)])
    expected = velocities.copy()
    pairs = 0
    for i in range(n):
        for j in range(n):
            r = positions[i] - positions[j]
            if i == j or np.hypot(*r) >= 3.0 * sizes[i, 1]:
                continue
            pairs += 1
            f = model.pair_force(r, velocities[j] * 50.0, sizes[i, 1],
                                 0.8 * (sizes[i, 0] + sizes[j, 0]) / 2)[0]
            cos = -(f @ velocities[i]) / (np.hypot(*f) * np.hypot(*velocities[i]))
            expected[i] += f * (1.0 if cos >= math.cos(math.radians(100)) else 0.5)
    assert pairs > 20
    new = model.predict(make_state(positions, velocities, sizes))[0]
    np.testing.assert_allclose(new, expected, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("potential", POTENTIALS)
def test_pixel_scale_equivariance(potential):
    """Lengths in box heights: scaling positions, sizes and velocities by k scales v' by k."""
    model = SocialForce(potential=potential)
    rng = np.random.default_rng(2)
    positions = rng.uniform(0, 300, (12, 2))
    velocities = rng.uniform(-3, 3, (12, 2))
    sizes = np.column_stack([rng.uniform(20, 60, 12), rng.uniform(60, 150, 12)])
    base = model.predict(make_state(positions, velocities, sizes))[0]
    assert not np.allclose(base, velocities)
    scaled = model.predict(make_state(4 * positions, 4 * velocities, 4 * sizes))[0]
    np.testing.assert_allclose(scaled, 4 * base, rtol=1e-9, atol=1e-12)


def test_driving_term_relaxes_toward_v_pref():
    model = SocialForce(relaxation_time=8.0, max_speed_floor=1.0)
    state = make_state([[0, 0]], [[1.0, 0.0]], [[40, 100]], dt=2.0)
    new = model.velocity_update(state, np.array([[3.0, -1.0]]))
    np.testing.assert_allclose(new, [[1.0 + 2 * 2 / 8, -2 / 8]], rtol=1e-12)


def test_max_speed_respected():
    model = SocialForce(v0=1.0, max_speed_factor=1.3, max_speed_floor=0.01)
    state = make_state([[0, 0], [30, 5], [-20, 0]], [[2, 0], [-2, 0], [0, 0]],
                       [[40, 100], [40, 100], [40, 50]])
    new = model.predict(state)[0]
    speed = np.hypot(*new.T)
    np.testing.assert_allclose(speed, [1.3 * 2 + 1.0, 1.3 * 2 + 1.0, 0.5], rtol=1e-12)


def test_neighbours_are_all_pairs_within_the_cut_off():
    model = SocialForce(neighbor_dist=1.5)
    rng = np.random.default_rng(3)
    positions = rng.uniform(0, 500, (80, 2))
    heights = rng.uniform(10, 100, 80)
    i, j = model.neighbours(positions, heights)
    dist = np.hypot(*(positions[:, None] - positions[None]).transpose(2, 0, 1))
    expected = np.argwhere((dist < 1.5 * heights[:, None]) & ~np.eye(80, dtype=bool))
    assert len(expected) > 0
    assert sorted(zip(i.tolist(), j.tolist(), strict=True)) == sorted(map(tuple, expected.tolist()))


def test_coincident_with_a_moving_neighbour_is_pushed_out_of_its_way():
    """At the focus p_j the elliptical gradient diverges: capped, so i is pushed (finite) away
    from j's step, i.e. along -v_j, at its max speed; two standing coincident agents feel 0."""
    model = SocialForce()
    state = make_state([[0, 0], [0, 0]], [[0, 0], [2, 0]], [[40, 100], [40, 100]])
    new = model.predict(state)[0]
    np.testing.assert_allclose(new[0], [-0.01 * 100, 0.0], atol=1e-12)
    standing = make_state([[0, 0], [0, 0]], [[0, 0], [0, 0]], [[40, 100], [40, 100]])
    np.testing.assert_array_equal(model.predict(standing)[0], np.zeros((2, 2)))


def test_empty_state_and_one_agent():
    model = SocialForce()
    new, carry = model.predict(MotionState.empty(), "kept")
    assert new.shape == (0, 2) and carry == "kept"
    state = make_state([[5, 5]], [[2.0, -1.0]], [[40, 100]])
    np.testing.assert_array_equal(model.predict(state)[0], [[2.0, -1.0]])


# -- properties (hypothesis) ----------------------------------------------------------------

# Small grids of dyadic values: coincident agents and zero velocities are common, and sums of
# positions and offsets are exact, so translation invariance can be checked tightly.
coords = st.integers(0, 12).map(lambda x: x * 8.0)
speeds = st.sampled_from([0.0, 0.0, 0.5, -0.5, 2.0, -3.0])
agent = st.tuples(coords, coords, speeds, speeds, st.sampled_from([16.0, 40.0]),
                  st.sampled_from([32.0, 64.0, 100.0]))
scenes = st.lists(agent, min_size=1, max_size=9)


def scene_state(scene) -> MotionState:
    a = np.array(scene, float)
    return make_state(a[:, :2], a[:, 2:4], a[:, 4:6])


@pytest.mark.parametrize("potential", POTENTIALS)
@settings(max_examples=40, deadline=None)
@given(scene=scenes, data=st.data())
def test_properties(potential, scene, data):
    model = SocialForce(potential=potential)
    state = scene_state(scene)
    n = len(state)
    new = model.predict(state)[0]
    assert new.shape == (n, 2) and np.all(np.isfinite(new))
    v_max = model.max_speed_factor * np.hypot(*state.velocities.T) + (
        model.max_speed_floor * state.sizes[:, 1])
    assert np.all(np.hypot(*new.T) <= v_max * (1 + 1e-12))
    # permutation equivariance
    perm = np.array(data.draw(st.permutations(range(n))), dtype=np.int64)
    permuted = MotionState(state.ids[perm], state.positions[perm], state.velocities[perm],
                           state.sizes[perm], state.types[perm])
    np.testing.assert_allclose(model.predict(permuted)[0], new[perm], rtol=1e-9, atol=1e-9)
    # translation invariance
    offset = np.array([data.draw(st.integers(-4096, 4096)), data.draw(st.integers(-4096, 4096))],
                      float)
    moved = make_state(state.positions + offset, state.velocities, state.sizes)
    np.testing.assert_allclose(model.predict(moved)[0], new, rtol=1e-9, atol=1e-9)
