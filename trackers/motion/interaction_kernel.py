"""`interaction_step` as one numba pass: the SimCAI hot spot at tracking frame rates.

`interactions.interaction_step` (numpy) is the definition; this module does the same decisions
with loops over the candidate pairs, without the dozens of small array operations per frame
that dominated a frame of a few agents. The tests check both give identical partners, merges,
preferred velocities and carries on random multi-frame scenes.

Shared with the reference: cos/sin of phi (`_cos_sin`, the same exact-zero rule) and, above
`BRUTE_FORCE_MAX` agents, the k-d tree candidate pairs (`candidate_pairs`); below it the
kernel finds the same candidates itself, in the same order.

Scaling (issue 6): the able pairs are put in partner-choice order (score, id_w, id_k) by three
stable merge sorts, last key first, instead of an insertion sort, which was O(n_able^2): in a
crowd most agents are able to interact (about 1,100 pairs at 3,000 agents). A stable sort by
the whole key gives the insertion sort's order exactly (equal keys keep their candidate order),
so the partners, and every prediction, are unchanged.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .interactions import (
    BRUTE_FORCE_MAX,
    AgentParams,
    InteractionCarry,
    Interactions,
    _cos_sin,
    candidate_pairs,
    checked_frame,
)
from .orca import _nearest_first_kernel, _orca_kernel


@njit(cache=True, nogil=True)
def _hyp(x, y):
    return np.hypot(x, y)


@njit(cache=True, nogil=True)
def _sign(x):
    return 1.0 if x > 0 else (-1.0 if x < 0 else 0.0)


@njit(cache=True, nogil=True)
def _step_kernel(ids, p, v, d_soc, tau, cos_phi, sin_phi, rho, dt, ci, ck, dist, before,  # noqa: PLR0913
                 in_merge, partner, frames, able_out, converging):
    """Intent, ability and greedy partner choice; fills partner (merged pairs preset), frames
    (per candidate) and able_out (per candidate, for inspection)."""
    n = ids.shape[0]
    m = ci.shape[0]
    # steering cone per agent
    ax = np.zeros(n)
    ay = np.zeros(n)
    has_axis = np.zeros(n, np.bool_)
    for i in range(n):
        norm = _hyp(v[i, 0], v[i, 1])
        if norm > 0:
            ax[i] = v[i, 0] / norm
            ay[i] = v[i, 1] / norm
        has_axis[i] = ax[i] != 0 or ay[i] != 0
    # intent and cone membership per candidate
    intent = np.zeros(m, np.bool_)
    cone_hit = np.zeros(m, np.bool_)
    nearest_in_cone = np.full(n, np.inf)
    for j in range(m):
        i, k = ci[j], ck[j]
        within = dist[j] <= d_soc[i]
        frames[j] = before[j] + dt if within else 0.0
        intent[j] = within and frames[j] >= tau[i]
        dx, dy = p[k, 0] - p[i, 0], p[k, 1] - p[i, 1]
        norm = _hyp(dx, dy)
        hit = norm > 0 and (ax[i] * dx + ay[i] * dy) >= cos_phi[i] * norm and has_axis[i]
        cone_hit[j] = hit
        if hit and dist[j] < nearest_in_cone[i]:
            nearest_in_cone[i] = dist[j]
    # ability
    n_able = 0
    for j in range(m):
        i, k = ci[j], ck[j]
        ok = (intent[j] and has_axis[i] and not (nearest_in_cone[i] < dist[j])
              and not in_merge[i] and not in_merge[k])
        if ok:
            c, s = cos_phi[i], sin_phi[i]
            e1x, e1y = ax[i] * c + ay[i] * s, -ax[i] * s + ay[i] * c
            e2x, e2y = ax[i] * c - ay[i] * s, ax[i] * s + ay[i] * c
            dx, dy = p[k, 0] - p[i, 0], p[k, 1] - p[i, 1]
            r = rho[k]
            omega1 = ((e1x * dx + e1y * dy >= 0 and abs(e1x * dy - e1y * dx) <= r)
                      or (e2x * dx + e2y * dy >= 0 and abs(e2x * dy - e2y * dx) <= r)
                      or _hyp(dx, dy) <= r)
            c1 = e1x * dy - e1y * dx
            c2 = e2x * dy - e2y * dx
            omega2 = (_sign(c1) == _sign(e1x * e2y - e1y * e2x)
                      and _sign(c2) == _sign(e2x * e1y - e2y * e1x)
                      and abs(c1) >= r and abs(c2) >= r)
            ok = omega1 or omega2
            if ok and converging:  # only a pair closing in: (p_k - p_i) . (v_k - v_i) < 0
                ok = dx * (v[k, 0] - v[i, 0]) + dy * (v[k, 1] - v[i, 1]) < 0
        able_out[j] = ok
        if ok:
            n_able += 1
    # partner choice: directed scores, sorted by (score, id_w, id_k); each undirected pair
    # keeps its first (best) place; greedy matching in that order
    w = np.empty(n_able, np.int64)
    kk = np.empty(n_able, np.int64)
    score = np.empty(n_able)
    q = 0
    for j in range(m):
        if able_out[j]:
            i, k = ci[j], ck[j]
            hx = p[i, 0] + v[i, 0] * dt - p[k, 0]
            hy = p[i, 1] + v[i, 1] * dt - p[k, 1]
            w[q], kk[q], score[q] = i, k, _hyp(hx, hy)
            q += 1
    # stable sorts from the last key to the first: the order of a stable sort by the whole
    # key, i.e. of the insertion sort this replaced (O(n_able^2): in a crowd most agents are
    # able to interact, thousands of pairs)
    order = np.argsort(ids[kk], kind="mergesort")
    order = order[np.argsort(ids[w][order], kind="mergesort")]
    order = order[np.argsort(score[order], kind="mergesort")]
    for a in range(n_able):  # an undirected pair's second place can never win: both taken
        x = order[a]
        i, k = w[x], kk[x]
        if partner[i] < 0 and partner[k] < 0:
            partner[i] = k
            partner[k] = i


@njit(cache=True, nogil=True)
def _all_pairs(ids, p, d_pub, max_candidates):
    """`interactions._candidate_pairs_all`: grouped by i, nearest first, ties by id."""
    n = ids.shape[0]
    cap = n if max_candidates < 0 or max_candidates + 1 >= n else max_candidates
    ci = np.empty(n * cap, np.int64)
    ck = np.empty(n * cap, np.int64)
    dist = np.empty(n * cap)
    m = 0
    row_k = np.empty(n, np.int64)
    row_d = np.empty(n)
    for i in range(n):
        c = 0
        for k in range(n):
            if k == i:
                continue
            d = _hyp(p[k, 0] - p[i, 0], p[k, 1] - p[i, 1])
            if d <= d_pub[i]:
                j = c  # insertion by (d, id)
                while j > 0 and (row_d[j - 1] > d or (row_d[j - 1] == d
                                                      and ids[row_k[j - 1]] > ids[k])):
                    row_d[j] = row_d[j - 1]
                    row_k[j] = row_k[j - 1]
                    j -= 1
                row_d[j] = d
                row_k[j] = k
                c += 1
        for j in range(min(c, cap)):
            ci[m], ck[m], dist[m] = i, row_k[j], row_d[j]
            m += 1
    return ci[:m], ck[:m], dist[:m]


@njit(cache=True, nogil=True)
def _frame_kernel(ids, p, v, d_pub, d_soc, tau, cos_phi, sin_phi, rho, dt, max_candidates,  # noqa: PLR0913
                  ci, ck, dist, brute, old_pairs, old_frames, old_merged, steer, converging):
    n = ids.shape[0]
    if brute:
        ci, ck, dist = _all_pairs(ids, p, d_pub, max_candidates)
    m = ci.shape[0]
    order_ids = np.argsort(ids)
    sorted_ids = ids[order_ids]

    def index_of(x):
        j = np.searchsorted(sorted_ids, x)
        if j < n and sorted_ids[j] == x:
            return order_ids[j]
        return -1

    # merged pairs that persist: both present, still overlapping, each in one pair only
    partner = np.full(n, -1, np.int64)
    in_merge = np.zeros(n, np.bool_)
    q = old_merged.shape[0]
    ma = np.empty(q, np.int64)
    mb = np.empty(q, np.int64)
    r = 0
    for j in range(q):
        a, b = index_of(old_merged[j, 0]), index_of(old_merged[j, 1])
        if a >= 0 and b >= 0 and _hyp(p[a, 0] - p[b, 0], p[a, 1] - p[b, 1]) < rho[a] + rho[b]:
            ma[r], mb[r] = a, b
            r += 1
    times = np.zeros(n, np.int64)
    for j in range(r):
        times[ma[j]] += 1
        times[mb[j]] += 1
    for j in range(r):
        if times[ma[j]] == 1 and times[mb[j]] == 1:
            in_merge[ma[j]] = in_merge[mb[j]] = True
            partner[ma[j]], partner[mb[j]] = mb[j], ma[j]

    # frames each candidate pair has been within d_soc, from the carry
    before = np.zeros(m)
    if old_pairs.shape[0] and m:
        rank = np.empty(n, np.int64)
        rank[order_ids] = np.arange(n)
        codes = np.empty(old_pairs.shape[0], np.int64)
        for j in range(old_pairs.shape[0]):
            a, b = index_of(old_pairs[j, 0]), index_of(old_pairs[j, 1])
            codes[j] = rank[a] * n + rank[b] if a >= 0 and b >= 0 else -1
        order = np.argsort(codes)
        sorted_codes = codes[order]
        for j in range(m):
            now = rank[ci[j]] * n + rank[ck[j]]
            t = min(np.searchsorted(sorted_codes, now), len(sorted_codes) - 1)
            if sorted_codes[t] == now:
                before[j] = old_frames[order[t]]

    frames = np.empty(m)
    able = np.empty(m, np.bool_)
    _step_kernel(ids, p, v, d_soc, tau, cos_phi, sin_phi, rho, dt, ci, ck, dist, before,
                 in_merge, partner, frames, able, converging)

    # new carry: pairs within d_soc now
    keep = 0
    for j in range(m):
        if dist[j] <= d_soc[ci[j]]:
            keep += 1
    pairs = np.empty((keep, 2), np.int64)
    kept = np.empty(keep)
    t = 0
    for j in range(m):
        if dist[j] <= d_soc[ci[j]]:
            pairs[t, 0], pairs[t, 1], kept[t] = ids[ci[j]], ids[ck[j]], frames[j]
            t += 1
    # merges, preferred velocities, meeting times
    merged = np.zeros(n, np.bool_)
    merged_ids = np.empty((n // 2 + 1, 2), np.int64)
    t = 0
    for a in range(n):
        b = partner[a]
        if b > a and _hyp(p[a, 0] - p[b, 0], p[a, 1] - p[b, 1]) < rho[a] + rho[b]:
            merged[a] = merged[b] = True
            merged_ids[t, 0], merged_ids[t, 1] = min(ids[a], ids[b]), max(ids[a], ids[b])
            t += 1
    pref = v.copy()
    meeting = np.full(n, np.inf)
    for a in range(n):
        b = partner[a]
        if b < 0:
            continue
        tx, ty = p[b, 0] - p[a, 0], p[b, 1] - p[a, 1]
        norm = _hyp(tx, ty)
        if merged[a]:
            pref[a, 0] = 0.5 * (v[a, 0] + v[b, 0])
            pref[a, 1] = 0.5 * (v[a, 1] + v[b, 1])
        else:
            speed = _hyp(v[a, 0], v[a, 1])
            ux = tx / norm if norm > 0 else 0.0
            uy = ty / norm if norm > 0 else 0.0
            pref[a, 0], pref[a, 1] = speed * ux, speed * uy
            if steer != 1.0:  # part of the way: (1 - steer) v + steer |v| unit(p_k - p_i)
                pref[a, 0] = (1.0 - steer) * v[a, 0] + steer * pref[a, 0]
                pref[a, 1] = (1.0 - steer) * v[a, 1] + steer * pref[a, 1]
        rel = _hyp(v[a, 0] - v[b, 0], v[a, 1] - v[b, 1])
        meeting[a] = 0.0 if norm == 0 else (norm / rel if rel > 0 else np.inf)
    return partner, merged, pref, meeting, pairs, kept, merged_ids[:t]


_NO_PAIRS = np.zeros(0, np.int64)


def interaction_step_fast(ids: np.ndarray, positions: np.ndarray, velocities: np.ndarray,
                          params: AgentParams, dt: float = 1.0,
                          carry: InteractionCarry | None = None,
                          max_candidates: int | None = None, steer: float = 1.0,
                          converging_only: bool = False) -> Interactions:
    """Same inputs, outputs and errors as `interactions.interaction_step`."""
    ids, p, v = checked_frame(ids, positions, velocities)
    n = len(ids)
    carry = InteractionCarry.empty() if carry is None else carry
    cap = -1 if max_candidates is None else int(max_candidates)
    brute = n <= BRUTE_FORCE_MAX and cap != 0
    if brute or n < 2 or cap == 0:
        ci = ck = _NO_PAIRS
        dist = np.zeros(0)
    else:
        ci, ck, dist = candidate_pairs(ids, p, params.d_pub, max_candidates)
    cos_phi, sin_phi = _cos_sin(np.asarray(params.phi, np.float64))
    partner, merged, pref, meeting, pairs, frames, merged_ids = _frame_kernel(
        ids, p, v, params.d_pub, params.d_soc, params.tau, cos_phi, sin_phi, params.rho,
        float(dt), cap, ci, ck, dist, brute and n >= 2, carry.intent_pairs.reshape(-1, 2),
        carry.intent_frames, carry.merged_pairs.reshape(-1, 2), float(steer),
        bool(converging_only))
    return Interactions(partner, merged, pref, meeting,
                        InteractionCarry(pairs, frames, merged_ids))


@njit(cache=True, nogil=True)
def _median(values):
    s = np.sort(values)
    m = s.shape[0] // 2
    return s[m] if s.shape[0] % 2 else (s[m - 1] + s[m]) / 2


@njit(cache=True, nogil=True)
def simcai_frame(ids, p, v, widths, heights, types, t_radius, t_speed, t_d_pub, t_d_soc,  # noqa: PLR0913
                 t_tau, t_cos, t_sin, t_rho, max_speed_floor, neighbor_dist, neighbor_dist_px,
                 max_neighbors, time_horizon, eps, dt, max_candidates, old_pairs, old_frames,
                 old_merged, steer, converging):
    """One whole `simcai` prediction (paper default: interacting agents take v_pref), for
    scenes small enough for all-pairs neighbours (<= BRUTE_FORCE_MAX agents): the same steps
    and arithmetic as `SimCAI.predict` with `interaction_step` and `orca_velocities`."""
    n = ids.shape[0]
    d_pub = np.empty(n)
    d_soc = np.empty(n)
    tau = np.empty(n)
    cos_phi = np.empty(n)
    sin_phi = np.empty(n)
    rho = np.empty(n)
    for i in range(n):
        t = types[i]
        d_pub[i] = t_d_pub[t] * heights[i]
        d_soc[i] = t_d_soc[t] * heights[i]
        tau[i] = t_tau[t]
        cos_phi[i] = t_cos[t]
        sin_phi[i] = t_sin[t]
        rho[i] = t_rho[t] * heights[i]
    empty_i = np.zeros(0, np.int64)
    partner, merged, pref, _meeting, pairs, frames, merged_ids = _frame_kernel(
        ids, p, v, d_pub, d_soc, tau, cos_phi, sin_phi, rho, dt, max_candidates, empty_i,
        empty_i, np.zeros(0), n >= 2 and max_candidates != 0, old_pairs, old_frames, old_merged,
        steer, converging)

    # the ORCA scene: unmerged tracks, then one agent per merged pair (a < b)
    n_single = 0
    n_merged = 0
    for i in range(n):
        if not merged[i]:
            n_single += 1
        elif i < partner[i]:
            n_merged += 1
    ns = n_single + n_merged
    pos = np.empty((ns, 2))
    vel = np.empty((ns, 2))
    prf = np.empty((ns, 2))
    rad = np.empty(ns)
    vmax = np.empty(ns)
    row = 0
    for i in range(n):  # single agents first, in track order
        if merged[i]:
            continue
        t = types[i]
        speed = np.sqrt(v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1])
        pos[row, 0], pos[row, 1] = p[i, 0], p[i, 1]
        vel[row, 0], vel[row, 1] = v[i, 0], v[i, 1]
        prf[row, 0], prf[row, 1] = pref[i, 0], pref[i, 1]
        rad[row] = t_radius[t] * widths[i] / 2
        vmax[row] = max(t_speed[t] * speed, max_speed_floor * heights[i])
        row += 1
    for a in range(n):
        b = partner[a]
        if not merged[a] or not a < b:
            continue
        sa = np.sqrt(v[a, 0] * v[a, 0] + v[a, 1] * v[a, 1])
        sb = np.sqrt(v[b, 0] * v[b, 0] + v[b, 1] * v[b, 1])
        for c in range(2):
            pos[row, c] = 0.5 * (p[a, c] + p[b, c])
            vel[row, c] = 0.5 * (v[a, c] + v[b, c])
            prf[row, c] = pref[a, c]
        rad[row] = eps * (heights[a] + heights[b])
        vmax[row] = max(max(t_speed[types[a]] * sa, max_speed_floor * heights[a]),
                        max(t_speed[types[b]] * sb, max_speed_floor * heights[b]))
        row += 1

    reach = neighbor_dist_px if neighbor_dist_px >= 0 else neighbor_dist * _median(heights)
    k = min(max_neighbors, ns - 1)
    if k <= 0 or not reach > 0:
        nbrs = np.full((ns, 0), -1, np.int64)
    else:
        every = np.empty((ns, ns), np.int64)
        for i in range(ns):
            for j in range(ns):
                every[i, j] = j
        index = np.empty((ns, ns), np.int64)
        d2 = np.empty((ns, ns))
        _nearest_first_kernel(pos, np.arange(ns), every, reach * reach, index, d2)
        nbrs = np.empty((ns, k), np.int64)
        for i in range(ns):
            for j in range(k):
                nbrs[i, j] = index[i, j] if index[i, j] < ns else -1
    orca = np.zeros((ns, 2))
    feasible = np.ones(ns, np.bool_)
    if ns > 0:
        _orca_kernel(pos, vel, prf, rad, vmax, nbrs, 1.0 / time_horizon, dt, orca, feasible)

    out = np.empty((n, 2))
    row = 0
    for i in range(n):
        if partner[i] >= 0:
            out[i, 0], out[i, 1] = pref[i, 0], pref[i, 1]
        if not merged[i]:
            if partner[i] < 0:
                out[i, 0], out[i, 1] = orca[row, 0], orca[row, 1]
            row += 1
    return out, pairs, frames, merged_ids
