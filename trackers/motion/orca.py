"""ORCA (van den Berg et al. 2011) for agents without obstacles, with RVO2's semantics.

`orca_velocities` gives every agent its new velocity from one snapshot of all agents (no
in-place sequential updates), as one `RVOSimulator::doStep` of RVO2 computes it before moving
the agents. Per agent, as RVO2's `Agent::computeNewVelocity`:

1. Neighbours: the `max_neighbors` nearest other agents with squared distance < neighbor_dist^2,
   nearest first (a `scipy.spatial.cKDTree` query). RVO2 breaks exact distance ties by the
   order its own k-d tree visits agents; here the lower agent index comes first. The order only
   matters where the LP is infeasible (linearProgram3 walks the lines in order) and for which of
   several equally distant agents takes the last place.
2. One ORCA half-plane per neighbour: not colliding (|p| > r): the smallest change u of the
   relative velocity that leaves the velocity obstacle truncated at time_horizon (projected on
   the cut-off disc or on a leg); colliding: the disc of time dt instead. The half-plane is
   {v : det(direction, point - v) <= 0} with point = v_A + u / 2.
3. The 2-D incremental LP (linearProgram1/2): the velocity nearest to v_pref in all half-planes
   and the max-speed disc. Where that is infeasible, linearProgram3: minimise the largest
   violation, starting from the line the 2-D LP failed on.

Deviations from RVO2: (a) where RVO2 divides by zero (NaN): two colliding agents whose
relative velocity is exactly p / dt (coincident agents with equal velocity included) get the
direction -p / |p|, or, coincident, +x for the lower index and -x for the other; (b) a result
that float cancellation put outside the max-speed disc is scaled back onto it (RVO2's float32
linearProgram3 can leave the disc by px/s; float64 by ~1e-10 relative).

RVO2 computes in float32, this in float64: results agree to float32 rounding where the LP is
feasible (tests/test_orca.py). Units are the caller's: positions and radii in one length unit,
velocities in length per time unit, time_horizon and dt in that time unit.

The per-agent LP runs in a numba kernel; `use_numba=False` runs a pure-numpy/pure-Python
version of the same computation (same operations in the same order), which the tests compare
the kernel against.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from scipy.spatial import cKDTree

RVO_EPSILON = 1e-5  # RVO2's threshold for (almost) parallel lines (unit directions)


# --------------------------------------------------------------------------------------------
# Neighbours


BRUTE_FORCE_MAX = 48  # up to this many agents, all pairs in numba beat building a k-d tree


def orca_neighbors(positions: np.ndarray, neighbor_dist: float, max_neighbors: int,
                   use_numba: bool = True) -> np.ndarray:
    """(n, k) int64 neighbour indices per agent, nearest first, padded with -1.

    k = min(max_neighbors, n - 1); a neighbour has squared distance < neighbor_dist^2 (strict,
    as RVO2). Equal distances: lower index first, also for the last place (independent of how
    cKDTree orders ties).
    """
    positions = np.asarray(positions, np.float64).reshape(-1, 2)
    n = len(positions)
    k = min(int(max_neighbors), n - 1)
    if k <= 0 or not neighbor_dist > 0:
        return np.full((n, 0), -1, np.int64)
    range_sq = neighbor_dist * neighbor_dist
    nearest_first = _nearest_first_numba if use_numba else _nearest_first
    if n <= BRUTE_FORCE_MAX:  # a tree costs more than it saves on a few agents
        every = np.ascontiguousarray(np.broadcast_to(np.arange(n), (n, n)))
        nbrs, _ = nearest_first(positions, np.arange(n), every, range_sq)
        nbrs = nbrs[:, :k]
        return np.where(nbrs < n, nbrs, -1).astype(np.int64)
    tree = cKDTree(positions)
    # k + 2: self, k neighbours, and one more to see whether the k-th place is a tie. The
    # bound is a hair above neighbor_dist; the exact strict test on d2 follows.
    q = min(k + 2, n)
    _, idx = tree.query(positions, k=q, distance_upper_bound=neighbor_dist * (1 + 1e-9))
    nbrs, d2 = nearest_first(positions, np.arange(n), idx.reshape(n, q).astype(np.int64),
                             range_sq)
    if q > k + 1:
        tied = np.flatnonzero(np.isfinite(d2[:, k]) & (d2[:, k] == d2[:, k - 1]))
        for i in tied:  # rare: fetch every agent as far as the k-th and choose by index
            ball = tree.query_ball_point(positions[i], np.sqrt(d2[i, k]) * (1 + 1e-9))
            row, _ = nearest_first(positions, np.array([i]), np.array([ball], np.int64),
                                   range_sq)
            nbrs[i] = row[0, :q]
    nbrs = nbrs[:, :k]
    return np.where(nbrs < n, nbrs, -1).astype(np.int64)


def _nearest_first(positions, agents, candidates, range_sq):
    """Candidates (m, c) of agents (m,) sorted by (d2, index), self and out of range last (as
    index n, d2 inf); returns (indices, d2)."""
    n = len(positions)
    found = candidates < n
    safe = np.where(found, candidates, 0)
    delta = positions[safe] - positions[agents][:, None, :]
    d2 = delta[..., 0] * delta[..., 0] + delta[..., 1] * delta[..., 1]
    keep = found & (safe != agents[:, None]) & (d2 < range_sq)
    d2 = np.where(keep, d2, np.inf)
    index = np.where(keep, safe, n)
    order = np.lexsort((index, d2), axis=-1)
    return np.take_along_axis(index, order, axis=1), np.take_along_axis(d2, order, axis=1)


def _nearest_first_numba(positions, agents, candidates, range_sq):
    index = np.empty(candidates.shape, np.int64)
    d2 = np.empty(candidates.shape)
    _nearest_first_kernel(positions, agents, candidates, range_sq, index, d2)
    return index, d2


@njit(cache=True)
def _nearest_first_kernel(positions, agents, candidates, range_sq, index, d2):
    """`_nearest_first` by insertion sort per row, into index, d2."""
    n = positions.shape[0]
    for r in range(candidates.shape[0]):
        a = agents[r]
        count = 0
        for j in range(candidates.shape[1]):
            b = candidates[r, j]
            if b >= n or b == a:
                continue
            dx = positions[b, 0] - positions[a, 0]
            dy = positions[b, 1] - positions[a, 1]
            dist = dx * dx + dy * dy
            if not dist < range_sq:
                continue
            i = count
            while i > 0 and (dist < d2[r, i - 1] or (dist == d2[r, i - 1] and b < index[r, i - 1])):
                d2[r, i] = d2[r, i - 1]
                index[r, i] = index[r, i - 1]
                i -= 1
            d2[r, i] = dist
            index[r, i] = b
            count += 1
        for j in range(count, candidates.shape[1]):
            index[r, j] = n
            d2[r, j] = np.inf


# --------------------------------------------------------------------------------------------
# Public entry point


def orca_velocities(positions: np.ndarray, velocities: np.ndarray, pref_velocities: np.ndarray,
                    radii: np.ndarray, max_speeds: np.ndarray, neighbor_dist: float,
                    max_neighbors: int, time_horizon: float, dt: float,
                    use_numba: bool = True) -> np.ndarray:
    """New velocity (n, 2) of every agent: ORCA against its neighbours, as one RVO2 step.

    positions, velocities, pref_velocities: (n, 2); radii, max_speeds: (n,) (>= 0);
    neighbor_dist: neighbourhood radius; max_neighbors: at most this many neighbours (nearest);
    time_horizon: > 0, the horizon of the velocity obstacles; dt: > 0, the step (the time
    scale of the "already colliding" case). Units are the caller's (see the module docstring).
    """
    return orca_solve(positions, velocities, pref_velocities, radii, max_speeds, neighbor_dist,
                      max_neighbors, time_horizon, dt, use_numba)[0]


def orca_solve(positions: np.ndarray, velocities: np.ndarray, pref_velocities: np.ndarray,
               radii: np.ndarray, max_speeds: np.ndarray, neighbor_dist: float,
               max_neighbors: int, time_horizon: float, dt: float, use_numba: bool = True
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`orca_velocities` plus, per agent, whether the 2-D LP was feasible (else linearProgram3
    gave the velocity) and the neighbour indices used ((n, k), -1 padded)."""
    pos, vel, pref, rad, vmax = _check_inputs(positions, velocities, pref_velocities, radii,
                                              max_speeds, time_horizon, dt)
    nbrs = orca_neighbors(pos, neighbor_dist, max_neighbors, use_numba)
    n = len(pos)
    out = np.zeros((n, 2))
    feasible = np.ones(n, np.bool_)
    if n == 0:
        return out, feasible, nbrs
    if use_numba:
        _orca_kernel(pos, vel, pref, rad, vmax, nbrs, 1.0 / float(time_horizon), float(dt),
                     out, feasible)
    else:
        _orca_fallback(pos, vel, pref, rad, vmax, nbrs, 1.0 / float(time_horizon), float(dt),
                       out, feasible)
    return out, feasible, nbrs


