"""ORCA (trackers/motion/orca.py) against RVO2 (pyrvo, the C++ library) and its own fallback.

RVO2 computes in float32, ours in float64. The scenes are float32-representable (pyrvo rounds
its inputs to float32), so differences come only from RVO2's float32 arithmetic:

- neighbours: the same agents in the same order;
- ORCA lines: equal to float32 rounding (relative 1e-5 of the line's magnitude);
- where the 2-D LP is feasible the optimum is unique and continuous: velocities within 1e-3 px/s
  (seen: <= 3e-4 at speeds of 30-300 px/s);
- where it is infeasible (linearProgram3), the result is the minimiser of the largest
  violation, which float32 cancellation in RVO2 disturbs: RVO2's result can leave its own
  max-speed disc (by up to a few px/s in these scenes), and where the minimiser is nearly
  degenerate it lands elsewhere. Asserted: our largest violation is no worse than that of RVO2's
  velocity (clipped onto the disc), to 1e-9 relative; the typical distance is ~1e-5 px/s.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from roadtrack.trackers.motion import MotionState, get_motion_model
from roadtrack.trackers.motion.orca import (
    orca_lines,
    orca_neighbors,
    orca_solve,
    orca_velocities,
)

DT = 1 / 30  # s per step
F32 = np.float32


@pytest.fixture(scope="module")
def pyrvo():
    if os.environ.get("CI", "").lower() == "true":
        import pyrvo  # noqa: F401 - on CI the test extra must be there
    return pytest.importorskip("pyrvo")


def scene(n: int, seed: int, dt: float = DT):
    """A jittered grid, 75 px apart (+-25 px), radii 5-30 px, speeds ~2 px per step.

    The density is the same for every n (1000 agents cover about 2400 x 2400 px; ~200 fill a
    1000 x 1000 px area): denser, nearly every agent would overlap a neighbour and the LP would
    almost never be feasible. Velocities in px/s (px per step / dt)."""
    rng = np.random.default_rng(seed)
    g = int(np.ceil(np.sqrt(n)))
    cells = rng.choice(g * g, n, replace=False)
    pos = np.stack([cells % g, cells // g], axis=1) * 75.0 + rng.uniform(-25, 25, (n, 2))
    rad = rng.uniform(5, 30, n)
    vel = rng.normal(0, 2, (n, 2)) / dt
    pref = vel + rng.normal(0, 2 / 3, (n, 2)) / dt
    vmax = np.linalg.norm(pref, axis=1) * rng.uniform(1.0, 1.5, n) + 1 / dt
    return tuple(a.astype(F32).astype(np.float64) for a in (pos, vel, pref, rad, vmax))


def rvo2_step(pyrvo, pos, vel, pref, rad, vmax, neighbor_dist, max_neighbors, horizon, dt):
    """One RVO2 step: new velocities, neighbour lists, ORCA lines (point, direction)."""
    sim = pyrvo.RVOSimulator()  # fresh: clear_agents() leaves a stale neighbour tree
    sim.set_time_step(dt)
    for i in range(len(pos)):
        sim.add_agent(tuple(pos[i]), neighbor_dist, max_neighbors, horizon, horizon,
                      float(rad[i]), float(vmax[i]), tuple(vel[i]))
        sim.set_agent_pref_velocity(i, tuple(pref[i]))
    sim.do_step()
    new = np.array([sim.get_agent_velocity(i).to_tuple() for i in range(len(pos))])
    nbrs, lines = [], []
    for i in range(len(pos)):
        nbrs.append([sim.get_agent_agent_neighbor(i, j)
                     for j in range(sim.get_agent_num_agent_neighbors(i))])
        rows = [sim.get_agent_orca_line(i, j) for j in range(sim.get_agent_num_orca_lines(i))]
        lines.append(np.array([[*point, *direction] for direction, point in rows]).reshape(-1, 4))
    return new, nbrs, lines


def max_violation(lines: np.ndarray, v: np.ndarray) -> float:
    """The largest distance by which v lies right of (outside) a line's half-plane."""
    return float(np.max(lines[:, 2] * (lines[:, 1] - v[1]) - lines[:, 3] * (lines[:, 0] - v[0])))


def pair_kinds(pos, vel, rad, nbrs, horizon):
    """Counts of (colliding, cut-off, legs) agent-neighbour pairs."""
    has = nbrs >= 0
    b = np.where(has, nbrs, 0)
    a = np.arange(len(pos))[:, None]
    rel = pos[b] - pos[a]
    w = vel[a] - vel[b] - rel / horizon
    d2 = (rel ** 2).sum(-1)
    r2 = (rad[a] + rad[b]) ** 2
    colliding = has & (d2 <= r2)
    dot = (w * rel).sum(-1)
    cutoff = has & ~colliding & (dot < 0) & (dot ** 2 > r2 * (w ** 2).sum(-1))
    return int(colliding.sum()), int(cutoff.sum()), int((has & ~colliding & ~cutoff).sum())


