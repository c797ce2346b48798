"""SimCAI's interaction model (shared/docs/simcai.md, "Interaction model"), as pure functions.

Everything here is a function of arrays, vectorised over candidate pairs; the pairs come from
k-d tree range queries (`scipy.spatial.cKDTree`, each agent within its own public distance), so
a frame costs O(n log n + pairs), never O(n^2). What the model remembers
between frames (intent counters and merged pairs) is an `InteractionCarry` that goes in and
comes back updated; nothing is stored in a model object.

Units (pixel space, spec "Coordinates"): every distance threshold is a multiple of a box height,
so one parameter set serves near and far agents and front and top views:

* ``d_pub``, ``d_soc``: box heights of agent i (the agent whose candidate/intent it is);
* ``rho`` (personal-space radius): box heights of the agent the disc belongs to (k's disc is
  ``rho_k * h_k``);
* ``tau``: frames (a counter grows by ``dt`` frames per step);
* ``phi`` (steering half-angle): degrees in the table and in ``type_params``, radians inside
  (`AgentParams.phi`), in [0, 90];
* ``radius_factor`` and ``max_speed_factor`` are the ORCA agent's radius (radius_factor * box
  width / 2, px) and speed limit (max(max_speed_factor * |v_pref|, max_speed_floor * h)) as in
  the `rvo` model, whose defaults they take.

For a pair of types (i, k), i's cone and intent use i's own parameters (its d_pub, d_soc, tau,
phi) and the disc is k's own (rho_k): intent and ability are directional, i -> k.

Decisions taken where the spec leaves room (each is tested in tests/test_simcai.py):

* Candidates: k is a candidate of i when |p_k - p_i| <= d_pub_i (closed), keeping i's
  ``max_candidates`` nearest (ties by track id) when a cap is given. Coincident agents (d = 0)
  are candidates of each other.
* Intent: the counter of the ordered pair (id_i, id_k) holds the consecutive frames with
  |d| <= d_soc_i, the current one included; it resets (the pair leaves the carry) as soon as
  the pair is farther than d_soc_i or is no candidate any more. i intends once it is >= tau_i.
* Cone: axis = unit(v_pref_i); no axis when v_pref_i = (0, 0) exactly, and then i cannot
  interact (it can still be chosen as the partner of an agent that can). e1, e2 are the axis
  rotated by -phi and +phi; cos/sin of magnitude below 1e-12 are taken as exact zeros, so the
  0 and 90 degree edges are exact (at 90 degrees e1 = -e2 and cross(e1, e2) = 0).
* Omega1, Omega2 exactly as the spec writes them, with np.sign for "same sign". Because rho > 0,
  Omega2 is empty at phi = 0 (a cone without interior) and at phi = 90 (cross(e1, e2) = 0):
  there only Omega1 can hold. That is why phi is limited to [0, 90].
* Blocking: j (not i, not k, one of i's candidates) blocks i -> k when p_j lies in i's closed
  cone (angle to the axis <= phi, direction vectors: axis . d_j >= cos(phi) |d_j|), d_j != 0
  (an agent on the apex points nowhere), and |d_j| < |d_k| strictly (equally far: no block).
* Partner choice and pairs: every able i -> k is a directed edge with score
  |(p_i + v_i dt) - p_k| and order key (score, id_i, id_k). An unordered pair {i, k} takes the
  smaller key of its (one or two) directed edges; interaction is mutual, so one able direction
  suffices. Pairs are then formed greedily in key order, each agent in at most one pair: the
  smallest key first, its two agents leave the pool, and so on (computed in vectorised rounds of
  "edges that are the best of both their agents", which is the same greedy matching). For a
  target k whose candidates are all free this is exactly argmin over w of the score, ties by
  the smaller track id; an agent that is both a chooser and a target, or the best for two
  targets, joins the pair with the smaller key. No Python-level order of the tracks enters, so
  the result is equivariant under any reordering of the tracks.
* Merge: a formed pair whose personal spaces overlap, |p_i - p_k| < rho_i + rho_k, is merged: it
  moves as one agent of radius 2 eps (eps in box heights, times the pair's mean box height) at
  the pair's midpoint with the mean of the two velocities. The merge is kept in the carry until
  the pair separates (|p_i - p_k| >= rho_i + rho_k) or a track ends; while merged, its two
  agents take part in no other pair (they are still third agents for blocking).
* Interaction: an unmerged pair turns toward each other, v_pref,i = |v_i| unit(p_k - p_i), and
  likewise for k, with unit(0) = 0 (coincident agents: zero preferred velocity, no NaN).
  The expected meeting time |p_i - p_k| / |v_i - v_k| is reported (0 when coincident, inf when
  the relative velocity is zero), not used.
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from ..agents import AGENT_TYPES, AgentType
from .rvo import RVO

PARAM_KEYS = ("radius_factor", "max_speed_factor", "d_pub", "d_soc", "tau", "phi", "rho")

# The ORCA factors per type start from the `rvo` model's defaults (radius = radius_factor * box
# width / 2; max speed = max(max_speed_factor * |v_pref|, max_speed_floor * box height)), so that
# `simcai` without interactions predicts exactly what `rvo` does.
RVO_DEFAULTS: dict[str, Any] = {name: param.default
                                for name, param in inspect.signature(RVO).parameters.items()}
_ORCA = dict(radius_factor=float(RVO_DEFAULTS["radius_factor"]),
             max_speed_factor=float(RVO_DEFAULTS["max_speed_factor"]))

# Interaction defaults are heuristic (the paper sets them "heuristically" and gives no values).
# Distances in box heights, tau in frames, phi in degrees. A pedestrian box is about 1.7 m high:
# d_soc 1.5 h is about 2.5 m (Hall's social distance 1.2-3.6 m), rho 0.3 h about 0.5 m (personal
# distance). Larger, less manoeuvrable vehicles take longer to commit (tau) and steer less (phi).
DEFAULT_TYPE_PARAMS: dict[str, dict[str, float]] = {
    "unknown": dict(_ORCA, d_pub=3.0, d_soc=1.5, tau=8, phi=20.0, rho=0.4),
    "pedestrian": dict(_ORCA, d_pub=3.0, d_soc=1.5, tau=5, phi=30.0, rho=0.3),
    "bicycle": dict(_ORCA, d_pub=3.0, d_soc=1.5, tau=5, phi=25.0, rho=0.3),
    "two_wheeler": dict(_ORCA, d_pub=3.0, d_soc=1.5, tau=5, phi=20.0, rho=0.3),
    "three_wheeler": dict(_ORCA, d_pub=3.0, d_soc=1.5, tau=8, phi=15.0, rho=0.4),
    "car": dict(_ORCA, d_pub=4.0, d_soc=2.0, tau=10, phi=10.0, rho=0.5),
    "bus_truck": dict(_ORCA, d_pub=3.0, d_soc=1.5, tau=15, phi=8.0, rho=0.5),
}

_ZERO_TRIG = 1e-12


@dataclass(frozen=True)
class TypeTable:
    """Per-type parameters as arrays indexed by the AgentType value; phi in radians."""

    radius_factor: np.ndarray
    max_speed_factor: np.ndarray
    d_pub: np.ndarray
    d_soc: np.ndarray
    tau: np.ndarray
    phi: np.ndarray
    rho: np.ndarray

    def per_agent(self, types: np.ndarray, heights: np.ndarray) -> AgentParams:
        """Each agent's interaction parameters in pixels (distances times its box height)."""
        types = np.asarray(types, np.int64)
        bad = (types < 0) | (types >= len(self.tau))
        if bad.any():
            raise ValueError(f"unknown agent type code {int(types[bad][0])}; "
                             f"known: 0..{len(self.tau) - 1} ({', '.join(AGENT_TYPES)})")
        h = np.asarray(heights, np.float64)
        return AgentParams(d_pub=self.d_pub[types] * h, d_soc=self.d_soc[types] * h,
                           tau=self.tau[types], phi=self.phi[types], rho=self.rho[types] * h)


