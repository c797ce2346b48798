"""Sparse association: gated candidate pairs instead of the dense cost matrix, and their
assignment, so that a frame costs about O(n) in the number of agents, not O(n^2) or O(n^3).

Gating. A (track, detection) pair is a candidate exactly when the dense rule
(`tracker.gated_cost_numpy`, `kernels.gated_iou_cost`) leaves it feasible: the detection's
centre lies within `gate` x the track's box height of the track's predicted centre
(|offset|^2 <= radius^2, the same numbers, the same test). Candidates are found with a uniform
grid over the detection centres in numba (`kernels.gated_iou_pairs`: one compiled pass, no
per-track Python lists; numba cannot call a k-d tree), or with scipy's cKDTree in the numpy
reference path (`gated_pairs_numpy`). Both query a hair beyond the radius and apply the exact
test after, so the candidate set is the dense path's feasible set, and 1 - IoU of each
candidate is computed with the dense path's arithmetic: the same bits.

Assignment. The dense path solves the tracks x detections matrix, infeasible entries set to
INFEASIBLE (1e6), with `linear_sum_assignment`. That matrix has min(n, m) assigned cells, each
infeasible one adding the same 1e6 wherever it is; so, as long as the feasible parts of two
assignments differ by less than 1e6 (costs lie in [0, 2] without fused scores: up to 500,000
matches), the optimum first maximises the number of feasible matches and then minimises their
total cost: it is a minimum-cost maximum-cardinality matching of the graph of candidate pairs.
Matches whose cost is above `max_cost` (and all infeasible ones) are then rejected, by the
caller. (So a pair above max_cost still counts: a track may give up a good match for two poor
ones, both then rejected, because the dense matrix prefers more feasible cells; the sparse
solvers reproduce that too.)

* `block_assignment` (the numpy reference): the candidate graph splits into connected
  components (scipy.sparse.csgraph.connected_components); components share no feasible edge,
  so a matching is a union of per-component matchings whose cardinalities and costs add up, and
  the lexicographic optimum is the union of the per-component optima. Each component is solved
  by `linear_sum_assignment` on its own small dense block (INFEASIBLE fill), which by the same
  argument as above gives that component's optimum.
* `sparse_assignment` (numba): in a crowd every gate holds a dozen detections and the
  components merge into one, the whole frame (`block_assignment` is then as slow as the dense
  path), so this solver never builds a block. It runs shortest augmenting paths (Dijkstra
  with potentials, the algorithm of scipy's `linear_sum_assignment`, Crouse 2016) on the
  sparse graph, one node of the smaller side at a time, each with a private dummy partner
  that stands for "unmatched" at a symbolic cost B. Costs and potentials are pairs (number of
  B, real part) compared lexicographically, which is the dense objective with B -> infinity,
  exactly, without a 1e6 that would swamp the small costs in float. A search only touches
  the candidates reachable by alternating paths from its node, and stops at the nearest (in
  reduced cost) free node of the other side; in traffic that is a few neighbours away, so a
  frame is near-linear (measured to 10,000 agents, also with 30 % of the agents vanishing and
  as many appearing in one frame); only a node that cannot be matched at all searches its
  whole alternating neighbourhood.

Where it can differ from the dense solution: only between optimal solutions of equal cost. A
tie between matches that are all rejected anyway (e.g. several detections with zero overlap,
cost exactly 1) changes nothing; a tie between accepted matches (two detections with exactly
equal IoU with a track, duplicated boxes) may be broken the other way; and the dense solver,
computing with 1e6 in its sums, cannot separate solutions whose costs differ by less than about
1e-10, which the lexicographic solver does.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy import sparse
from scipy.optimize import linear_sum_assignment
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from . import kernels

INFEASIBLE = 1e6
_EMPTY = np.zeros(0, np.int64)


@dataclass(frozen=True)
class SparseCost:
    """The feasible entries of a tracks x detections cost matrix, sorted by (row, col)."""

    rows: np.ndarray  # (k,) int64
    cols: np.ndarray  # (k,) int64
    values: np.ndarray  # (k,) float64
    shape: tuple[int, int]

    def __len__(self) -> int:
        return len(self.rows)

    def take(self, rows: np.ndarray | None = None, cols: np.ndarray | None = None
             ) -> SparseCost:
        """The sub-matrix [rows][:, cols] (ascending unique index arrays; None: all), as numpy
        indexing of the dense matrix would give it."""
        n, m = self.shape
        pick_rows = _EMPTY if rows is None else np.ascontiguousarray(rows, np.int64)
        pick_cols = _EMPTY if cols is None else np.ascontiguousarray(cols, np.int64)
        for chosen in (pick_rows, pick_cols):
            if len(chosen) > 1 and not (chosen[1:] > chosen[:-1]).all():
                raise ValueError("take: indices must be ascending and unique")
        r, c, v = _take_kernel(self.rows, self.cols, self.values, n, m, pick_rows, pick_cols,
                               rows is not None, cols is not None)
        return SparseCost(r, c, v, (n if rows is None else len(rows),
                                    m if cols is None else len(cols)))

    def dense(self) -> np.ndarray:
        """The dense matrix, INFEASIBLE off the candidate pairs (for tests and small frames)."""
        out = np.full(self.shape, INFEASIBLE)
        out[self.rows, self.cols] = self.values
        return out

    def with_values(self, values: np.ndarray) -> SparseCost:
        return SparseCost(self.rows, self.cols, values, self.shape)


def from_dense(cost: np.ndarray) -> SparseCost:
    """The feasible entries (all but INFEASIBLE ones, NaN included) of a dense cost matrix."""
    rows, cols = np.nonzero(~(cost >= INFEASIBLE))
    return SparseCost(rows.astype(np.int64), cols.astype(np.int64), cost[rows, cols],
                      (cost.shape[0], cost.shape[1]))


@njit(cache=True, nogil=True)
def _take_kernel(rows, cols, values, n, m, pick_rows, pick_cols, use_rows, use_cols):
    """`SparseCost.take`: the pairs in the chosen rows and columns, renumbered."""
    row_at = np.arange(n)
    col_at = np.arange(m)
    if use_rows:
        row_at[:] = -1
        row_at[pick_rows] = np.arange(pick_rows.shape[0])
    if use_cols:
        col_at[:] = -1
        col_at[pick_cols] = np.arange(pick_cols.shape[0])
    k = 0
    for q in range(rows.shape[0]):
        if row_at[rows[q]] >= 0 and col_at[cols[q]] >= 0:
            k += 1
    out_r = np.empty(k, np.int64)
    out_c = np.empty(k, np.int64)
    out_v = np.empty(k)
    k = 0
    for q in range(rows.shape[0]):
        if row_at[rows[q]] >= 0 and col_at[cols[q]] >= 0:
            out_r[k], out_c[k], out_v[k] = row_at[rows[q]], col_at[cols[q]], values[q]
            k += 1
    return out_r, out_c, out_v


# -- gating -------------------------------------------------------------------------------------


def pair_iou(a_xywh: np.ndarray, b_xywh: np.ndarray) -> np.ndarray:
    """IoU of a[q] with b[q] per row: `tracker.iou_matrix`'s arithmetic, one pair a row."""
    ax1, ay1 = a_xywh[:, 0], a_xywh[:, 1]
    ax2, ay2 = ax1 + a_xywh[:, 2], ay1 + a_xywh[:, 3]
    bx1, by1 = b_xywh[:, 0], b_xywh[:, 1]
    bx2, by2 = bx1 + b_xywh[:, 2], by1 + b_xywh[:, 3]
    iw = np.clip(np.minimum(ax2, bx2) - np.maximum(ax1, bx1), 0, None)
    ih = np.clip(np.minimum(ay2, by2) - np.maximum(ay1, by1), 0, None)
    inter = iw * ih
    union = a_xywh[:, 2] * a_xywh[:, 3] + b_xywh[:, 2] * b_xywh[:, 3] - inter
    return inter / np.maximum(union, 1e-12)


