"""Detections simulated from ground truth with a `NoiseModel` (noise_model.py says what each
part means; docs/detections.md how the parts were chosen and fitted).

The gt boxes a detector sees are those that count (trunc(conf) != 0) and those of the model's
distractor classes. Per frame, a box's geometric occlusion is the fraction of its area covered
by the boxes in front of it (bottom edge lower in the image), min(1, sum of pairwise
intersections / area). The random numbers are seeded by (seed, crc32 of the sequence name),
one independent stream per part (misses, box error, scores, scattered false positives,
clutter), so changing one part's parameters leaves the others' draws as they were.
"""

from __future__ import annotations

import zlib

import numpy as np

from roadtrack.datasets.boxes import Boxes
from roadtrack.harness.detection import noise_kernels
from roadtrack.harness.detection.noise_model import (
    BetaScores,
    BoxError,
    IndependentMisses,
    MarkovMisses,
    NoiseModel,
    QuantileScores,
)

VISIBILITY_EDGES = (0.0, 0.25, 0.5, 0.75, 1.0)
# MOT16/17 gt class -> COCO: pedestrian, and the person-like distractors (person on vehicle,
# static person, distractor, reflection) a COCO detector calls person; everything else -1.
MOT_TO_COCO = {1: 1, 2: 1, 7: 1, 8: 1, 12: 1}


def occlusion(xywh: np.ndarray) -> np.ndarray:
    """Per box of one frame: the fraction of its area covered by the boxes in front of it
    (bottom edge lower in the image), min(1, sum of pairwise intersections / area)."""
    x1, y1 = xywh[:, 0], xywh[:, 1]
    x2, y2 = x1 + xywh[:, 2], y1 + xywh[:, 3]
    iw = np.clip(np.minimum(x2[:, None], x2[None]) - np.maximum(x1[:, None], x1[None]), 0, None)
    ih = np.clip(np.minimum(y2[:, None], y2[None]) - np.maximum(y1[:, None], y1[None]), 0, None)
    in_front = y2[None, :] > y2[:, None]  # [i, j]: j is in front of i
    covered = (iw * ih * in_front).sum(axis=1)
    area = np.maximum(xywh[:, 2] * xywh[:, 3], 1e-9)
    return np.minimum(1.0, covered / area)


def frame_occlusion(boxes: Boxes, length: int) -> np.ndarray:
    """`occlusion` of every box, frame by frame."""
    occ = np.zeros(len(boxes))
    offsets = boxes.frame_offsets(length)
    xywh = np.asarray(boxes.xywh, np.float64)
    for f in np.unique(boxes.frame):
        a, b = offsets[f], offsets[f + 1]
        occ[a:b] = occlusion(xywh[a:b])
    return occ


def has_visibility(gt: Boxes) -> bool:
    """Whether the gt carries a visibility column (MOT16/17/20): any value other than 1."""
    return bool(len(gt)) and bool(np.any(gt.vis != 1.0))


def visibility(gt: Boxes, occ: np.ndarray, source: str) -> tuple[np.ndarray, np.ndarray]:
    """(occlusion o, visibility v) as the model's misses and scores see them: annotated
    (v = the gt's column, o = 1 - v), or geometric (o = occ, v = 1 - o)."""
    if source == "annotated" or (source == "auto" and has_visibility(gt)):
        v = np.clip(np.asarray(gt.vis, np.float64), 0.0, 1.0)
        return 1.0 - v, v
    return occ, 1.0 - occ


def map_classes(cls: np.ndarray, mapping: dict[int, int] | None = None) -> np.ndarray:
    """gt classes -> the COCO ids a detector would give (MOT's by default), else -1."""
    out = np.full(len(cls), -1, np.int64)
    for gt_class, coco in (MOT_TO_COCO if mapping is None else mapping).items():
        out[cls == gt_class] = coco
    return out


def miss_features(v: np.ndarray, height: np.ndarray, height_range: tuple[float, float]
                  ) -> np.ndarray:
    """The logistic miss model's features (noise_model.FEATURES)."""
    h = np.clip(height, *height_range)
    hinges = [np.maximum(v - knot, 0.0) for knot in (0.25, 0.5, 0.75)]
    return np.column_stack([np.ones(len(v)), v, *hinges, np.log2(h / 128.0)])


def sigmoid(z: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + np.tanh(0.5 * z))  # exact at both tails, no overflow warnings


def track_order(ids: np.ndarray, frame: np.ndarray, consecutive: bool
                ) -> tuple[np.ndarray, np.ndarray]:
    """(order by track then frame, follows): follows[k] when order[k] continues order[k-1]'s
    track (and, if `consecutive`, in the next frame)."""
    order = np.lexsort((frame, ids))
    t, f = ids[order], frame[order]
    follows = np.zeros(len(order), bool)
    follows[1:] = t[1:] == t[:-1]
    if consecutive:
        follows[1:] &= f[1:] == f[:-1] + 1
    return order, follows


