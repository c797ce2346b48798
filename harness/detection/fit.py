"""Fit the temporal detection-error model (noise_model.py) to a real detector's detections.

Input: sequences with gt and that detector's detections (already filtered by score). Per
sequence, detections are matched to the scored gt boxes ("agents") by statistics.match_frames
(Hungarian, IoU >= 0.5); what is left is matched to the distractor gt boxes (MOT17's person-
like classes); what is left after that is clutter. Then, pooled over the sequences:

- misses: three logistic regressions of "detected" on the features (1, v, v^2, log2(h/128)):
  a track's first frame (or first after a gap in its gt), the frame after a detection, the
  frame after a miss. The state is observed (matched or not), so this is the exact maximum
  likelihood of the Markov chain; Newton's method with a weak ridge (1e-3 on the slopes, so
  that a sample without misses still converges), standard errors from the inverse Hessian.
  The distractors (MOT17's person-like ignored classes) get their own three, fitted the same
  way on the detections matched to them.
- box: per component of (dx/w, dy/h, dw/w, dh/h) over the matched pairs, bias = median; the
  scale's log is linear in (1 - v) and log2(h/128): least squares of log|e - bias| on them,
  the intercept shifted by E log|N(0, 1)| = -0.635 (robust: real errors have tails twice a
  Gaussian's, which the clutter's offset boxes carry instead); rho = lag-1 correlation of the
  standardised errors (clipped to +-4) of one track in consecutive frames. Standard errors:
  least squares', and for rho sqrt((1 - rho^2) / pairs).
- clutter: clutter boxes are linked frame to frame (Hungarian, IoU >= 0.5) into chains.
  A chain whose first box overlaps a gt box rides on the one it overlaps most: agent_births =
  those chains / agent-frames, their offsets in that box's units give offset_mean and
  offset_cov (sample moments); births = the other chains / frames. single = share of chains of
  one frame; extra_life = mean(length - 2) of the others (the maximum-likelihood geometric).
- scores: 21 quantiles of the matched detections' scores per visibility bin (a bin with fewer
  than 20 takes the pooled quantiles) and of the clutter's scores.

`visibility` is "auto" (annotated where the gt has it); `distractors` the benchmark's.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linear_sum_assignment

from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.rules import EvalRules
from roadtrack.harness.detection.noise_model import (
    FEATURES,
    BoxError,
    Clutter,
    MarkovMisses,
    NoiseModel,
    QuantileScores,
    ScatteredFalsePositives,
)
from roadtrack.harness.detection.simulate import (
    box_scale,
    frame_occlusion,
    miss_features,
    track_order,
    visibility,
    visibility_bins,
)
from roadtrack.harness.detection.statistics import match_frames
from roadtrack.harness.scoring.evaldata import scored_gt
from roadtrack.harness.scoring.similarity import box_iou_pairs

QUANTILES = 21
LOG_ABS_NORMAL = 0.6351814227  # -E log|Z|, Z ~ N(0, 1): (euler_gamma + log 2) / 2
MIN_BIN = 20
RIDGE = 1e-3


@dataclass(frozen=True)
class FitInput:
    """One sequence: its gt, the real detections (filtered as the tracker will see them), its
    length and the benchmark's evaluation rules."""

    name: str
    gt: Boxes
    detections: Boxes
    length: int
    rules: EvalRules


def logistic_fit(x: np.ndarray, y: np.ndarray, ridge: float = RIDGE, iterations: int = 100
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Maximum-likelihood logistic regression by Newton's method: (coefficients, their
    standard errors). The first column is the intercept, which the ridge leaves alone."""
    k = x.shape[1]
    penalty = np.full(k, ridge)
    penalty[0] = 0.0
    beta = np.zeros(k)
    hessian = np.eye(k)
    for _ in range(iterations):
        p = 0.5 * (1.0 + np.tanh(0.5 * (x @ beta)))
        w = p * (1.0 - p)
        hessian = x.T @ (x * w[:, None]) + np.diag(penalty)
        gradient = x.T @ (y - p) - penalty * beta
        step = np.linalg.solve(hessian, gradient)
        beta = beta + step
        if np.max(np.abs(step)) < 1e-10:
            break
    return beta, np.sqrt(np.diag(np.linalg.inv(hessian)))


def _pair_iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(len(a), len(b)) IoU of two box sets of one frame."""
    if not len(a) or not len(b):
        return np.zeros((len(a), len(b)))
    i, j = np.meshgrid(np.arange(len(a)), np.arange(len(b)), indexing="ij")
    return box_iou_pairs(a[i.ravel()], b[j.ravel()]).reshape(len(a), len(b))


