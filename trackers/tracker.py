"""RoadTrack: online tracking by detection with a swappable motion model.

Each frame (paper, Section IV; shared/docs/simcai.md):
1. predict: the motion model gives every track's velocity from the joint state; the batched
   Kalman filter moves the tracks with it;
2. cost: detections are gated to a circle around each predicted centre (radius `gate` box
   heights: the paper's H_i), cost = lambda1 * cosine distance of appearance features +
   (1 - lambda1) * (1 - IoU);
3. assignment: Hungarian (scipy), pairs above `max_cost` rejected. With `high_score` set,
   tracks left unmatched get a second round against the low-scoring detections (ByteTrack's
   idea: occluded agents are often detected with low confidence), IoU only;
   with `confirmed_first`, tentative tracks get a third round on what is left;
4. update: Kalman update of matched tracks, birth after `n_init` consecutive hits, death
   after `max_age` missed frames (tentative tracks die at their first miss).
Only confirmed tracks matched in this frame are output, unless `output_coasting`.

All track data live in arrays (no per-track objects), so every step is a handful of array
operations whatever the number of tracks.

Two association paths, the same matches (`association` explains why and where ties may
differ): dense (the tracks x detections matrix, `linear_sum_assignment`), quadratic to cubic in
the number of agents but the fastest on a few tens; sparse (`association.py`: only the gated
pairs, assigned by shortest augmenting paths on the sparse graph, or per connected component
in the numpy reference), near-linear. `association="auto"` takes the dense path for frames of
at most `DENSE_MAX_PAIRS` track-detection pairs (measured on one core: below it the dense path
is faster), the sparse one above. The appearance term is computed per feasible pair (each
value depends on its pair only, so both paths see the same bits).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
from scipy.optimize import linear_sum_assignment

from . import association, kalman, kernels
from .association import INFEASIBLE, SparseCost
from .motion.base import MotionModel, MotionState
from .motion.params import (
    ANY_FINITE,
    AT_LEAST_ONE,
    NON_NEGATIVE,
    POSITIVE,
    UNIT,
    Check,
    Choice,
    Range,
    Search,
    check_params,
    declared_types,
)

STAGES = ("predict", "cost", "assignment", "update")
ASSOCIATIONS = ("auto", "dense", "sparse")
DENSE_MAX_PAIRS = 100 * 100  # "auto": tracks x detections up to this take the dense path
Cost = np.ndarray | SparseCost


MAX_COST = 2.0  # the largest cost a gated pair can have: cosine distance 2 (or 1 - IoU = 1)


def _param(default: Any, check: Check, search: Search | None = None) -> Any:
    """A field with its allowed values beside it (read by `TrackerConfig.__post_init__`) and,
    for the ones `harness tune` may search, its search range (`tracker_search`)."""
    return field(default=default, metadata={"check": check, "search": search})


@dataclass(frozen=True)
class TrackerConfig:
    """Tracker parameters. Units: frames, box heights, scores as the detector gives them.

    Each field carries its range (`_param`); `__post_init__` checks every field against its
    annotation and range, since YAML and the command line hand over 1.5, true or .nan as they
    are (a float max_age or a NaN max_cost would silently change every result).
    """

    n_init: int = _param(3, AT_LEAST_ONE, Search(1, 5, integer=True))  # consecutive matched
    #   frames before a track is confirmed (output)
    max_age: int = _param(120, NON_NEGATIVE, Search(5, 300, log=True, integer=True))  # frames
    #   a confirmed track may go unmatched before it is deleted
    gate: float = _param(3.0, POSITIVE, Search(0.5, 6.0))  # gating radius around the
    #   predicted centre, in predicted box heights
    max_cost: float = _param(0.7, Range(0.0, MAX_COST), Search(0.3, 1.0))  # reject matches
    #   above this cost (with lambda1 = 0: IoU < 0.3); MAX_COST accepts every gated pair
    lambda_appearance: float = _param(0.0, UNIT)  # lambda1; used only when features are given
    min_score: float = _param(-np.inf, Range(allow_inf=True))  # detections below are ignored
    #   entirely (-inf: none is)
    high_score: float | None = _param(None, ANY_FINITE)  # if set: only detections >= it start
    #   tracks and match first; the rest (>= min_score) match in a second round
    low_max_cost: float = _param(0.4, UNIT, Search(0.2, 0.9))  # cost threshold of that second
    #   round (IoU only: 1 - IoU is in [0, 1])
    birth_score: float | None = _param(None, ANY_FINITE)  # detections must score >= it to
    #   start a track
    iou_buffer: float = _param(0.0, NON_NEGATIVE, Search(0.0, 0.5))  # first round: boxes
    #   grown by this fraction of their size on every side before IoU (C-BIoU's buffered IoU:
    #   irregular motion still overlaps)
    fuse_score: bool = _param(False, None)  # first round: cost = 1 - IoU * score (ByteTrack's
    #   MOT17 option)
    confirmed_first: bool = _param(False, None)  # ByteTrack's order: confirmed tracks take the
    #   high detections first, tentative ones get what is left; only tracks matched in the
    #   last frame (not lost ones) take part in the low-score round
    output_coasting: bool = _param(False, None)  # also output confirmed tracks predicted
    #   without a match
    output: str = _param("detection", Choice(("detection", "filter")))  # "detection": the
    #   matched box; "filter": the Kalman estimate
    use_numba: bool = _param(True, None)  # numba kernels for the filter and the cost; False:
    #   numpy reference
    motion_max_misses: int | None = _param(5, NON_NEGATIVE, Search(0, 60, integer=True))
    #   tracks unmatched for longer coast on the filter's velocity instead of joining the
    #   motion model's joint prediction (None: all join)
    association: str = _param("auto", Choice(ASSOCIATIONS))  # "dense" matrix, "sparse" gated
    #   pairs, or "auto": dense up to DENSE_MAX_PAIRS tracks x detections (the same matches
    #   either way)

    def __post_init__(self) -> None:
        checks = {f.name: f.metadata.get("check") for f in fields(self)}
        check_params("", declared_types(TrackerConfig), checks,
                     {name: getattr(self, name) for name in checks})


def tracker_search() -> dict[str, Search]:
    """The tracker parameters `harness tune` may search, with their ranges."""
    return {f.name: f.metadata["search"] for f in fields(TrackerConfig)
            if f.metadata.get("search") is not None}


def gated_cost_numpy(predicted: np.ndarray, centres: np.ndarray, heights: np.ndarray,
                     boxes: np.ndarray, gate: float) -> np.ndarray:
    """1 - IoU, INFEASIBLE outside the gating circle (reference of kernels.gated_iou_cost)."""
    cost = 1.0 - iou_matrix(predicted, boxes)
    det_centres = boxes[:, :2] + boxes[:, 2:] / 2
    offset = centres[:, None, :] - det_centres[None, :, :]
    radius = gate * heights
    cost[(offset**2).sum(axis=2) > (radius**2)[:, None]] = INFEASIBLE
    return cost


def iou_matrix(a_xywh: np.ndarray, b_xywh: np.ndarray) -> np.ndarray:
    """IoU of every box in a with every box in b (x, y, w, h)."""
    ax1, ay1 = a_xywh[:, 0:1], a_xywh[:, 1:2]
    ax2, ay2 = ax1 + a_xywh[:, 2:3], ay1 + a_xywh[:, 3:4]
    bx1, by1 = b_xywh[:, 0], b_xywh[:, 1]
    bx2, by2 = bx1 + b_xywh[:, 2], by1 + b_xywh[:, 3]
    iw = np.clip(np.minimum(ax2, bx2) - np.maximum(ax1, bx1), 0, None)
    ih = np.clip(np.minimum(ay2, by2) - np.maximum(ay1, by1), 0, None)
    inter = iw * ih
    union = a_xywh[:, 2:3] * a_xywh[:, 3:4] + b_xywh[:, 2] * b_xywh[:, 3] - inter
    return inter / np.maximum(union, 1e-12)


@dataclass
class Tracks:
    """Every live track, column by column."""

    ids: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    mean: np.ndarray = field(default_factory=lambda: np.zeros((0, 8)))
    cov: np.ndarray = field(default_factory=lambda: np.zeros((0, 8, 8)))
    hits: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    misses: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    confirmed: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))
    types: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    observed: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))  # last matched box
    classes: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))  # last matched
    features: np.ndarray | None = None

    COLUMNS = ("ids", "mean", "cov", "hits", "misses", "confirmed", "types", "observed",
               "classes")

    def __len__(self) -> int:
        return len(self.ids)

    def keep(self, mask: np.ndarray) -> None:
        for name in self.COLUMNS:
            setattr(self, name, getattr(self, name)[mask])
        if self.features is not None:
            self.features = self.features[mask]

    def append(self, other: Tracks) -> None:
        for name in self.COLUMNS:
            setattr(self, name, np.concatenate([getattr(self, name), getattr(other, name)]))
        if other.features is not None:
            self.features = (other.features if self.features is None or not len(self.ids)
                             else np.concatenate([self.features, other.features]))


def _buffered(xywh: np.ndarray, buffer: float) -> np.ndarray:
    """Boxes grown by `buffer` x their size on every side, centres kept."""
    out = xywh.copy()
    out[:, :2] -= buffer * xywh[:, 2:]
    out[:, 2:] *= 1 + 2 * buffer
    return out


def _take(cost: Cost, rows: np.ndarray, cols: np.ndarray | None = None) -> Cost:
    """cost[rows][:, cols] for either kind of cost."""
    if isinstance(cost, SparseCost):
        return cost.take(rows, cols)
    return cost[rows] if cols is None else cost[rows][:, cols]


def _normalise(features: np.ndarray) -> np.ndarray:
    return features / np.maximum(np.linalg.norm(features, axis=1, keepdims=True), 1e-12)


class RoadTrack:
    """The tracker. `update` takes one frame's detections and returns the tracks to output."""

    def __init__(self, motion: MotionModel, config: TrackerConfig | None = None,
                 **overrides: Any) -> None:
        self.motion = motion
        base = config or TrackerConfig()
        self.config = TrackerConfig(**{**base.__dict__, **overrides})
        self.reset()

    def reset(self) -> None:
        self.tracks = Tracks()
        self.carry = self.motion.initial_carry()
        self.next_id = 1
        self.output_classes = np.zeros(0, np.int64)
        self.timings: dict[str, list[int]] = {stage: [] for stage in STAGES}

    # -- the four stages -----------------------------------------------------------------

    def _predict(self) -> None:
        t = self.tracks
        if not len(t):
            return
        limit = self.config.motion_max_misses
        joint = slice(None) if limit is None else t.misses <= limit
        state = MotionState(
            ids=t.ids[joint], positions=t.mean[joint, 0:2], velocities=t.mean[joint, 4:6],
            sizes=np.column_stack([t.mean[joint, 2] * t.mean[joint, 3], t.mean[joint, 3]]),
            types=t.types[joint],
        )
        predicted, self.carry = self.motion.predict(state, self.carry)
        if limit is None:
            velocity = predicted
        else:
            velocity = t.mean[:, 4:6].copy()
            velocity[joint] = predicted
        if self.config.use_numba:
            kernels.kalman_predict(t.mean, t.cov, np.ascontiguousarray(velocity, np.float64),
                                   True, 1.0, kalman.STD_WEIGHT_POSITION,
                                   kalman.STD_WEIGHT_VELOCITY)
        else:
            t.mean, t.cov = kalman.predict(t.mean, t.cov, velocity)

    def _sparse(self, n_tracks: int, n_boxes: int) -> bool:
        """This frame's association path (see the module docstring)."""
        mode = self.config.association
        return mode == "sparse" or (mode == "auto" and n_tracks * n_boxes > DENSE_MAX_PAIRS)

    def _cost(self, boxes: np.ndarray, features: np.ndarray | None, buffer: float = 0.0,
              scores: np.ndarray | None = None, sparse: bool = False,
              rows: np.ndarray | None = None) -> Cost:
        """Cost of tracks `rows` (None: all) x `boxes`: a dense matrix, INFEASIBLE outside the
        gate, or its feasible entries (`sparse`); the same numbers either way."""
        t, cfg = self.tracks, self.config
        mean = t.mean if rows is None else t.mean[rows]
        track_features = t.features if rows is None or t.features is None else t.features[rows]
        predicted = kalman.xyah_to_xywh(mean[:, :4])
        if buffer:
            predicted, boxes = _buffered(predicted, buffer), _buffered(boxes, buffer)
        if sparse:
            gated = association.gated_pairs if cfg.use_numba else association.gated_pairs_numpy
            pairs = gated(predicted, mean[:, 0:2], mean[:, 3], boxes, cfg.gate)
            values = self._pair_terms(pairs.values, pairs.rows, pairs.cols, scores, features,
                                      track_features)
            return pairs.with_values(values)
        if cfg.use_numba:
            cost = np.empty((len(mean), len(boxes)))
            kernels.gated_iou_cost(predicted, boxes, mean[:, 0].copy(), mean[:, 1].copy(),
                                   mean[:, 3].copy(), cfg.gate, INFEASIBLE, cost)
        else:
            cost = gated_cost_numpy(predicted, mean[:, 0:2], mean[:, 3], boxes, cfg.gate)
        if scores is not None or self._appearance_on(features, track_features):
            i, j = np.nonzero(~(cost >= INFEASIBLE))
            cost[i, j] = self._pair_terms(cost[i, j], i, j, scores, features, track_features)
        return cost

    def _appearance_on(self, features: np.ndarray | None,
                       track_features: np.ndarray | None) -> bool:
        return (self.config.lambda_appearance > 0 and features is not None
                and track_features is not None)

    def _pair_terms(self, iou_cost: np.ndarray, rows: np.ndarray, cols: np.ndarray,
                    scores: np.ndarray | None, features: np.ndarray | None,
                    track_features: np.ndarray | None) -> np.ndarray:
        """The score and appearance terms of feasible pairs (row, col), from 1 - IoU."""
        cost = iou_cost
        if scores is not None:
            cost = 1.0 - (1.0 - cost) * scores[cols]
        if self._appearance_on(features, track_features):
            lam = self.config.lambda_appearance
            cosine = association.pair_cosine(track_features, _normalise(features), rows, cols,
                                             self.config.use_numba)
            # tracks born in frames without features have NaN appearance: IoU alone there
            cost = np.where(np.isnan(cosine), cost, lam * cosine + (1 - lam) * cost)
        return cost

    def _associate(self, cost: Cost, boxes: np.ndarray, high: np.ndarray, hi: np.ndarray,
                   sparse: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """All rounds of matching: (track rows, detection columns) into this frame's arrays."""
        cfg, t = self.config, self.tracks
        n = len(t)
        first = t.confirmed if cfg.confirmed_first else np.ones(n, bool)
        order = np.flatnonzero(first)
        r, c = self._assign(_take(cost, order), cfg.max_cost)
        rows, cols = [order[r]], [hi[c]]
        taken = np.zeros(n, bool)
        taken[order[r]] = True
        if cfg.high_score is not None:
            lo = np.flatnonzero(~high)
            eligible = ~taken & (t.confirmed & (t.misses == 0) if cfg.confirmed_first else True)
            rest = np.flatnonzero(eligible)
            if len(lo) and len(rest):
                low = (self._cost(boxes[lo], None, sparse=True, rows=rest) if sparse
                       else self._cost(boxes[lo], None)[rest])
                r2, c2 = self._assign(low, cfg.low_max_cost)
                rows.append(rest[r2])
                cols.append(lo[c2])
                taken[rest[r2]] = True
        if cfg.confirmed_first:
            tentative = np.flatnonzero(~t.confirmed & ~taken)
            free = np.ones(len(hi), bool)
            free[c] = False
            if len(tentative) and free.any():
                fc = np.flatnonzero(free)
                r3, c3 = self._assign(_take(cost, tentative, fc), cfg.max_cost)
                rows.append(tentative[r3])
                cols.append(hi[fc[c3]])
        return np.concatenate(rows), np.concatenate(cols)

    def _assign(self, cost: Cost, max_cost: float) -> tuple[np.ndarray, np.ndarray]:
        """Optimal matching (rows, cols), pairs above max_cost rejected."""
        if isinstance(cost, SparseCost):
            edges = association.solve(cost, self.config.use_numba)
            ok = cost.values[edges] <= max_cost
            return cost.rows[edges[ok]], cost.cols[edges[ok]]
        if cost.size == 0:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        rows, cols = linear_sum_assignment(cost)
        ok = cost[rows, cols] <= max_cost
        return rows[ok], cols[ok]

    def _update(self, boxes: np.ndarray, types: np.ndarray, classes: np.ndarray,
                features: np.ndarray | None, rows: np.ndarray, cols: np.ndarray,
                births: np.ndarray) -> None:
        t, cfg = self.tracks, self.config
        matched = np.zeros(len(t), bool)
        matched[rows] = True
        if len(rows):
            z = kalman.xywh_to_xyah(boxes[cols])
            if cfg.use_numba:
                kernels.kalman_update(t.mean, t.cov, rows.astype(np.int64), z,
                                      kalman.STD_WEIGHT_POSITION)
            else:
                t.mean[rows], t.cov[rows] = kalman.update(t.mean[rows], t.cov[rows], z)
            t.types[rows] = types[cols]
            t.classes[rows] = classes[cols]
            t.observed[rows] = boxes[cols]
            if features is not None and t.features is not None:
                t.features[rows] = _normalise(features[cols])
        t.hits = np.where(matched, t.hits + 1, 0)
        t.misses = np.where(matched, 0, t.misses + 1)
        t.confirmed |= t.hits >= cfg.n_init
        alive = matched | (t.confirmed & (t.misses <= cfg.max_age))
        t.keep(alive)
        if len(births):
            mean, cov = kalman.initiate(kalman.xywh_to_xyah(boxes[births]))
            n = len(births)
            born = Tracks(
                ids=np.arange(self.next_id, self.next_id + n), mean=mean, cov=cov,
                hits=np.ones(n, np.int64), misses=np.zeros(n, np.int64),
                confirmed=np.full(n, cfg.n_init <= 1), types=types[births].astype(np.int64),
                observed=boxes[births].copy(), classes=classes[births].astype(np.int64),
                features=self._birth_features(features, births),
            )
            self.next_id += n
            t.append(born)

    def _birth_features(self, features: np.ndarray | None, births: np.ndarray
                        ) -> np.ndarray | None:
        """Appearance of new tracks: NaN (unknown) when this frame came without features."""
        known = self.tracks.features
        if features is not None:
            return _normalise(features[births])
        return None if known is None else np.full((len(births), known.shape[1]), np.nan)

    # -- one frame -----------------------------------------------------------------------

    def update(self, boxes: np.ndarray, scores: np.ndarray | None = None,
               types: np.ndarray | None = None, features: np.ndarray | None = None,
               classes: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Track one frame: detections (m, 4) xywh -> (ids (k,), boxes (k, 4) xywh).

        `classes` (m,), the detections' class ids, only ride along: each track carries the
        class of its last matched detection, and `output_classes` holds those of the tracks
        just returned (-1 where no class was given)."""
        cfg = self.config
        boxes = np.asarray(boxes, np.float64).reshape(-1, 4)
        m = len(boxes)
        scores = np.ones(m) if scores is None else np.asarray(scores, np.float64)
        types = np.zeros(m, np.int64) if types is None else np.asarray(types, np.int64)
        classes = np.full(m, -1, np.int64) if classes is None else np.asarray(classes, np.int64)
        keep = scores >= cfg.min_score
        if not keep.all():
            boxes, scores, types, classes = boxes[keep], scores[keep], types[keep], classes[keep]
            features = None if features is None else features[keep]
        if features is not None and self.tracks.features is None and not len(self.tracks):
            self.tracks.features = np.zeros((0, features.shape[1]))
        clock = time.perf_counter_ns

        t0 = clock()
        self._predict()
        t1 = clock()
        high = np.ones(len(boxes), bool) if cfg.high_score is None else scores >= cfg.high_score
        hi = np.flatnonzero(high)
        sparse = self._sparse(len(self.tracks), len(hi))
        cost = self._cost(boxes[hi], None if features is None else features[hi], cfg.iou_buffer,
                          scores[hi] if cfg.fuse_score else None, sparse)
        t2 = clock()
        rows, cols = self._associate(cost, boxes, high, hi, sparse)
        t3 = clock()
        unused = high.copy() if cfg.birth_score is None else scores >= cfg.birth_score
        unused[cols] = False
        births = np.flatnonzero(unused)
        self._update(boxes, types, classes, features, rows, cols, births)
        t4 = clock()
        for stage, a, b in zip(STAGES, (t0, t1, t2, t3), (t1, t2, t3, t4), strict=True):
            self.timings[stage].append(b - a)
        return self._output()

    def _output(self) -> tuple[np.ndarray, np.ndarray]:
        t = self.tracks
        show = t.confirmed & ((t.misses == 0) | self.config.output_coasting)
        boxes = kalman.xyah_to_xywh(t.mean[show, :4])
        if self.config.output == "detection":
            matched = (t.misses[show] == 0)
            boxes[matched] = t.observed[show][matched]
        self.output_classes = t.classes[show]
        return t.ids[show], boxes