CASES = [  # n, seed, dt (s), time horizon (s)
    pytest.param(10, 1, DT, 1.0, id="10"),
    pytest.param(30, 2, DT, 1.0, id="30"),
    pytest.param(100, 3, DT, 1.0, id="100"),
    pytest.param(100, 4, 1.0, 10.0, id="100-frames"),  # the tracker's units: px/frame, frames
    pytest.param(300, 5, DT, 1.0, id="300"),
    pytest.param(1000, 6, DT, 1.0, id="1000"),  # about 0.1 s: not marked slow
]


@pytest.mark.parametrize(("n", "seed", "dt", "horizon"), CASES)
def test_matches_rvo2(pyrvo, n, seed, dt, horizon) -> None:
    pos, vel, pref, rad, vmax = scene(n, seed, dt)
    nd, k = 200.0, 10
    ours, feasible, nbrs = orca_solve(pos, vel, pref, rad, vmax, nd, k, horizon, dt)
    ref, ref_nbrs, ref_lines = rvo2_step(pyrvo, pos, vel, pref, rad, vmax, nd, k, horizon, dt)

    assert [row[row >= 0].tolist() for row in nbrs] == ref_nbrs
    lines = orca_lines(pos, vel, rad, nbrs, horizon, dt)
    for i, ref_i in enumerate(ref_lines):
        mine = lines[i, :len(ref_i)]
        scale = np.abs(ref_i).max(axis=1, keepdims=True)
        assert np.all(np.abs(mine - ref_i) <= 1e-5 * np.maximum(scale, 1.0)), i

    assert np.all(np.linalg.norm(ours, axis=1) <= vmax + 1e-9)
    dist = np.linalg.norm(ours - ref, axis=1)
    if feasible.any():
        assert dist[feasible].max() <= 1e-3

    # Infeasible: at least as good as RVO2 in linearProgram3's objective (largest violation,
    # within the max-speed disc), RVO2's velocity clipped onto the disc it may have left.
    speed = np.linalg.norm(ref, axis=1)
    ref_in_disc = ref * np.minimum(1.0, vmax / np.maximum(speed, 1e-300))[:, None]
    for i in np.flatnonzero(~feasible):
        line_i = lines[i, :len(ref_lines[i])]
        ours_v, ref_v = max_violation(line_i, ours[i]), max_violation(line_i, ref_in_disc[i])
        assert ours_v > 0
        assert ours_v <= ref_v + 1e-9 * (1 + abs(ref_v)), i
    if n >= 100:
        colliding, cutoff, legs = pair_kinds(pos, vel, rad, nbrs, horizon)
        assert colliding and cutoff and legs and (~feasible).any() and feasible.mean() > 0.5
        print(f"n={n}: {feasible.sum()} feasible, max |ours - RVO2| {dist[feasible].max():.2g}; "
              f"{(~feasible).sum()} infeasible, |ours - RVO2| median "
              f"{np.median(dist[~feasible]):.2g}, max {dist[~feasible].max():.2g} px/s "
              f"(RVO2 exceeds max speed by up to {(speed - vmax).max():.2g} px/s)")

    slow, slow_feasible, _ = orca_solve(pos, vel, pref, rad, vmax, nd, k, horizon, dt,
                                        use_numba=False)
    assert np.abs(ours - slow).max() <= 1e-12
    assert np.array_equal(feasible, slow_feasible)


def test_empty_and_single_agent() -> None:
    z = np.zeros((0, 2))
    assert orca_velocities(z, z, z, np.zeros(0), np.zeros(0), 100.0, 10, 1.0, 1.0).shape == (0, 2)
    one = np.array([[5.0, 5.0]])
    for use_numba in (True, False):
        slow = orca_velocities(one, one, np.array([[3.0, 4.0]]), np.array([10.0]),
                               np.array([10.0]), 100.0, 10, 1.0, 1.0, use_numba)
        fast = orca_velocities(one, one, np.array([[30.0, 40.0]]), np.array([10.0]),
                               np.array([10.0]), 100.0, 10, 1.0, 1.0, use_numba)
        np.testing.assert_allclose(slow, [[3.0, 4.0]], rtol=0, atol=1e-12)
        np.testing.assert_allclose(fast, [[6.0, 8.0]], rtol=0, atol=1e-12)