def link_chains(boxes: Boxes, length: int, min_iou: float = 0.5) -> np.ndarray:
    """A chain id per box: boxes of consecutive frames linked one to one (Hungarian on IoU,
    pairs >= min_iou), as a tracker would link recurring false positives."""
    offsets = boxes.frame_offsets(length)
    successor = np.full(len(boxes), -1)
    has_predecessor = np.zeros(len(boxes), bool)
    for f in range(1, length):
        a, b, c = offsets[f], offsets[f + 1], offsets[f + 2]
        if b == a or c == b:
            continue
        iou = _pair_iou(boxes.xywh[a:b], boxes.xywh[b:c])
        rows, cols = linear_sum_assignment(iou, maximize=True)
        ok = iou[rows, cols] >= min_iou
        successor[a + rows[ok]] = b + cols[ok]
        has_predecessor[b + cols[ok]] = True
    chain = np.full(len(boxes), -1)
    for n, start in enumerate(np.flatnonzero(~has_predecessor)):
        k = start
        while k >= 0:
            chain[k] = n
            k = successor[k]
    return chain


def transitions(boxes: Boxes, detected: np.ndarray) -> np.ndarray:
    """Per box: 0 a track's first frame (or first after a gap), 1 after a detection, 2 after a
    miss: which of the chain's three regressions it belongs to."""
    order, follows = track_order(boxes.id, boxes.frame, consecutive=True)
    kind = np.zeros(len(boxes), np.int64)
    before = detected[order][:-1]
    kind[order[1:]] = np.where(follows[1:], np.where(before, 1, 2), 0)
    return kind


def fit_chain(x: np.ndarray, y: np.ndarray, kind: np.ndarray, what: str
              ) -> tuple[dict, dict, dict]:
    """Coefficients, standard errors and counts of the first/stay/recover regressions."""
    coefficients, errors, counts = {}, {}, {}
    for k, name in enumerate(("first", "stay", "recover")):
        rows = kind == k
        if rows.sum() < len(FEATURES):
            raise ValueError(f"fit: too few {what} '{name}' transitions ({int(rows.sum())}) "
                             "to fit")
        beta, se = logistic_fit(x[rows], y[rows])
        coefficients[name], errors[name] = [float(b) for b in beta], [float(s) for s in se]
        counts[name] = {"samples": int(rows.sum()), "detected": int(y[rows].sum())}
    return coefficients, errors, counts


@dataclass
class _Pooled:
    """What the fit pools over sequences (lists of per-sequence arrays)."""

    v: list = field(default_factory=list)
    heights: list = field(default_factory=list)
    detected: list = field(default_factory=list)
    kind: list = field(default_factory=list)
    errors: list = field(default_factory=list)
    error_v: list = field(default_factory=list)
    error_h: list = field(default_factory=list)
    error_pairs: list = field(default_factory=list)
    tp_scores: list = field(default_factory=list)
    tp_bins: list = field(default_factory=list)
    distractors: list = field(default_factory=list)  # (v, h, detected, kind)
    chain_lengths: list = field(default_factory=list)
    chain_offsets: list = field(default_factory=list)
    chain_background: list = field(default_factory=list)
    clutter_scores: list = field(default_factory=list)
    frames: int = 0
    agent_frames: int = 0