def orca_lines(positions: np.ndarray, velocities: np.ndarray, radii: np.ndarray,
               neighbors: np.ndarray, time_horizon: float, dt: float) -> np.ndarray:
    """The ORCA half-planes (n, k, 4): point x, y, direction x, y per neighbour (NaN padded).

    The half-plane of agent i and neighbour j is {v : det(direction, point - v) <= 0}, i.e.
    left of the directed line. Pure numpy; the kernel builds the same lines itself.
    """
    pos = np.asarray(positions, np.float64).reshape(-1, 2)
    vel = np.asarray(velocities, np.float64).reshape(-1, 2)
    rad = np.asarray(radii, np.float64).reshape(-1)
    return _lines_numpy(pos, vel, rad, np.asarray(neighbors, np.int64),
                        1.0 / float(time_horizon), float(dt))


def _check_inputs(positions, velocities, pref_velocities, radii, max_speeds, time_horizon, dt):
    pos = np.ascontiguousarray(positions, np.float64).reshape(-1, 2)
    n = len(pos)
    vel = np.ascontiguousarray(velocities, np.float64).reshape(-1, 2)
    pref = np.ascontiguousarray(pref_velocities, np.float64).reshape(-1, 2)
    rad = np.ascontiguousarray(radii, np.float64).reshape(-1)
    vmax = np.ascontiguousarray(max_speeds, np.float64).reshape(-1)
    for name, a in (("velocities", vel), ("pref_velocities", pref), ("radii", rad),
                    ("max_speeds", vmax)):
        if len(a) != n:
            raise ValueError(f"{name} has {len(a)} rows, positions {n}")
    for name, a in (("positions", pos), ("velocities", vel), ("pref_velocities", pref),
                    ("radii", rad), ("max_speeds", vmax)):
        if not np.isfinite(a).all():
            raise ValueError(f"{name} must be finite")
    if (rad < 0).any() or (vmax < 0).any():
        raise ValueError("radii and max_speeds must be >= 0")
    if not (time_horizon > 0 and dt > 0):
        raise ValueError(f"time_horizon ({time_horizon}) and dt ({dt}) must be > 0")
    return pos, vel, pref, rad, vmax