@dataclass(frozen=True)
class AgentParams:
    """Interaction parameters per agent: d_pub, d_soc, rho in px, tau in frames, phi in rad."""

    d_pub: np.ndarray
    d_soc: np.ndarray
    tau: np.ndarray
    phi: np.ndarray
    rho: np.ndarray


def resolve_type_params(overrides: Mapping[str, Mapping[str, float]] | None = None,
                        every_type: Mapping[str, float] | None = None) -> TypeTable:
    """The default table, with `every_type` ({key: value}, e.g. a scalar radius_factor) set for
    all types and then `overrides` ({type name: {key: value}}) applied; validated.

    Unknown type names and keys are a ValueError naming them; so are values outside their
    range (d_pub > d_soc > 0, tau > 0, 0 <= phi <= 90 degrees, rho > 0, radius_factor and
    max_speed_factor >= 0).
    """
    table = {name: dict(values) for name, values in DEFAULT_TYPE_PARAMS.items()}
    for key, value in (every_type or {}).items():
        if key not in PARAM_KEYS:
            raise ValueError(f"unknown parameter {key!r}; known: {', '.join(PARAM_KEYS)}")
        for values in table.values():
            values[key] = float(value)
    for name, values in (overrides or {}).items():
        if name not in table:
            raise ValueError(f"unknown agent type {name!r} in type_params; "
                             f"known: {', '.join(AGENT_TYPES)}")
        for key, value in values.items():
            if key not in PARAM_KEYS:
                raise ValueError(f"unknown parameter {key!r} for agent type {name!r}; "
                                 f"known: {', '.join(PARAM_KEYS)}")
            table[name][key] = float(value)
    for name, p in table.items():
        checks = [("d_soc", p["d_soc"] > 0), ("d_pub", p["d_pub"] > p["d_soc"]),
                  ("tau", p["tau"] > 0), ("phi", 0 <= p["phi"] <= 90), ("rho", p["rho"] > 0),
                  ("radius_factor", p["radius_factor"] >= 0),
                  ("max_speed_factor", p["max_speed_factor"] >= 0)]
        for key, ok in checks:
            if not (ok and np.isfinite(p[key])):
                raise ValueError(f"type_params[{name!r}][{key!r}] = {p[key]!r} is out of range "
                                 "(need d_pub > d_soc > 0, tau > 0, 0 <= phi <= 90 degrees, "
                                 "rho > 0, radius_factor, max_speed_factor >= 0)")
    columns = {key: np.array([table[t.name.lower()][key] for t in AgentType], np.float64)
               for key in PARAM_KEYS}
    columns["phi"] = np.deg2rad(columns["phi"])
    return TypeTable(**columns)