def _sequence(data: FitInput, pooled: _Pooled, distractors: tuple[int, ...]) -> None:
    gt, det, length = data.gt, data.detections, data.length
    seen = (np.trunc(gt.conf) != 0) | np.isin(gt.cls, distractors)
    objects = gt.select(seen)
    is_agent = scored_gt(objects, data.rules)
    _, v_all = visibility(objects, frame_occlusion(objects, length), "auto")
    agents, v = objects.select(is_agent), v_all[is_agent]
    gi, di, _ = match_frames(agents, det, length)
    matched = np.zeros(len(agents), bool)
    matched[gi] = True
    pooled.v.append(v)
    pooled.heights.append(agents.xywh[:, 3])
    pooled.detected.append(matched)
    pooled.kind.append(transitions(agents, matched))

    # box error, and its lag-1 pairs within a track
    g, d = agents.xywh[gi], det.xywh[di]
    size = np.column_stack([g[:, 2], g[:, 3], g[:, 2], g[:, 3]])
    base = sum(len(e) for e in pooled.errors)
    pooled.errors.append((d - g) / size)
    pooled.error_v.append(v[gi])
    pooled.error_h.append(g[:, 3])
    order, follows = track_order(agents.id[gi], agents.frame[gi], consecutive=True)
    pairs = np.flatnonzero(follows)
    pooled.error_pairs.append(np.column_stack([order[pairs - 1], order[pairs]]) + base)
    pooled.tp_scores.append(det.conf[di])
    pooled.tp_bins.append(visibility_bins(v[gi]))

    # the distractors' own chain, then clutter: what matches neither
    rest = np.ones(len(det), bool)
    rest[di] = False
    is_other = ~is_agent & np.isin(objects.cls, distractors)
    others, left = objects.select(is_other), det.select(rest)
    oi, dj, _ = match_frames(others, left, length)
    seen_other = np.zeros(len(others), bool)
    seen_other[oi] = True
    pooled.distractors.append((v_all[is_other], others.xywh[:, 3], seen_other,
                               transitions(others, seen_other)))
    clutter_mask = np.ones(len(left), bool)
    clutter_mask[dj] = False
    clutter = left.select(clutter_mask)
    pooled.clutter_scores.append(clutter.conf)
    pooled.frames += length
    pooled.agent_frames += len(objects)
    if not len(clutter):
        return
    chain = link_chains(clutter, length)
    pooled.chain_lengths.append(np.bincount(chain))
    off = objects.frame_offsets(length)
    for k in np.unique(chain, return_index=True)[1]:
        f = clutter.frame[k]
        here = objects.xywh[off[f]:off[f + 1]]
        iou = _pair_iou(clutter.xywh[k:k + 1], here)[0]
        if not len(iou) or iou.max() <= 0:
            pooled.chain_background.append(True)
            continue
        pooled.chain_background.append(False)
        a, c = here[int(np.argmax(iou))], clutter.xywh[k]
        pooled.chain_offsets.append([
            (c[0] + c[2] / 2 - a[0]) / a[2] - 0.5, (c[1] + c[3] / 2 - a[1]) / a[3] - 0.5,
            np.log(c[2] / a[2]), np.log(c[3] / a[3]),
        ])


def _fit_box(e: np.ndarray, v: np.ndarray, h: np.ndarray, pairs: np.ndarray
             ) -> tuple[BoxError, dict]:
    """BoxError and its standard errors from matched errors (n, 4), their visibility and
    height, and the (earlier, later) index pairs of one track in consecutive frames."""
    if len(e) < 4:
        raise ValueError("fit: fewer than 4 matched detections; nothing to fit boxes on")
    bias = np.median(e, axis=0)
    log_h = np.clip(np.log2(np.maximum(h, 1e-9) / 128.0), -3.0, 3.0)
    x = np.column_stack([np.ones(len(e)), 1.0 - v, log_h])
    y = np.log(np.maximum(np.abs(e - bias), 1e-12))
    coef, *_ = np.linalg.lstsq(x, y, rcond=None)  # (3, 4)
    residual = y - x @ coef
    cov = np.linalg.pinv(x.T @ x)  # pinv: a constant v or h (collinear columns) still goes
    coef_se = np.sqrt(np.outer(np.diag(cov), (residual ** 2).sum(0) / max(len(e) - 3, 1)))
    sigma = np.exp(coef[0] + LOG_ABS_NORMAL)
    box = BoxError(tuple(bias), tuple(sigma), (0.0,) * 4, tuple(coef[1]), tuple(coef[2]))
    rho = np.zeros(4)
    if len(pairs):
        scale = box_scale(box, v, h)
        z = np.clip((e - bias) / scale, -4, 4)
        a, b = z[pairs[:, 0]], z[pairs[:, 1]]
        rho = np.clip((a * b).sum(0) / np.sqrt((a * a).sum(0) * (b * b).sum(0)), 0.0, 0.999)
    box = BoxError(box.bias, box.sigma, tuple(rho), box.occlusion_scale, box.height_scale)
    se = {"bias": [float(s) for s in 1.2533 * sigma / np.sqrt(len(e))],  # a median's
          "sigma": [float(s) for s in sigma * coef_se[0]],
          "occlusion_scale": [float(s) for s in coef_se[1]],
          "height_scale": [float(s) for s in coef_se[2]],
          "rho": [float(np.sqrt((1 - r * r) / max(len(pairs), 1))) for r in rho]}
    return box, se


def _quantiles(values: np.ndarray) -> list[float]:
    return [float(q) for q in np.quantile(values, np.linspace(0.0, 1.0, QUANTILES))]