# --------------------------------------------------------------------------------------------
# The numba kernel. A line is a row (point x, point y, direction x, direction y).


@njit(cache=True)
def _orca_line(px, py, vx, vy, r_a, qx, qy, wvx, wvy, r_b, inv_th, dt, lower, line):
    """ORCA half-plane of agent A (p, v, r_a) against B (q, wv, r_b) into `line` (4,)."""
    rx = qx - px
    ry = qy - py
    rvx = vx - wvx
    rvy = vy - wvy
    dist_sq = rx * rx + ry * ry
    comb = r_a + r_b
    comb_sq = comb * comb
    if dist_sq > comb_sq:
        wx = rvx - inv_th * rx
        wy = rvy - inv_th * ry
        w_len_sq = wx * wx + wy * wy
        dot = wx * rx + wy * ry
        if dot < 0.0 and dot * dot > comb_sq * w_len_sq:
            # Project on the cut-off disc.
            w_len = math.sqrt(w_len_sq)
            inv = 1.0 / w_len
            ux = wx * inv
            uy = wy * inv
            dx = uy
            dy = -ux
            s = comb * inv_th - w_len
            du_x = s * ux
            du_y = s * uy
        else:
            # Project on a leg.
            leg = math.sqrt(dist_sq - comb_sq)
            inv = 1.0 / dist_sq
            if rx * wy - ry * wx > 0.0:
                dx = (rx * leg - ry * comb) * inv
                dy = (rx * comb + ry * leg) * inv
            else:
                dx = -((rx * leg + ry * comb) * inv)
                dy = -((-rx * comb + ry * leg) * inv)
            s = rvx * dx + rvy * dy
            du_x = s * dx - rvx
            du_y = s * dy - rvy
    else:
        # Colliding: the cut-off disc of time dt.
        inv_dt = 1.0 / dt
        wx = rvx - inv_dt * rx
        wy = rvy - inv_dt * ry
        w_len = math.sqrt(wx * wx + wy * wy)
        if w_len > 0.0:
            inv = 1.0 / w_len
            ux = wx * inv
            uy = wy * inv
        elif dist_sq > 0.0:
            inv = 1.0 / math.sqrt(dist_sq)
            ux = -rx * inv
            uy = -ry * inv
        else:
            ux = 1.0 if lower else -1.0
            uy = 0.0
        dx = uy
        dy = -ux
        s = comb * inv_dt - w_len
        du_x = s * ux
        du_y = s * uy
    line[0] = vx + 0.5 * du_x
    line[1] = vy + 0.5 * du_y
    line[2] = dx
    line[3] = dy