@dataclass(frozen=True)
class InteractionCarry:
    """What the interaction model remembers between frames, keyed by track ids."""

    intent_pairs: np.ndarray  # (m, 2) int64 ordered (id_i, id_k) within d_soc_i
    intent_frames: np.ndarray  # (m,) float64 consecutive frames within d_soc_i, >= dt
    merged_pairs: np.ndarray  # (q, 2) int64 (id_a, id_b), id_a < id_b

    @staticmethod
    def empty() -> InteractionCarry:
        pairs = np.zeros((0, 2), np.int64)
        return InteractionCarry(pairs, np.zeros(0), pairs.copy())


@dataclass(frozen=True)
class Interactions:
    """One frame's interaction decisions (n agents, in the input order)."""

    partner: np.ndarray  # (n,) int64 index of the partner, -1 for none
    merged: np.ndarray  # (n,) bool: in a merged pair
    pref_velocities: np.ndarray  # (n, 2): turned (pairs), mean (merged), v_pref (others)
    meeting_time: np.ndarray  # (n,) frames |p_i - p_k| / |v_i - v_k| (inf without partner)
    carry: InteractionCarry


# ---------------------------------------------------------------------------------------------
# geometry


def unit(v: np.ndarray) -> np.ndarray:
    """Row-wise unit vectors; the zero vector stays zero (never NaN)."""
    v = np.asarray(v, np.float64)
    norm = np.hypot(v[..., 0], v[..., 1])
    out = np.zeros_like(v)
    ok = norm > 0
    out[ok] = v[ok] / norm[ok, None]
    return out


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """2-D cross product a.x b.y - a.y b.x, row-wise."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]


def _cos_sin(phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    c, s = np.cos(phi), np.sin(phi)
    return (np.where(np.abs(c) < _ZERO_TRIG, 0.0, c), np.where(np.abs(s) < _ZERO_TRIG, 0.0, s))


def steering_cone(v_pref: np.ndarray, phi: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(axis, e1, e2, has_axis): axis = unit(v_pref), e1/e2 = axis rotated by -phi/+phi."""
    axis = unit(v_pref)
    has_axis = (axis != 0).any(axis=-1)
    c, s = _cos_sin(np.asarray(phi, np.float64))
    ax, ay = axis[..., 0], axis[..., 1]
    e1 = np.stack([ax * c + ay * s, -ax * s + ay * c], axis=-1)
    e2 = np.stack([ax * c - ay * s, ax * s + ay * c], axis=-1)
    return axis, e1, e2, has_axis