def fit_model(inputs: list[FitInput]) -> tuple[NoiseModel, dict, dict]:
    """(model, standard errors, fit summary) from the pooled sequences."""
    if not inputs:
        raise ValueError("fit needs at least one sequence with gt and detections")
    distractors = tuple(sorted({c for i in inputs for c in i.rules.distractor_classes}))
    pooled = _Pooled()
    for data in inputs:
        _sequence(data, pooled, distractors)

    heights = np.concatenate(pooled.heights)
    if not len(heights):
        raise ValueError("fit: the sequences have no scored gt boxes")
    height_range = (float(max(heights.min(), 1.0)), float(heights.max()))
    x = miss_features(np.concatenate(pooled.v), heights, height_range)
    y = np.concatenate(pooled.detected).astype(np.float64)
    coefficients, errors, counts = fit_chain(x, y, np.concatenate(pooled.kind), "agent")
    misses = MarkovMisses(coefficients["first"], coefficients["stay"], coefficients["recover"],
                          height_range)
    distractor_misses, distractor_errors, distractor_counts = None, None, None
    d_kind = np.concatenate([d[3] for d in pooled.distractors])
    if distractors and len(d_kind) and min(np.bincount(d_kind, minlength=3)) >= len(FEATURES):
        d_v = np.concatenate([d[0] for d in pooled.distractors])
        d_x = miss_features(d_v, np.concatenate([d[1] for d in pooled.distractors]),
                            height_range)
        d_y = np.concatenate([d[2] for d in pooled.distractors]).astype(np.float64)
        d_coef, distractor_errors, distractor_counts = fit_chain(d_x, d_y, d_kind, "distractor")
        distractor_misses = MarkovMisses(d_coef["first"], d_coef["stay"], d_coef["recover"],
                                         height_range)

    pairs = np.concatenate(pooled.error_pairs)
    box, box_se = _fit_box(np.concatenate(pooled.errors), np.concatenate(pooled.error_v),
                           np.concatenate(pooled.error_h), pairs)

    lengths = np.concatenate(pooled.chain_lengths) if pooled.chain_lengths else np.zeros(0, int)
    n_chains = len(lengths)
    longer = lengths[lengths >= 2] - 2
    offsets = np.array(pooled.chain_offsets).reshape(-1, 4)
    background = np.array(pooled.chain_background, bool)
    cov = np.cov(offsets.T) if len(offsets) >= 2 else np.zeros((4, 4))
    n_riding = int((~background).sum())
    clutter = Clutter(
        births=float(background.sum()) / pooled.frames,
        agent_births=n_riding / max(pooled.agent_frames, 1),
        single=float(np.mean(lengths == 1)) if n_chains else 1.0,
        extra_life=float(longer.mean()) if len(longer) else 0.0,
        offset_mean=tuple(offsets.mean(0)) if len(offsets) else (0.0,) * 4,
        offset_cov=tuple(np.asarray(cov).ravel()),
    )

    tp = np.concatenate(pooled.tp_scores)
    bins = np.concatenate(pooled.tp_bins)
    pooled_q = _quantiles(tp)
    tp_q = [_quantiles(tp[bins == b]) if (bins == b).sum() >= MIN_BIN else pooled_q
            for b in range(4)]
    fp = np.concatenate(pooled.clutter_scores)
    scores = QuantileScores(tuple(tp_q), _quantiles(fp) if len(fp) else pooled_q)

    model = NoiseModel(misses, box, ScatteredFalsePositives(0.0), scores, clutter,
                       visibility="auto", distractors=distractors,
                       distractor_misses=distractor_misses)

    def binomial(p: float, n: int) -> float | None:
        return float(np.sqrt(p * (1 - p) / n)) if n else None

    uncertainty = {
        "misses": errors,
        **({"distractor_misses": distractor_errors} if distractor_errors else {}),
        "box": box_se,
        "clutter": {
            "births": float(np.sqrt(background.sum()) / pooled.frames),
            "agent_births": float(np.sqrt(n_riding) / max(pooled.agent_frames, 1)),
            "single": binomial(clutter.single, n_chains),
            "extra_life": float(longer.std(ddof=1) / np.sqrt(len(longer)))
            if len(longer) > 1 else None,
        },
    }
    summary = {
        "sequences": [i.name for i in inputs], "frames": pooled.frames,
        "gt_boxes": int(len(y)), "matched": int(y.sum()), "transitions": counts,
        **({"distractor_transitions": distractor_counts} if distractor_counts else {}),
        "box_pairs": int(len(pairs)), "clutter_boxes": int(len(fp)),
        "clutter_chains": int(n_chains),
        "score_samples_by_visibility": [int((bins == b).sum()) for b in range(4)],
    }
    return model, uncertainty, summary


def fit_input(seq, detections: Boxes, min_score: float | None) -> FitInput:
    """A sequence and a real detector's detections on it (kept when scoring >= min_score)."""
    from roadtrack.datasets.rules import rules_for

    if seq.gt is None:
        raise ValueError(f"{seq.name}: fitting needs ground truth, and this sequence has none")
    if min_score is not None:
        detections = detections.select(detections.conf >= min_score)
    length = max(int(seq.info.length or 0), int(seq.gt.frame.max(initial=0)),
                 int(detections.frame.max(initial=0)))
    return FitInput(seq.name, seq.gt, detections, length, rules_for(seq.benchmark))