def _ball_pairs(centres: np.ndarray, reach: np.ndarray, points: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    """(i, j) with points[j] within about reach[i] of centres[i] (cKDTree)."""
    if not len(centres) or not len(points):
        return _EMPTY, _EMPTY
    found = cKDTree(points).query_ball_point(centres, reach, return_sorted=False)
    counts = np.fromiter(map(len, found), np.int64, len(found))
    i = np.repeat(np.arange(len(found), dtype=np.int64), counts)
    j = np.fromiter(itertools.chain.from_iterable(found), np.int64, int(counts.sum()))
    return i, j


def gated_pairs_numpy(predicted: np.ndarray, centres: np.ndarray, heights: np.ndarray,
                      boxes: np.ndarray, gate: float) -> SparseCost:
    """The feasible entries of `tracker.gated_cost_numpy`, found with a k-d tree."""
    n, m = len(predicted), len(boxes)
    det_centres = boxes[:, :2] + boxes[:, 2:] / 2
    radius = gate * heights
    r2 = radius**2
    good_det = np.isfinite(det_centres).all(axis=1)
    good_track = np.isfinite(centres).all(axis=1) & np.isfinite(r2)
    tracks, dets = np.flatnonzero(good_track), np.flatnonzero(good_det)
    # a hair wider than the exact test below, which decides
    reach = np.abs(radius[tracks]) * (1 + 1e-9) + 1e-9 * np.abs(centres[tracks]).sum(axis=1)
    i, j = _ball_pairs(centres[tracks], reach, det_centres[dets])
    odd_t, odd_d = np.flatnonzero(~good_track), np.flatnonzero(~good_det)
    i = np.concatenate([tracks[i], np.repeat(odd_t, m), np.repeat(tracks, len(odd_d))])
    j = np.concatenate([dets[j], np.tile(np.arange(m), len(odd_t)), np.tile(odd_d, len(tracks))])
    offset = centres[i] - det_centres[j]
    keep = ~((offset**2).sum(axis=1) > r2[i])
    i, j = i[keep], j[keep]
    order = np.lexsort((j, i))
    i, j = i[order].astype(np.int64), j[order].astype(np.int64)
    return SparseCost(i, j, 1.0 - pair_iou(predicted[i], boxes[j]), (n, m))


def gated_pairs(predicted: np.ndarray, centres: np.ndarray, heights: np.ndarray,
                boxes: np.ndarray, gate: float) -> SparseCost:
    """`gated_pairs_numpy` by the numba grid kernel (`kernels.gated_iou_pairs`)."""
    n, m = len(predicted), len(boxes)
    rows, cols, cost = kernels.gated_iou_pairs(
        np.ascontiguousarray(predicted, np.float64), np.ascontiguousarray(boxes, np.float64),
        np.ascontiguousarray(centres[:, 0], np.float64),
        np.ascontiguousarray(centres[:, 1], np.float64),
        np.ascontiguousarray(heights, np.float64), float(gate))
    return SparseCost(rows, cols, cost, (n, m))


def pair_cosine(track_features: np.ndarray, det_features: np.ndarray, rows: np.ndarray,
                cols: np.ndarray, use_numba: bool) -> np.ndarray:
    """1 - track_features[rows] . det_features[cols] per pair (features normalised); each
    value depends on its pair only, so dense and sparse paths get the same bits."""
    if use_numba:
        dots = np.empty(len(rows))
        kernels.pair_dots(np.ascontiguousarray(track_features, np.float64),
                          np.ascontiguousarray(det_features, np.float64),
                          np.ascontiguousarray(rows, np.int64),
                          np.ascontiguousarray(cols, np.int64), dots)
    else:
        dots = np.einsum("ij,ij->i", track_features[rows], det_features[cols])
    return 1.0 - dots


# -- assignment ---------------------------------------------------------------------------------


def block_assignment(cost: SparseCost) -> np.ndarray:
    """Indices of the matched pairs (ascending): per connected component of the candidate
    graph, `linear_sum_assignment` on its dense block with INFEASIBLE fill."""
    n, m = cost.shape
    k = len(cost)
    if k == 0:
        return _EMPTY
    if not np.isfinite(cost.values).all():
        raise ValueError("cost matrix contains invalid numeric entries")
    graph = sparse.coo_matrix((np.ones(k), (cost.rows, n + cost.cols)), shape=(n + m, n + m))
    _, label = connected_components(graph, directed=False)
    comp = label[cost.rows]
    order = np.argsort(comp, kind="stable")
    chosen = []
    for edges in np.split(order, np.flatnonzero(np.diff(comp[order])) + 1):
        if len(edges) == 1:  # a lone candidate pair is matched
            chosen.append(edges)
            continue
        rows, ri = np.unique(cost.rows[edges], return_inverse=True)
        cols, ci = np.unique(cost.cols[edges], return_inverse=True)
        block = np.full((len(rows), len(cols)), INFEASIBLE)
        edge_at = np.full(block.shape, -1, np.int64)
        block[ri, ci] = cost.values[edges]
        edge_at[ri, ci] = edges
        a, b = linear_sum_assignment(block)
        picked = edge_at[a, b]
        chosen.append(picked[picked >= 0])
    return np.sort(np.concatenate(chosen))


def sparse_assignment(cost: SparseCost) -> np.ndarray:
    """Indices of the matched pairs (ascending): the minimum-cost maximum-cardinality matching
    by shortest augmenting paths on the sparse graph (`_matching_kernel`)."""
    if len(cost) == 0:
        return _EMPTY
    edges = _solve_kernel(cost.rows, cost.cols, cost.values, cost.shape[0], cost.shape[1])
    if len(edges) and edges[0] < 0:
        raise ValueError("cost matrix contains invalid numeric entries")
    return edges


def solve(cost: SparseCost, use_numba: bool) -> np.ndarray:
    """Indices of the matched pairs: the numba solver, or the numpy reference."""
    return sparse_assignment(cost) if use_numba else block_assignment(cost)


# -- the numba solver ---------------------------------------------------------------------------
# Keys are (k, d, busy, j): k the number of B (the "unmatched" cost), d the real part, busy
# whether column j is matched (free columns first among equal costs: shorter paths), j its index.


@njit(cache=True, nogil=True)
def _key_less(k1, d1, f1, j1, k2, d2, f2, j2):
    if k1 != k2:
        return k1 < k2
    if d1 != d2:
        return d1 < d2
    if f1 != f2:
        return f1 < f2
    return j1 < j2


@njit(cache=True, nogil=True)
def _heap_push(hk, hd, hf, hj, size, k, d, f, j):
    """Push (k, d, f, j) onto the binary heap of `size` items; returns the new size."""
    pos = size
    while pos > 0:
        parent = (pos - 1) // 2
        if not _key_less(k, d, f, j, hk[parent], hd[parent], hf[parent], hj[parent]):
            break
        hk[pos], hd[pos], hf[pos], hj[pos] = hk[parent], hd[parent], hf[parent], hj[parent]
        pos = parent
    hk[pos], hd[pos], hf[pos], hj[pos] = k, d, f, j
    return size + 1


@njit(cache=True, nogil=True)
def _heap_pop(hk, hd, hf, hj, size):
    """Remove the smallest item (it is at index 0 before the call); returns the new size."""
    size -= 1
    k, d, f, j = hk[size], hd[size], hf[size], hj[size]
    pos = 0
    while True:
        child = 2 * pos + 1
        if child >= size:
            break
        if child + 1 < size and _key_less(hk[child + 1], hd[child + 1], hf[child + 1],
                                          hj[child + 1], hk[child], hd[child], hf[child],
                                          hj[child]):
            child += 1
        if not _key_less(hk[child], hd[child], hf[child], hj[child], k, d, f, j):
            break
        hk[pos], hd[pos], hf[pos], hj[pos] = hk[child], hd[child], hf[child], hj[child]
        pos = child
    hk[pos], hd[pos], hf[pos], hj[pos] = k, d, f, j
    return size


@njit(cache=True, nogil=True)
def _matching_kernel(n, m, indptr, indices, values, matched):  # noqa: PLR0915
    """Minimum-cost maximum-cardinality matching of rows 0..n-1 (n <= m) to columns 0..m-1
    over the CSR edges; matched[i] <- the edge index of row i's match, or -1.

    Shortest augmenting paths as scipy's linear_sum_assignment (Crouse 2016), on the sparse
    graph plus one dummy column m + i per row i (cost (1, 0): "unmatched"), with costs and
    potentials as (count of dummies, real part) pairs in lexicographic order.
    """
    nc = m + n
    uk = np.zeros(n, np.int64)
    ud = np.zeros(n)
    vk = np.zeros(nc, np.int64)
    vd = np.zeros(nc)
    row4col = np.full(nc, -1, np.int64)
    col4row = np.full(n, -1, np.int64)
    sk = np.zeros(nc, np.int64)  # shortest path cost to each column, this search
    sd = np.zeros(nc)
    path = np.full(nc, -1, np.int64)  # the row before the column on that path; -1: unseen
    done = np.zeros(nc, np.bool_)  # settled columns (the set SC)
    touched = np.empty(nc, np.int64)
    rows_seen = np.empty(n, np.int64)  # the set SR
    cap = indices.shape[0] + n + 1
    hk = np.empty(cap, np.int64)
    hd = np.empty(cap)
    hf = np.empty(cap, np.int64)
    hj = np.empty(cap, np.int64)
    for cur in range(n):
        n_touched = 0
        n_seen = 0
        size = 0
        mk, md = 0, 0.0
        i = cur
        sink = -1
        while sink < 0:
            rows_seen[n_seen] = i
            n_seen += 1
            for e in range(indptr[i], indptr[i + 1] + 1):
                if e < indptr[i + 1]:
                    j, ck, cd = indices[e], 0, values[e]
                else:
                    j, ck, cd = m + i, 1, 0.0
                if done[j]:
                    continue
                rk = mk + ck - uk[i] - vk[j]
                rd = md + cd - ud[i] - vd[j]
                if path[j] < 0 or rk < sk[j] or (rk == sk[j] and rd < sd[j]):
                    if path[j] < 0:
                        touched[n_touched] = j
                        n_touched += 1
                    path[j] = i
                    sk[j], sd[j] = rk, rd
                    size = _heap_push(hk, hd, hf, hj, size, rk, rd, row4col[j] >= 0, j)
            while True:  # the nearest unsettled column (stale heap entries skipped)
                j = hj[0]
                stale = done[j] or hk[0] != sk[j] or hd[0] != sd[j]
                size = _heap_pop(hk, hd, hf, hj, size)
                if not stale:
                    break
            done[j] = True
            mk, md = sk[j], sd[j]
            if row4col[j] < 0:
                sink = j
            else:
                i = row4col[j]
        # potentials (as scipy: u[cur] += min; rows of the tree and settled columns adjust)
        uk[cur] += mk
        ud[cur] += md
        for a in range(1, n_seen):
            r = rows_seen[a]
            c = col4row[r]
            uk[r] += mk - sk[c]
            ud[r] += md - sd[c]
        for a in range(n_touched):
            c = touched[a]
            if done[c]:
                vk[c] -= mk - sk[c]
                vd[c] -= md - sd[c]
        # augment along the path
        j = sink
        while True:
            i = path[j]
            row4col[j] = i
            j, col4row[i] = col4row[i], j
            if i == cur:
                break
        for a in range(n_touched):
            c = touched[a]
            path[c] = -1
            done[c] = False
    for i in range(n):
        matched[i] = -1
        for e in range(indptr[i], indptr[i + 1]):
            if indices[e] == col4row[i]:
                matched[i] = e


@njit(cache=True, nogil=True)
def _solve_kernel(rows, cols, values, n, m):
    """`sparse_assignment` on pairs sorted by (row, col): CSR of the smaller side (augmenting
    from it: every node of the other side is matched at most once), the matching, the matched
    pair indices ascending; [-1] if a value is not finite."""
    k = rows.shape[0]
    for q in range(k):
        if not np.isfinite(values[q]):
            return np.full(1, -1, np.int64)
    flip = n > m
    side = cols if flip else rows
    other = rows if flip else cols
    n_side, n_other = (m, n) if flip else (n, m)
    indptr = np.zeros(n_side + 1, np.int64)
    for q in range(k):
        indptr[side[q] + 1] += 1
    for a in range(n_side):
        indptr[a + 1] += indptr[a]
    order = np.empty(k, np.int64)  # stable counting sort by side (already sorted unflipped)
    fill = indptr[:-1].copy()
    for q in range(k):
        order[fill[side[q]]] = q
        fill[side[q]] += 1
    indices = np.empty(k, np.int64)
    cost = np.empty(k)
    for q in range(k):
        indices[q] = other[order[q]]
        cost[q] = values[order[q]]
    matched = np.empty(n_side, np.int64)
    _matching_kernel(n_side, n_other, indptr, indices, cost, matched)
    count = 0
    for a in range(n_side):
        if matched[a] >= 0:
            count += 1
    out = np.empty(count, np.int64)
    count = 0
    for a in range(n_side):
        if matched[a] >= 0:
            out[count] = order[matched[a]]
            count += 1
    return np.sort(out)