def omega1(e1: np.ndarray, e2: np.ndarray, d: np.ndarray, rho: np.ndarray) -> np.ndarray:
    """A boundary ray meets the disc of radius rho around d (relative to the apex), or the
    apex lies in the disc."""
    hits = np.zeros(np.shape(d)[:-1], bool)
    for e in (e1, e2):
        hits |= (dot(e, d) >= 0) & (np.abs(cross(e, d)) <= rho)
    return hits | (np.hypot(d[..., 0], d[..., 1]) <= rho)


def omega2(e1: np.ndarray, e2: np.ndarray, d: np.ndarray, rho: np.ndarray) -> np.ndarray:
    """The disc lies inside the cone: the spec's sign and distance tests, verbatim."""
    c1, c2 = cross(e1, d), cross(e2, d)
    return ((np.sign(c1) == np.sign(cross(e1, e2))) & (np.sign(c2) == np.sign(cross(e2, e1)))
            & (np.abs(c1) >= rho) & (np.abs(c2) >= rho))


def in_cone(axis: np.ndarray, phi: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Points d (relative to the apex, d != 0) in the closed cone: angle to the axis <= phi."""
    c, _ = _cos_sin(np.asarray(phi, np.float64))
    norm = np.hypot(d[..., 0], d[..., 1])
    return (norm > 0) & (dot(axis, d) >= c * norm)


# ---------------------------------------------------------------------------------------------
# pairs


BRUTE_FORCE_MAX = 48  # up to this many agents, all pairs cost less than building k-d trees


def _candidate_pairs_all(ids: np.ndarray, positions: np.ndarray, d_pub: np.ndarray,
                         max_candidates: int | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`candidate_pairs` from all pairs: the same set (nearest by exact distance, ties by id)."""
    n = len(positions)
    diff = positions[None, :, :] - positions[:, None, :]  # [i, k] = p_k - p_i
    dist = np.hypot(diff[..., 0], diff[..., 1])
    ok = dist <= d_pub[:, None]
    np.fill_diagonal(ok, False)
    if max_candidates is not None and max_candidates + 1 < n:
        order = np.lexsort((np.broadcast_to(ids, (n, n)), np.where(ok, dist, np.inf)), axis=-1)
        rank = np.empty((n, n), np.int64)
        np.put_along_axis(rank, order, np.broadcast_to(np.arange(n), (n, n)), axis=1)
        ok &= rank < max_candidates
    i, k = np.nonzero(ok)
    d = dist[i, k]
    order = np.lexsort((ids[k], d, i))  # grouped by i, nearest first, as the tree path
    return i[order], k[order], d[order]


def candidate_pairs(ids: np.ndarray, positions: np.ndarray, d_pub: np.ndarray,
                    max_candidates: int | None = None
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Ordered pairs (i, k), k != i, |p_k - p_i| <= d_pub[i]: (i, k, dist), grouped by i (in no
    particular order within a group); at most `max_candidates` per i when given: the nearest,
    exact distance ties at the cut broken by the smaller track id.

    k-d tree queries, one per octave of d_pub (agents whose d_pub lies in [2^(e-1), 2^e) query
    with their largest d_pub), so one large box does not widen everyone's search: range queries
    without a cap, nearest-(cap + 2) queries with one (agents whose cut falls on a tie, within
    1e-9 relative, are redone with a range query and an exact sort)."""
    n = len(positions)
    empty = np.zeros(0, np.int64)
    if n < 2 or max_candidates == 0:
        return empty, empty.copy(), np.zeros(0)
    if n <= BRUTE_FORCE_MAX:
        return _candidate_pairs_all(ids, positions, d_pub, max_candidates)
    tree = cKDTree(positions)
    _, octave = np.frexp(d_pub)
    found_i, found_k, redo = [], [], []
    for e in np.unique(octave):
        members = np.nonzero(octave == e)[0]
        reach = float(d_pub[members].max()) * (1 + 1e-9)  # the exact test follows
        if max_candidates is None or max_candidates + 1 >= n:
            rec = cKDTree(positions[members]).sparse_distance_matrix(tree, reach,
                                                                     output_type="ndarray")
            found_i.append(members[rec["i"]])
            found_k.append(rec["j"].astype(np.int64))
            continue
        q = max_candidates + 2
        _, idx = tree.query(positions[members], k=q, distance_upper_bound=reach)
        i = np.broadcast_to(members[:, None], idx.shape)
        valid = idx < n
        k = np.where(valid, idx, 0)
        diff = positions[k] - positions[i]
        dist = np.where(valid, np.hypot(diff[..., 0], diff[..., 1]), np.inf)
        valid &= (k != i) & (dist <= d_pub[i])
        dist = np.where(valid, dist, np.inf)
        order = np.argsort(dist, axis=1, kind="stable")
        dist = np.take_along_axis(dist, order, axis=1)
        k = np.take_along_axis(k, order, axis=1)
        cut = max_candidates
        with np.errstate(invalid="ignore"):  # inf - inf where fewer than cut + 1 are found
            tie = np.isfinite(dist[:, cut]) & (dist[:, cut] - dist[:, cut - 1]
                                               <= 1e-9 * dist[:, cut])
        keep = np.isfinite(dist[:, :cut]) & ~tie[:, None]
        found_i.append(i[:, :cut][keep])
        found_k.append(k[:, :cut][keep])
        redo.append(members[tie])
    i, k = np.concatenate(found_i), np.concatenate(found_k)
    diff = positions[k] - positions[i]
    dist = np.hypot(diff[:, 0], diff[:, 1])
    keep = (i != k) & (dist <= d_pub[i])
    i, k, dist = i[keep], k[keep], dist[keep]
    redo = np.concatenate(redo) if redo else empty
    if len(redo):
        hits = tree.query_ball_point(positions[redo], r=d_pub[redo] * (1 + 1e-9))
        ri = np.repeat(redo, [len(h) for h in hits])
        rk = np.concatenate([np.asarray(h, np.int64) for h in hits])
        rd = np.hypot(*(positions[rk] - positions[ri]).T)
        ok = (ri != rk) & (rd <= d_pub[ri])
        ri, rk, rd = ri[ok], rk[ok], rd[ok]
        order = np.lexsort((ids[rk], rd, ri))
        ri, rk, rd = ri[order], rk[order], rd[order]
        start = np.searchsorted(ri, ri, side="left")
        ok = np.arange(len(ri)) - start < max_candidates
        i, k, dist = (np.concatenate([i, ri[ok]]), np.concatenate([k, rk[ok]]),
                      np.concatenate([dist, rd[ok]]))
    order = np.argsort(i, kind="stable")
    return i[order], k[order], dist[order]


def pair_codes(ids: np.ndarray, pairs: np.ndarray) -> np.ndarray:
    """One int64 code per id pair: rank(id_a) * n + rank(id_b) over this frame's ids; -1 where
    an id is not in the frame."""
    n = len(ids)
    pairs = np.asarray(pairs, np.int64).reshape(-1, 2)
    if n == 0:
        return np.full(len(pairs), -1, np.int64)
    sorted_ids = np.sort(ids)
    rank = np.minimum(np.searchsorted(sorted_ids, pairs), n - 1)
    present = (sorted_ids[rank] == pairs).all(axis=1)
    return np.where(present, rank[:, 0] * n + rank[:, 1], -1)


def update_intent(ids: np.ndarray, i: np.ndarray, k: np.ndarray, dist: np.ndarray,
                  params: AgentParams, dt: float, carry: InteractionCarry
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per candidate pair (frames within d_soc_i so far, intent), and the carry's new
    (intent_pairs, intent_frames): only the pairs within d_soc_i now."""
    within = dist <= params.d_soc[i]
    pairs = np.stack([ids[i], ids[k]], axis=1)
    before = np.zeros(len(i))
    old = pair_codes(ids, carry.intent_pairs)
    if len(old) and len(i):
        order = np.argsort(old)
        sorted_old = old[order]
        rank = np.empty(len(ids), np.int64)
        rank[np.argsort(ids)] = np.arange(len(ids))
        now = rank[i] * len(ids) + rank[k]  # = pair_codes(ids, pairs)
        pos = np.minimum(np.searchsorted(sorted_old, now), len(old) - 1)
        hit = sorted_old[pos] == now
        before[hit] = carry.intent_frames[order[pos[hit]]]
    frames = np.where(within, before + dt, 0.0)
    intent = within & (frames >= params.tau[i])
    return frames, intent, pairs[within], frames[within]


def match_pairs(a: np.ndarray, b: np.ndarray, rank: np.ndarray, n: int) -> np.ndarray:
    """Greedy matching of undirected edges (a, b) in increasing unique `rank`: partner index per
    agent (-1 for none). Vectorised as rounds of edges that are the best of both ends."""
    partner = np.full(n, -1, np.int64)
    active = np.ones(len(a), bool)
    while active.any():
        ea, eb, er = a[active], b[active], rank[active]
        best = np.full(n, np.iinfo(np.int64).max, np.int64)
        np.minimum.at(best, ea, er)
        np.minimum.at(best, eb, er)
        take = (best[ea] == er) & (best[eb] == er)
        partner[ea[take]] = eb[take]
        partner[eb[take]] = ea[take]
        active &= (partner[a] < 0) & (partner[b] < 0)
    return partner


def _index_of(ids: np.ndarray, wanted: np.ndarray) -> np.ndarray:
    """Index of each wanted id in ids (-1 where absent)."""
    if len(ids) == 0:
        return np.full(np.shape(wanted), -1, np.int64)
    order = np.argsort(ids, kind="stable")
    pos = np.minimum(np.searchsorted(ids[order], wanted), len(ids) - 1)
    return np.where(ids[order][pos] == wanted, order[pos], -1)


# ---------------------------------------------------------------------------------------------
# one frame


def checked_frame(ids: np.ndarray, positions: np.ndarray, velocities: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Contiguous (ids, positions, velocities) of one frame, or a ValueError saying what is
    wrong: row counts, non-finite values, repeated track ids."""
    ids = np.ascontiguousarray(ids, np.int64).reshape(-1)
    n = len(ids)
    p = np.ascontiguousarray(positions, np.float64).reshape(-1, 2)
    v = np.ascontiguousarray(velocities, np.float64).reshape(-1, 2)
    if len(p) != n or len(v) != n:
        raise ValueError(f"{n} ids, {len(p)} positions, {len(v)} velocities")
    if not (np.isfinite(p).all() and np.isfinite(v).all()):
        raise ValueError("positions and velocities must be finite")
    if n > 1 and (np.diff(np.sort(ids)) == 0).any():
        raise ValueError("track ids must be unique within a frame")
    return ids, p, v


def interaction_step(ids: np.ndarray, positions: np.ndarray, velocities: np.ndarray,
                     params: AgentParams, dt: float = 1.0, carry: InteractionCarry | None = None,
                     max_candidates: int | None = None, steer: float = 1.0,
                     converging_only: bool = False) -> Interactions:
    """Intent, ability, partner choice, merge and turned preferred velocities for one frame.

    ids (n,) unique track ids; positions (n, 2) px; velocities (n, 2) px/frame (both v and
    v_pref); params per agent in px (`TypeTable.per_agent(types, heights)`); dt frames per step;
    carry from the previous frame (None: the first frame); max_candidates per agent (None: all
    within d_pub); steer: how far a pair turns toward each other, (1 - steer) v + steer |v|
    unit(p_k - p_i) (1: the spec's full turn); converging_only: i can interact with k only
    while the pair closes in, (p_k - p_i) . (v_k - v_i) < 0 (False: the spec). Finite inputs
    only (ValueError otherwise).
    """
    ids, p, v = checked_frame(ids, positions, velocities)
    n = len(ids)
    carry = InteractionCarry.empty() if carry is None else carry

    # merged pairs that persist: both tracks present and still overlapping
    merged_idx = _index_of(ids, carry.merged_pairs.reshape(-1)).reshape(-1, 2)
    ma, mb = merged_idx[:, 0], merged_idx[:, 1]
    alive = (ma >= 0) & (mb >= 0)
    ma, mb = ma[alive], mb[alive]
    gap = np.hypot(*(p[ma] - p[mb]).T)
    still = gap < params.rho[ma] + params.rho[mb]
    ma, mb = ma[still], mb[still]
    times = np.bincount(np.concatenate([ma, mb]), minlength=n)  # a hand-made carry may name a
    single = (times[ma] == 1) & (times[mb] == 1)  # track in two merged pairs: both are dropped
    ma, mb = ma[single], mb[single]
    in_merge = np.zeros(n, bool)
    in_merge[ma] = in_merge[mb] = True

    # candidates, intent counters
    ci, ck, dist = candidate_pairs(ids, p, params.d_pub, max_candidates)
    _, intent, intent_pairs, intent_frames = update_intent(ids, ci, ck, dist, params, dt, carry)

    # ability: cone of i, Omega1 or Omega2, not blocked
    axis, e1, e2, has_axis = steering_cone(v, params.phi)
    d = p[ck] - p[ci]
    cone_hit = in_cone(axis[ci], params.phi[ci], d) & has_axis[ci]
    nearest_in_cone = np.full(n, np.inf)
    np.minimum.at(nearest_in_cone, ci[cone_hit], dist[cone_hit])
    blocked = nearest_in_cone[ci] < dist
    able = (intent & has_axis[ci] & ~blocked & ~in_merge[ci] & ~in_merge[ck])
    able &= omega1(e1[ci], e2[ci], d, params.rho[ck]) | omega2(e1[ci], e2[ci], d,
                                                                params.rho[ck])
    if converging_only:
        able &= dot(d, v[ck] - v[ci]) < 0

    # partner choice: directed score, undirected pair keeps its best key, greedy matching
    w, k = ci[able], ck[able]
    ahead = p[w] + v[w] * dt - p[k]
    score = np.hypot(ahead[:, 0], ahead[:, 1])
    order = np.lexsort((ids[k], ids[w], score))
    w, k = w[order], k[order]
    lo, hi = np.minimum(w, k), np.maximum(w, k)
    _, first = np.unique(np.stack([lo, hi], axis=1), axis=0, return_index=True)
    partner = match_pairs(lo[first], hi[first], first, n)
    partner[ma], partner[mb] = mb, ma

    # new merges: formed pairs whose personal spaces overlap
    a = np.nonzero((partner >= 0) & (np.arange(n) < partner))[0]
    b = partner[a]
    gap = np.hypot(*(p[a] - p[b]).T)
    merge = gap < params.rho[a] + params.rho[b]
    merged = np.zeros(n, bool)
    merged[a[merge]] = merged[b[merge]] = True
    pair_ids = np.sort(np.stack([ids[a[merge]], ids[b[merge]]], axis=1), axis=1)

    # preferred velocities
    pref = v.copy()
    both = partner >= 0
    idx = np.nonzero(both)[0]
    speed = np.hypot(v[idx, 0], v[idx, 1])
    pref[idx] = speed[:, None] * unit(p[partner[idx]] - p[idx])
    if steer != 1.0:
        pref[idx] = (1.0 - steer) * v[idx] + steer * pref[idx]
    mean = 0.5 * (v[idx] + v[partner[idx]])
    pref[idx[merged[idx]]] = mean[merged[idx]]
    meeting = np.full(n, np.inf)
    rel = np.hypot(*(v[idx] - v[partner[idx]]).T)
    gap = np.hypot(*(p[idx] - p[partner[idx]]).T)
    with np.errstate(divide="ignore", invalid="ignore"):
        meeting[idx] = np.where(gap == 0, 0.0, gap / rel)

    new_carry = InteractionCarry(intent_pairs, intent_frames, pair_ids.astype(np.int64))
    return Interactions(partner, merged, pref, meeting, new_carry)