@njit(cache=True)
def _lp1(lines, line_no, radius, opt_x, opt_y, direction_opt, result):
    """Optimum on line `line_no` within the disc and lines 0..line_no-1; False: none."""
    px = lines[line_no, 0]
    py = lines[line_no, 1]
    dx = lines[line_no, 2]
    dy = lines[line_no, 3]
    dot = px * dx + py * dy
    disc = dot * dot + radius * radius - (px * px + py * py)
    if disc < 0.0:
        return False
    sq = math.sqrt(disc)
    t_left = -dot - sq
    t_right = -dot + sq
    for i in range(line_no):
        denom = dx * lines[i, 3] - dy * lines[i, 2]
        numer = lines[i, 2] * (py - lines[i, 1]) - lines[i, 3] * (px - lines[i, 0])
        if abs(denom) <= 1e-5:  # RVO_EPSILON: (almost) parallel
            if numer < 0.0:
                return False
            continue
        t = numer / denom
        if denom >= 0.0:
            t_right = min(t_right, t)
        else:
            t_left = max(t_left, t)
        if t_left > t_right:
            return False
    if direction_opt:
        t = t_right if opt_x * dx + opt_y * dy > 0.0 else t_left
    else:
        t = dx * (opt_x - px) + dy * (opt_y - py)
        if t < t_left:
            t = t_left
        elif t > t_right:
            t = t_right
    result[0] = px + t * dx
    result[1] = py + t * dy
    return True


@njit(cache=True)
def _lp2(lines, n_lines, radius, opt_x, opt_y, direction_opt, result):
    """The 2-D LP over lines[:n_lines] and the disc; returns the failing line or n_lines."""
    if direction_opt:
        result[0] = opt_x * radius
        result[1] = opt_y * radius
    elif opt_x * opt_x + opt_y * opt_y > radius * radius:
        inv = 1.0 / math.sqrt(opt_x * opt_x + opt_y * opt_y)
        result[0] = opt_x * inv * radius
        result[1] = opt_y * inv * radius
    else:
        result[0] = opt_x
        result[1] = opt_y
    for i in range(n_lines):
        if lines[i, 2] * (lines[i, 1] - result[1]) - lines[i, 3] * (lines[i, 0] - result[0]) > 0.0:
            if not _lp1(lines, i, radius, opt_x, opt_y, direction_opt, result):
                return i
    return n_lines


@njit(cache=True)
def _lp3(lines, n_lines, begin_line, radius, result, proj):
    """linearProgram3: minimise the largest violation of lines[begin_line:n_lines]."""
    distance = 0.0
    for i in range(begin_line, n_lines):
        pix = lines[i, 0]
        piy = lines[i, 1]
        dix = lines[i, 2]
        diy = lines[i, 3]
        if dix * (piy - result[1]) - diy * (pix - result[0]) > distance:
            n_proj = 0
            for j in range(i):
                pjx = lines[j, 0]
                pjy = lines[j, 1]
                djx = lines[j, 2]
                djy = lines[j, 3]
                determinant = dix * djy - diy * djx
                if abs(determinant) <= 1e-5:  # RVO_EPSILON
                    if dix * djx + diy * djy > 0.0:
                        continue  # same direction
                    qx = 0.5 * (pix + pjx)
                    qy = 0.5 * (piy + pjy)
                else:
                    s = (djx * (piy - pjy) - djy * (pix - pjx)) / determinant
                    qx = pix + s * dix
                    qy = piy + s * diy
                ex = djx - dix
                ey = djy - diy
                inv = 1.0 / math.sqrt(ex * ex + ey * ey)
                proj[n_proj, 0] = qx
                proj[n_proj, 1] = qy
                proj[n_proj, 2] = ex * inv
                proj[n_proj, 3] = ey * inv
                n_proj += 1
            keep_x = result[0]
            keep_y = result[1]
            if _lp2(proj, n_proj, radius, -diy, dix, True, result) < n_proj:
                # In principle impossible (the current result is feasible); float error.
                result[0] = keep_x
                result[1] = keep_y
            distance = dix * (piy - result[1]) - diy * (pix - result[0])