@pytest.mark.parametrize("use_numba", [True, False])
def test_coincident_agents_are_finite_and_reciprocal(use_numba) -> None:
    # Two coincident, equal velocity (RVO2 divides by zero here).
    pos = np.array([[10.0, 10.0], [10.0, 10.0]])
    vel = np.zeros((2, 2))
    out = orca_velocities(pos, vel, vel, np.full(2, 5.0), np.full(2, 100.0), 50.0, 10, 1.0,
                          1.0, use_numba)
    assert np.isfinite(out).all()
    np.testing.assert_allclose(out[0], -out[1], atol=1e-12)
    assert out[0, 0] >= 5.0 - 1e-12  # each moves half the overlap (10 px) in one step
    # Many coincident agents, equal and different velocities, and one on the path of another.
    rng = np.random.default_rng(0)
    pos = np.repeat([[0.0, 0.0], [40.0, 0.0]], [7, 3], axis=0)
    vel = np.concatenate([np.zeros((3, 2)), rng.normal(0, 3, (7, 2))])
    vel[-1] = (pos[0] - pos[-1])  # reaches the others exactly in one step (dt = 1)
    vmax = np.full(10, 4.0)
    out, _, _ = orca_solve(pos, vel, vel, np.full(10, 8.0), vmax, 100.0, 10, 2.0, 1.0, use_numba)
    assert np.isfinite(out).all()
    assert np.all(np.linalg.norm(out, axis=1) <= vmax + 1e-9)
    other, _, _ = orca_solve(pos, vel, vel, np.full(10, 8.0), vmax, 100.0, 10, 2.0, 1.0,
                             not use_numba)
    assert np.abs(out - other).max() <= 1e-12


@pytest.mark.parametrize("use_numba", [True, False])
def test_neighbors_nearest_strict_range_ties_by_index(use_numba) -> None:
    pos = np.array([[0.0, 0.0], [3.0, 0.0], [0.0, -3.0], [-3.0, 0.0], [1.0, 0.0], [5.0, 0.0]])
    nbrs = orca_neighbors(pos, 5.0, 3, use_numba)
    assert nbrs[0].tolist() == [4, 1, 2]  # 3 ties with 1 and 2: the lower indices win
    assert nbrs[5].tolist() == [1, 4, -1]  # 0 is at exactly 5.0: out of range (strict, as RVO2)
    assert orca_neighbors(pos, 5.0, 50).shape == (6, 5)
    assert orca_neighbors(pos[:1], 5.0, 10).shape == (1, 0)
    assert orca_neighbors(pos, 5.0, 0).shape == (6, 0)


@pytest.mark.parametrize("use_numba", [True, False])
@pytest.mark.parametrize("lattice", [True, False])
def test_neighbors_equal_brute_force(lattice, use_numba) -> None:
    rng = np.random.default_rng(7)
    if lattice:  # many exact ties, coincident agents included
        pos = rng.integers(0, 6, (120, 2)).astype(float)
    else:
        pos = rng.uniform(0, 100, (300, 2))
    for nd, k in ((2.5, 3), (15.0, 10), (1e9, 4)):
        d2 = ((pos[None] - pos[:, None]) ** 2).sum(-1)
        index = np.broadcast_to(np.arange(len(pos)), d2.shape)
        d2 = np.where((d2 < nd * nd) & (index != np.arange(len(pos))[:, None]), d2, np.inf)
        order = np.lexsort((index, d2), axis=-1)[:, :k]
        want = np.where(np.isfinite(np.take_along_axis(d2, order, 1)), order, -1)
        assert np.array_equal(orca_neighbors(pos, nd, k, use_numba), want)


def test_rejects_bad_input() -> None:
    p = np.zeros((2, 2))
    with pytest.raises(ValueError, match="dt"):
        orca_velocities(p, p, p, np.ones(2), np.ones(2), 10.0, 10, 1.0, 0.0)
    with pytest.raises(ValueError, match="rows"):
        orca_velocities(p, p, p, np.ones(3), np.ones(2), 10.0, 10, 1.0, 1.0)
    with pytest.raises(ValueError, match="finite"):
        orca_velocities(p, p, np.full((2, 2), np.nan), np.ones(2), np.ones(2), 10.0, 10, 1.0, 1.0)


def motion_state(positions, velocities, sizes) -> MotionState:
    n = len(positions)
    return MotionState(np.arange(n, dtype=np.int64), np.asarray(positions, float),
                       np.asarray(velocities, float), np.asarray(sizes, float),
                       np.zeros(n, np.int64))


def test_rvo_motion_model() -> None:
    model = get_motion_model("rvo")
    assert model.predict(MotionState.empty())[0].shape == (0, 2)
    # Far apart: everyone keeps the filter's velocity.
    state = motion_state([[0, 0], [1000, 0]], [[5, 0], [-5, 1]], [[20, 40], [20, 40]])
    np.testing.assert_allclose(model.predict(state)[0], state.velocities, atol=1e-12)
    # Head-on, 100 px apart (neighbour distance 3 * 40 px): both turn, reciprocally, and no
    # faster than 1.2 * 5 px/frame.
    state = motion_state([[0, 0], [100, 0]], [[5, 0], [-5, 0]], [[20, 40], [20, 40]])
    out, carry = model.predict(state)
    assert carry is None
    np.testing.assert_allclose(out[0], -out[1], atol=1e-12)
    assert abs(out[0, 1]) > 0.1 and np.linalg.norm(out[0]) <= 6.0 + 1e-9
    far = get_motion_model("rvo", neighbor_dist=2.0)  # 80 px < 100 px: no neighbours
    np.testing.assert_allclose(far.predict(state)[0], state.velocities, atol=1e-12)
    with pytest.raises(ValueError, match="no parameter"):
        get_motion_model("rvo", radius=3)