def _chain(misses: MarkovMisses, v: np.ndarray, h: np.ndarray
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """P(detected) at a first frame, after a detection, after a miss."""
    x = miss_features(v, h, misses.height_range)
    return tuple(sigmoid(x @ np.array(c)) for c in (misses.first, misses.stay, misses.recover))


def detected_boxes(model: NoiseModel, rng: np.random.Generator, objects: Boxes,
                   o: np.ndarray, v: np.ndarray, use_numba: bool = True) -> np.ndarray:
    """Which objects the detector finds (bool per object); o, v: occlusion, visibility."""
    misses, h = model.misses, objects.xywh[:, 3]
    u = rng.random(len(objects))
    if isinstance(misses, IndependentMisses):
        p_miss = (misses.base_miss + misses.occlusion_miss * o ** 2
                  + misses.small_miss * (h < misses.small_height))
        return u >= np.clip(p_miss, 0.0, 1.0)
    p_first, p_stay, p_recover = _chain(misses, v, h)
    if model.distractor_misses is not None:
        rows = (np.trunc(objects.conf) == 0) & np.isin(objects.cls, model.distractors)
        for mine, theirs in zip((p_first, p_stay, p_recover),
                                _chain(model.distractor_misses, v[rows], h[rows]), strict=True):
            mine[rows] = theirs
    order, follows = track_order(objects.id, objects.frame, consecutive=True)
    if not use_numba:
        return noise_kernels.markov_detected_numpy(u, order, follows, p_first, p_stay,
                                                   p_recover)
    out = np.zeros(len(u), bool)
    noise_kernels.markov_detected(u, order, follows, p_first, p_stay, p_recover, out)
    return out


def box_scale(box: BoxError, v: np.ndarray, height: np.ndarray) -> np.ndarray:
    """(n, 4) scale of the box error: sigma exp(occlusion_scale (1 - v) + height_scale
    log2(h/128)), the log height clipped to [-3, 3]."""
    log_h = np.clip(np.log2(np.maximum(height, 1e-9) / 128.0), -3.0, 3.0)
    return np.array(box.sigma) * np.exp(np.outer(1.0 - v, box.occlusion_scale)
                                        + np.outer(log_h, box.height_scale))


def box_errors(model: NoiseModel, rng: np.random.Generator, found: Boxes, v: np.ndarray,
               use_numba: bool = True) -> np.ndarray:
    """The detected boxes: gt + (bias + s e) * (w, h, w, h), e the per-track AR(1)."""
    xywh = np.asarray(found.xywh, np.float64).copy()
    eps = rng.normal(0.0, 1.0, xywh.shape)
    rho = np.array(model.box.rho)
    if rho.any():
        order, follows = track_order(found.id, found.frame, consecutive=False)
        if use_numba:
            e = np.zeros_like(eps)
            noise_kernels.ar1_errors(eps, order, follows, found.frame, rho, e)
        else:
            e = noise_kernels.ar1_errors_numpy(eps, order, follows, found.frame, rho)
    else:
        e = eps
    size = np.column_stack([xywh[:, 2], xywh[:, 3], xywh[:, 2], xywh[:, 3]])
    box = model.box
    sigma = np.array(box.sigma)
    constant = not any(box.occlusion_scale) and not any(box.height_scale)
    if box.bias == (0.0,) * 4 and constant and np.all(sigma == sigma[0]):
        xywh += e * sigma[0] * size  # the original model's arithmetic, bit for bit
    else:
        xywh += (np.array(box.bias) + e * box_scale(box, v, xywh[:, 3])) * size
    xywh[:, 2:] = np.maximum(xywh[:, 2:], 1.0)
    return xywh


def visibility_bins(v: np.ndarray) -> np.ndarray:
    return np.clip(np.digitize(v, VISIBILITY_EDGES[1:-1]), 0, len(VISIBILITY_EDGES) - 2)


def quantile_draw(u: np.ndarray, quantiles: tuple[float, ...]) -> np.ndarray:
    """Inverse-CDF draws from quantiles at evenly spaced probabilities 0..1."""
    return np.interp(u, np.linspace(0.0, 1.0, len(quantiles)), quantiles)


def true_scores(model: NoiseModel, rng: np.random.Generator, o: np.ndarray,
                v: np.ndarray) -> np.ndarray:
    scores = model.scores
    if isinstance(scores, BetaScores):
        return rng.beta(scores.tp_a, scores.tp_b, len(v)) * (1.0 - scores.occlusion_score * o)
    u, bins, out = rng.random(len(v)), visibility_bins(v), np.zeros(len(v))
    for b, quantiles in enumerate(scores.tp):
        out[bins == b] = quantile_draw(u[bins == b], quantiles)
    return out


def false_scores(model: NoiseModel, rng: np.random.Generator, k: int) -> np.ndarray:
    scores = model.scores
    if isinstance(scores, BetaScores):
        return rng.beta(scores.fp_a, scores.fp_b, k)
    assert isinstance(scores, QuantileScores)
    return quantile_draw(rng.random(k), scores.fp)


def frame_span(objects: Boxes, width: int, height: int) -> tuple[np.ndarray, bool]:
    """The frame's (width, height) if known, else the gt's extent (640 x 480 without gt)."""
    if width and height and width > 0 and height > 0:
        return np.array([width, height], np.float64), True
    if len(objects):
        return np.maximum((objects.xywh[:, :2] + objects.xywh[:, 2:4]).max(axis=0), 1.0), False
    return np.array([640.0, 480.0]), False


def scattered_false_positives(per_frame: float, rng: np.random.Generator, objects: Boxes,
                              length: int, width: int, height: int,
                              classes: dict[int, int] | None = None
                              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(frames, xywh, classes) of the one-frame false positives."""
    counts = rng.poisson(per_frame, length) if length else np.zeros(0, np.int64)
    frames = np.repeat(np.arange(1, length + 1), counts).astype(np.int64)
    k, n = len(frames), len(objects)
    if k == 0:
        return frames, np.zeros((0, 4)), np.zeros(0, np.int64)
    span, known = frame_span(objects, width, height)
    offsets = objects.frame_offsets(length)
    first, count = offsets[frames], offsets[frames + 1] - offsets[frames]
    has_gt = count > 0
    pick = rng.random((k, 2))
    angle = rng.uniform(0.0, 2 * np.pi, k)
    distance = rng.uniform(1.0, 3.0, k)
    uniform = rng.random((k, 2)) * span
    if n:
        # Size and class from a random gt box of the frame (else of the sequence), position
        # near another random gt box of the frame (else uniform).
        source = np.where(has_gt, first + (pick[:, 0] * count).astype(np.int64),
                          (pick[:, 0] * n).astype(np.int64))
        source = np.minimum(source, n - 1)
        anchor = np.minimum(first + (pick[:, 1] * count).astype(np.int64), n - 1)
        wh = objects.xywh[source, 2:4].astype(np.float64)
        cls = map_classes(objects.cls[source], classes)
        anchor_wh = objects.xywh[anchor, 2:4]
        shift = np.column_stack([np.cos(angle), np.sin(angle)]) * distance[:, None] * anchor_wh
        near = objects.xywh[anchor, :2] + anchor_wh / 2 + shift
        centre = np.where(has_gt[:, None], near, uniform)
    else:
        wh = np.tile(span / [20.0, 10.0], (k, 1))
        cls = np.full(k, -1, np.int64)
        centre = uniform
    xy = centre - wh / 2
    if known:
        xy = np.clip(xy, 0.0, np.maximum(span - wh, 0.0))
    return frames, np.column_stack([xy, wh]), cls


def clutter_boxes(model: NoiseModel, rng: np.random.Generator, objects: Boxes, length: int,
                  width: int, height: int, classes: dict[int, int] | None = None
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(frames, xywh, classes) of the recurring false objects (see `Clutter`)."""
    c = model.clutter
    empty = np.zeros(0, np.int64), np.zeros((0, 4)), np.zeros(0, np.int64)
    if c is None or not length:
        return empty
    offsets = objects.frame_offsets(length)
    count = offsets[2:] - offsets[1:-1]  # agents a frame, frames 1..length
    on_background = rng.poisson(c.births, length)
    on_agents = rng.poisson(c.agent_births * count)
    frames_1 = np.arange(1, length + 1)
    start = np.concatenate([np.repeat(frames_1, on_background),
                            np.repeat(frames_1, on_agents)]).astype(np.int64)
    background = np.arange(len(start)) < on_background.sum()
    k, n = len(start), len(objects)
    if k == 0:
        return empty
    single = rng.random(k) < c.single
    extra = rng.geometric(1.0 / (1.0 + c.extra_life), k) - 1
    life = np.where(single, 1, 2 + extra).astype(np.int64)
    here = offsets[start + 1] - offsets[start]
    anchor = np.minimum(offsets[start] + (rng.random(k) * here).astype(np.int64),
                        max(n - 1, 0))
    # N(mean, cov) as mean + L z: the Cholesky factor of cov (plus 1e-12 I, so a singular or
    # zero cov, e.g. unfitted, still factors), the same numbers on every LAPACK
    factor = np.linalg.cholesky(np.array(c.offset_cov).reshape(4, 4) + 1e-12 * np.eye(4))
    offset = np.array(c.offset_mean) + rng.standard_normal((k, 4)) @ factor.T
    span, known = frame_span(objects, width, height)
    source = (rng.random(k) * n).astype(np.int64) if n else np.zeros(k, np.int64)
    spot = rng.random((k, 2)) * span

    # Expand each false object over its life; one riding an agent ends when the agent leaves.
    which = np.repeat(np.arange(k), life)
    step = np.arange(len(which)) - np.repeat(np.cumsum(life) - life, life)
    frames = start[which] + step
    alive = frames <= length
    if n:
        key = objects.id * (length + 2) + objects.frame
        sorted_keys = np.argsort(key, kind="stable")
        wanted = objects.id[anchor[which]] * (length + 2) + np.minimum(frames, length + 1)
        at = np.searchsorted(key[sorted_keys], wanted)
        at = np.minimum(at, n - 1)
        ride = sorted_keys[at]
        present = key[ride] == wanted
    else:
        ride = np.zeros(len(which), np.int64)
        present = np.zeros(len(which), bool)
    alive &= background[which] | present
    lost = np.cumsum(~alive)  # a life ends at its first absent frame
    before = np.concatenate([[0], lost])[np.cumsum(life) - life][which]
    keep = lost - before == 0
    which, frames, ride = which[keep], frames[keep], ride[keep]

    if n:
        agent = objects.xywh[ride].astype(np.float64)
        wh = agent[:, 2:4] * np.exp(offset[which, 2:4])
        centre = agent[:, :2] + agent[:, 2:4] * (0.5 + offset[which, :2])
        src_wh = objects.xywh[source[which], 2:4].astype(np.float64)
        bg = background[which]
        wh = np.where(bg[:, None], src_wh, wh)
        centre = np.where(bg[:, None], spot[which], centre)
        cls = map_classes(np.where(bg, objects.cls[source[which]], objects.cls[ride]), classes)
    else:
        wh = np.tile(span / [20.0, 10.0], (len(which), 1))
        centre = spot[which]
        cls = np.full(len(which), -1, np.int64)
    jitter = rng.normal(0.0, 1.0, (len(which), 4)) * np.array(model.box.sigma)
    wh = np.maximum(wh * (1.0 + jitter[:, 2:]), 1.0)
    xy = centre - wh / 2 + jitter[:, :2] * wh
    if known:
        xy = np.clip(xy, 0.0, np.maximum(span - wh, 0.0))
    return frames.astype(np.int64), np.column_stack([xy, wh]), cls


def seen_objects(gt: Boxes, model: NoiseModel) -> Boxes:
    """The gt boxes a detector sees: those that count, and the model's distractor classes."""
    seen = np.trunc(gt.conf) != 0
    if model.distractors:
        seen |= np.isin(gt.cls, model.distractors)
    return gt.select(seen)


def simulate(model: NoiseModel, gt: Boxes, name: str, seed: int, length: int, width: int = 0,
             height: int = 0, classes: dict[int, int] | None = None,
             use_numba: bool = True) -> Boxes:
    """Detections for gt boxes of frames 1..length in a width x height frame (0: unknown),
    listed by frame, then by descending score."""
    streams = np.random.SeedSequence([seed, zlib.crc32(name.encode())]).spawn(5)
    miss_rng, box_rng, score_rng, fp_rng, clutter_rng = (np.random.default_rng(s)
                                                          for s in streams)
    objects = seen_objects(gt, model)
    occ = frame_occlusion(objects, length)
    o, v = visibility(objects, occ, model.visibility)

    kept = detected_boxes(model, miss_rng, objects, o, v, use_numba)
    found = objects.select(kept)
    tp = box_errors(model, box_rng, found, v[kept], use_numba)
    tp_scores = true_scores(model, score_rng, o[kept], v[kept])

    fp_frames, fp_xywh, fp_cls = scattered_false_positives(
        model.false_positives.per_frame, fp_rng, objects, length, width, height, classes)
    fp_scores = false_scores(model, score_rng, len(fp_frames))
    cl_frames, cl_xywh, cl_cls = clutter_boxes(model, clutter_rng, objects, length, width,
                                               height, classes)
    cl_scores = false_scores(model, clutter_rng, len(cl_frames))

    frames = np.concatenate([found.frame, fp_frames, cl_frames]).astype(np.int64)
    scores = np.concatenate([tp_scores, fp_scores, cl_scores])
    order = np.lexsort((-scores, frames))
    return Boxes(
        frame=frames[order], id=np.full(len(frames), -1, np.int64),
        xywh=np.vstack([tp, fp_xywh, cl_xywh])[order], conf=scores[order],
        cls=np.concatenate([map_classes(found.cls, classes), fp_cls, cl_cls])[order],
    )