@njit(cache=True)
def _orca_kernel(pos, vel, pref, rad, vmax, nbrs, inv_th, dt, out, feasible):
    n = pos.shape[0]
    k = nbrs.shape[1]
    lines = np.empty((max(k, 1), 4))
    proj = np.empty((max(k, 1), 4))
    result = np.empty(2)
    for a in range(n):
        n_lines = 0
        for c in range(k):
            b = nbrs[a, c]
            if b < 0:
                break
            _orca_line(pos[a, 0], pos[a, 1], vel[a, 0], vel[a, 1], rad[a],
                       pos[b, 0], pos[b, 1], vel[b, 0], vel[b, 1], rad[b],
                       inv_th, dt, a < b, lines[n_lines])
            n_lines += 1
        fail = _lp2(lines, n_lines, vmax[a], pref[a, 0], pref[a, 1], False, result)
        feasible[a] = fail == n_lines
        if fail < n_lines:
            _lp3(lines, n_lines, fail, vmax[a], result, proj)
        speed_sq = result[0] * result[0] + result[1] * result[1]
        if speed_sq > vmax[a] * vmax[a]:
            # Float cancellation (linearProgram1 on far-away projected lines) may leave the
            # disc by a hair (float64) or much more (RVO2's float32): back onto it.
            scale = vmax[a] / math.sqrt(speed_sq)
            result[0] *= scale
            result[1] *= scale
        out[a, 0] = result[0]
        out[a, 1] = result[1]


# --------------------------------------------------------------------------------------------
# The fallback: lines in numpy for all pairs at once, the LP in plain Python.


def _lines_numpy(pos, vel, rad, nbrs, inv_th, dt):
    n, k = nbrs.shape
    has = nbrs >= 0
    b = np.where(has, nbrs, 0)
    a = np.broadcast_to(np.arange(n)[:, None], (n, k))
    rx = pos[b, 0] - pos[a, 0]
    ry = pos[b, 1] - pos[a, 1]
    rvx = vel[a, 0] - vel[b, 0]
    rvy = vel[a, 1] - vel[b, 1]
    dist_sq = rx * rx + ry * ry
    comb = rad[a] + rad[b]
    comb_sq = comb * comb
    with np.errstate(divide="ignore", invalid="ignore"):
        # Not colliding.
        wx = rvx - inv_th * rx
        wy = rvy - inv_th * ry
        w_len_sq = wx * wx + wy * wy
        dot = wx * rx + wy * ry
        w_len = np.sqrt(w_len_sq)
        inv = 1.0 / w_len
        cut_ux = wx * inv
        cut_uy = wy * inv
        s_cut = comb * inv_th - w_len
        leg = np.sqrt(dist_sq - comb_sq)
        inv_d = 1.0 / dist_sq
        left = rx * wy - ry * wx > 0.0
        leg_dx = np.where(left, (rx * leg - ry * comb) * inv_d, -((rx * leg + ry * comb) * inv_d))
        leg_dy = np.where(left, (rx * comb + ry * leg) * inv_d, -((-rx * comb + ry * leg) * inv_d))
        s_leg = rvx * leg_dx + rvy * leg_dy
        # Colliding.
        inv_dt = 1.0 / dt
        cx = rvx - inv_dt * rx
        cy = rvy - inv_dt * ry
        c_len = np.sqrt(cx * cx + cy * cy)
        c_inv = 1.0 / c_len
        p_inv = 1.0 / np.sqrt(dist_sq)
        moving = c_len > 0.0
        apart = dist_sq > 0.0
        sign = np.where(a < b, 1.0, -1.0)
        col_ux = np.where(moving, cx * c_inv, np.where(apart, -rx * p_inv, sign))
        col_uy = np.where(moving, cy * c_inv, np.where(apart, -ry * p_inv, 0.0))
        s_col = comb * inv_dt - c_len

    colliding = ~(dist_sq > comb_sq)
    cutoff = ~colliding & (dot < 0.0) & (dot * dot > comb_sq * w_len_sq)
    dx = np.select([colliding, cutoff], [col_uy, cut_uy], leg_dx)
    dy = np.select([colliding, cutoff], [-col_ux, -cut_ux], leg_dy)
    du_x = np.select([colliding, cutoff], [s_col * col_ux, s_cut * cut_ux], s_leg * leg_dx - rvx)
    du_y = np.select([colliding, cutoff], [s_col * col_uy, s_cut * cut_uy], s_leg * leg_dy - rvy)
    lines = np.stack([vel[a, 0] + 0.5 * du_x, vel[a, 1] + 0.5 * du_y, dx, dy], axis=-1)
    lines[~has] = np.nan
    return lines


def _py_lp1(lines, line_no, radius, opt, direction_opt, result):
    px, py, dx, dy = lines[line_no]
    dot = px * dx + py * dy
    disc = dot * dot + radius * radius - (px * px + py * py)
    if disc < 0.0:
        return None
    sq = math.sqrt(disc)
    t_left, t_right = -dot - sq, -dot + sq
    for qx, qy, ex, ey in lines[:line_no]:
        denom = dx * ey - dy * ex
        numer = ex * (py - qy) - ey * (px - qx)
        if abs(denom) <= RVO_EPSILON:
            if numer < 0.0:
                return None
            continue
        t = numer / denom
        if denom >= 0.0:
            t_right = min(t_right, t)
        else:
            t_left = max(t_left, t)
        if t_left > t_right:
            return None
    if direction_opt:
        t = t_right if opt[0] * dx + opt[1] * dy > 0.0 else t_left
    else:
        t = min(max(dx * (opt[0] - px) + dy * (opt[1] - py), t_left), t_right)
    return (px + t * dx, py + t * dy)


def _py_lp2(lines, radius, opt, direction_opt):
    """(result, index of the failing line or len(lines))."""
    ox, oy = opt
    if direction_opt:
        result = (ox * radius, oy * radius)
    elif ox * ox + oy * oy > radius * radius:
        inv = 1.0 / math.sqrt(ox * ox + oy * oy)
        result = (ox * inv * radius, oy * inv * radius)
    else:
        result = (ox, oy)
    for i, (px, py, dx, dy) in enumerate(lines):
        if dx * (py - result[1]) - dy * (px - result[0]) > 0.0:
            new = _py_lp1(lines, i, radius, opt, direction_opt, result)
            if new is None:
                return result, i
            result = new
    return result, len(lines)


def _py_lp3(lines, begin_line, radius, result):
    distance = 0.0
    for i in range(begin_line, len(lines)):
        pix, piy, dix, diy = lines[i]
        if dix * (piy - result[1]) - diy * (pix - result[0]) <= distance:
            continue
        proj = []
        for pjx, pjy, djx, djy in lines[:i]:
            determinant = dix * djy - diy * djx
            if abs(determinant) <= RVO_EPSILON:
                if dix * djx + diy * djy > 0.0:
                    continue
                q = (0.5 * (pix + pjx), 0.5 * (piy + pjy))
            else:
                s = (djx * (piy - pjy) - djy * (pix - pjx)) / determinant
                q = (pix + s * dix, piy + s * diy)
            ex, ey = djx - dix, djy - diy
            inv = 1.0 / math.sqrt(ex * ex + ey * ey)
            proj.append((q[0], q[1], ex * inv, ey * inv))
        new, fail = _py_lp2(proj, radius, (-diy, dix), True)
        if fail == len(proj):
            result = new
        distance = dix * (piy - result[1]) - diy * (pix - result[0])
    return result


def _orca_fallback(pos, vel, pref, rad, vmax, nbrs, inv_th, dt, out, feasible):
    all_lines = _lines_numpy(pos, vel, rad, nbrs, inv_th, dt).tolist()
    counts = (nbrs >= 0).sum(axis=1).tolist()
    prefs = pref.tolist()
    speeds = vmax.tolist()
    for a, (lines, count) in enumerate(zip(all_lines, counts, strict=True)):
        lines = [tuple(row) for row in lines[:count]]
        result, fail = _py_lp2(lines, speeds[a], tuple(prefs[a]), False)
        feasible[a] = fail == count
        if fail < count:
            result = _py_lp3(lines, fail, speeds[a], result)
        speed_sq = result[0] * result[0] + result[1] * result[1]
        if speed_sq > speeds[a] * speeds[a]:
            scale = speeds[a] / math.sqrt(speed_sq)
            result = (result[0] * scale, result[1] * scale)
        out[a] = result
