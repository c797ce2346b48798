"""`harness bench --prediction`: how well a motion model predicts, with no tracker in the way.

From ground truth only. At each origin frame t (every `stride`-th frame) the scene is every
agent with a gt box at t and t - 1; its state is the gt centre and size at t and the velocity
of the last two gt steps (c_t - c_{t-1}, px/frame). All agents of the scene are predicted
jointly (interactions are in play) and rolled out closed loop: each step feeds the model its
own predicted positions and velocities back (sizes stay those at t). A model with memory
(`initial_carry()` is not None: SimCAI's intent counters) first sees the `history` true frames
before t, so its carry is built on the real past. The error at horizon k is the distance from
the predicted centre to the gt centre at t + k, in px and in gt box heights at t + k (an
agent's own scale: 10 px is a lot for a far pedestrian, little for a near bus), over the scene
agents that still have a gt box at t + k (FDE-style: the error at k, not averaged over 1..k).

Every model sees the very same origins, scenes and samples, so ratios to constvel are paired.
Each sample is also classified, independently of any model, by
  * agent type (the tracker's rule: the gt class mapped as a detector would give it, else the
    box geometry rule; a track's most frequent type),
  * local density: other scene agents within `DENSITY_RADIUS` of the agent's own box heights,
  * interacting vs free: "interacting" when some neighbour, both moving with their velocities
    at t, is closing in now and comes within one box height (the pair's mean) of it within the
    horizon; "free" otherwise.

Gt rows with conf 0 (not to be considered: MOT's distractors and non-pedestrian classes, synth's
barely visible agents) are no agents here.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.sequence import Sequence as DataSequence
from roadtrack.trackers.agents import AGENT_TYPES, AgentType, agent_types
from roadtrack.trackers.motion.base import MotionModel, MotionState

BASELINE = "constvel"
# The velocity baselines every model is compared with: the filter's (two-step) velocity, and
# the least-squares velocity over the same history a model with memory may use.
BASELINES = (BASELINE, "constvel-fit")
DEFAULT_HORIZONS = (1, 5, 10, 30)
DEFAULT_HISTORY = 15  # true frames a model with memory sees before each origin
DEFAULT_STRIDE = 10  # frames between origins (consecutive origins' rollouts are near copies)
DENSITY_RADIUS = 3.0  # box heights of the agent: "neighbours" for the density breakdown
DENSITY_BINS = ((0, 0, "0"), (1, 2, "1-2"), (3, 5, "3-5"), (6, None, "6+"))
CLUSTER_FRAMES = 60  # origins within one block of frames count as one sample for the SE


@dataclass(frozen=True)
class GtTracks:
    """One sequence's gt as dense arrays indexed [frame, track] (frame 0 unused, NaN absent)."""

    name: str
    ids: np.ndarray  # (m,) int64 gt ids
    centres: np.ndarray  # (length + 1, m, 2) px
    sizes: np.ndarray  # (length + 1, m, 2) w, h px
    types: np.ndarray  # (m,) int64 AgentType

    @property
    def length(self) -> int:
        return self.centres.shape[0] - 1

    def present(self, frame: int) -> np.ndarray:
        return ~np.isnan(self.centres[frame, :, 0])


def gt_tracks(name: str, gt: Boxes, length: int, coco_classes: np.ndarray,
              agent_of: dict[int, AgentType] | None = None) -> GtTracks:
    """Dense trajectories of the considered gt boxes (conf != 0). `coco_classes`, aligned with
    `gt`, is what a detector would report for each box (-1: none): the agent type comes from it
    as in tracking (`trackers.agents.agent_types`, through `agent_of`: COCO ids if None)."""
    keep = (gt.conf != 0) & (gt.frame >= 1) & (gt.frame <= length)
    frame, ids, xywh = gt.frame[keep], gt.id[keep], gt.xywh[keep]
    unique, column = np.unique(ids, return_inverse=True)
    m = len(unique)
    centres = np.full((length + 1, m, 2), np.nan)
    sizes = np.full((length + 1, m, 2), np.nan)
    centres[frame, column] = xywh[:, :2] + xywh[:, 2:] / 2
    sizes[frame, column] = xywh[:, 2:]
    row_types = agent_types(np.asarray(coco_classes)[keep], xywh, mapping=agent_of)
    counts = np.zeros((m, len(AGENT_TYPES)), np.int64)
    np.add.at(counts, (column, row_types), 1)
    return GtTracks(name, unique.astype(np.int64), centres, sizes,
                    np.argmax(counts, axis=1).astype(np.int64))  # ties: the smaller type id


def sequence_tracks(seq: DataSequence) -> GtTracks:
    """A loaded sequence's gt as `GtTracks`, agent types from the classes as the simulated
    detector passes them to the tracker (the dataset's class map; without one, none: the box
    rule); a sequence without gt is an error."""
    if seq.gt is None:
        raise ValueError(f"{seq.name}: no gt, and the prediction benchmark needs gt")
    if seq.classes is None:
        return gt_tracks(seq.name, seq.gt, seq.info.length, np.full(len(seq.gt), -1))
    return gt_tracks(seq.name, seq.gt, seq.info.length, seq.gt.cls, seq.classes.agent_of())


@dataclass(frozen=True)
class Plan:
    """The origins, scenes and samples every model is scored on (model independent)."""

    sequence: np.ndarray  # (o,) index into the tracks list
    origin: np.ndarray  # (o,) frame t
    scenes: list[np.ndarray]  # per origin: the track columns in the scene, ascending
    horizons: tuple[int, ...]
    history: int
    context: dict[int, dict[str, np.ndarray]]  # per horizon: per-sample columns (see below)


def plan(tracks: Sequence[GtTracks], horizons: Iterable[int] = DEFAULT_HORIZONS,
         history: int = DEFAULT_HISTORY, stride: int = DEFAULT_STRIDE) -> Plan:
    """Origins t = 2 + history, every `stride` frames, while t + 1 is a frame; per horizon the
    samples are (origin, scene agent) pairs with a gt box at t + k."""
    horizons = tuple(sorted({int(k) for k in horizons}))
    if not horizons or horizons[0] < 1:
        raise ValueError(f"horizons must be whole numbers >= 1, got {horizons}")
    if history < 0 or stride < 1:
        raise ValueError(f"history must be >= 0 and stride >= 1, got {history}, {stride}")
    seq_idx, origins, scenes = [], [], []
    for s, tr in enumerate(tracks):
        for t in range(2 + history, tr.length, stride):
            scene = np.flatnonzero(tr.present(t) & tr.present(t - 1))
            if len(scene):
                seq_idx.append(s)
                origins.append(t)
                scenes.append(scene)
    context = {k: _context(tracks, seq_idx, origins, scenes, k) for k in horizons}
    return Plan(np.asarray(seq_idx, np.int64), np.asarray(origins, np.int64), scenes, horizons,
                int(history), context)


def _context(tracks: Sequence[GtTracks], seq_idx: list[int], origins: list[int],
             scenes: list[np.ndarray], k: int) -> dict[str, np.ndarray]:
    """Per sample at horizon k: origin number, sequence, track column, type, density, whether
    interacting, and the gt centre and height at t + k."""
    cols: dict[str, list[np.ndarray]] = {key: [] for key in (
        "origin", "sequence", "track", "type", "density", "interacting", "gt", "height")}
    for o, (s, t, scene) in enumerate(zip(seq_idx, origins, scenes, strict=True)):
        tr = tracks[s]
        if t + k > tr.length:
            continue
        p, h = tr.centres[t, scene], tr.sizes[t, scene, 1]
        v = p - tr.centres[t - 1, scene]
        d = p[None, :, :] - p[:, None, :]  # d[a, b] = p_b - p_a
        dist = np.hypot(d[..., 0], d[..., 1])
        np.fill_diagonal(dist, np.inf)
        density = (dist < DENSITY_RADIUS * h[:, None]).sum(axis=1)
        dv = v[None, :, :] - v[:, None, :]
        closing = (d * dv).sum(axis=-1)
        speed2 = (dv * dv).sum(axis=-1)
        when = np.clip(-closing / np.where(speed2 > 0, speed2, 1.0), 0.0, k)
        nearest = d + when[..., None] * dv
        reach = np.hypot(nearest[..., 0], nearest[..., 1])
        pair_h = (h[:, None] + h[None, :]) / 2
        interacting = ((closing < 0) & (reach < pair_h)).any(axis=1)
        there = tr.present(t + k)[scene]
        rows = np.flatnonzero(there)
        cols["origin"].append(np.full(len(rows), o))
        cols["sequence"].append(np.full(len(rows), s))
        cols["track"].append(scene[rows])
        cols["type"].append(tr.types[scene[rows]])
        cols["density"].append(density[rows])
        cols["interacting"].append(interacting[rows])
        cols["gt"].append(tr.centres[t + k, scene[rows]])
        cols["height"].append(tr.sizes[t + k, scene[rows], 1])
    empty = {"gt": np.zeros((0, 2))}
    return {key: np.concatenate(v) if v else empty.get(key, np.zeros(0))
            for key, v in cols.items()}


def rollout(model: MotionModel, tracks: Sequence[GtTracks], the_plan: Plan
            ) -> dict[int, np.ndarray]:
    """Predicted centres per horizon, aligned with `the_plan.context[k]`'s samples."""
    horizons, last = the_plan.horizons, the_plan.horizons[-1]
    remembers = model.initial_carry() is not None
    predicted: dict[int, list[np.ndarray]] = {k: [] for k in horizons}
    for s, t, scene in zip(the_plan.sequence, the_plan.origin, the_plan.scenes, strict=True):
        tr = tracks[s]
        carry = model.initial_carry()
        if remembers:
            for f in range(t - the_plan.history, t):
                seen = np.flatnonzero(tr.present(f) & tr.present(f - 1))
                if len(seen):
                    p = tr.centres[f, seen]
                    _, carry = model.predict(MotionState(
                        tr.ids[seen], p, p - tr.centres[f - 1, seen], tr.sizes[f, seen],
                        tr.types[seen]), carry)
        ids, sizes, types = tr.ids[scene], tr.sizes[t, scene], tr.types[scene]
        p = tr.centres[t, scene].copy()
        v = p - tr.centres[t - 1, scene]
        for step in range(1, min(last, tr.length - t) + 1):
            v, carry = model.predict(MotionState(ids, p, v, sizes, types), carry)
            v = np.asarray(v, np.float64)
            p = p + v
            if step in predicted:
                predicted[step].append(p[tr.present(t + step)[scene]])
    return {k: np.concatenate(v) if v else np.zeros((0, 2)) for k, v in predicted.items()}


def errors(the_plan: Plan, predicted: dict[int, np.ndarray]) -> dict[int, dict[str, np.ndarray]]:
    """Per horizon: the error of every sample in px and in gt box heights."""
    out = {}
    for k in the_plan.horizons:
        ctx = the_plan.context[k]
        px = np.hypot(*(predicted[k] - ctx["gt"]).T) if len(ctx["gt"]) else np.zeros(0)
        out[k] = {"px": px, "bh": px / ctx["height"]}
    return out


def _stats(bh: np.ndarray, px: np.ndarray) -> dict[str, Any]:
    if not len(bh):
        return {"agents": 0, "error_bh": None, "error_bh_median": None, "error_px": None}
    return {"agents": int(len(bh)), "error_bh": float(bh.mean()),
            "error_bh_median": float(np.median(bh)), "error_px": float(px.mean())}


def ratio_se(model: np.ndarray, base: np.ndarray, clusters: np.ndarray) -> float | None:
    """Standard error of mean(model) / mean(base) over samples grouped in clusters (samples of
    one origin block are correlated: the same scene, overlapping rollouts), by the delta
    method: SE = sqrt(G / (G - 1) sum_g (S_g - R B_g)^2) / sum B."""
    groups, which = np.unique(clusters, return_inverse=True)
    if len(groups) < 2 or base.sum() <= 0:
        return None
    r = model.sum() / base.sum()
    residual = np.bincount(which, model) - r * np.bincount(which, base)
    g = len(groups)
    return float(np.sqrt(g / (g - 1) * (residual ** 2).sum()) / base.sum())


# (ratio field, its standard error's field) against each reference a row is compared with
REFERENCES = {"constvel": ("ratio_to_constvel", "ratio_se"),
              "baseline": ("ratio_to_baseline", "ratio_to_baseline_se")}


def _group(err: dict[str, np.ndarray], refs: dict[str, dict[str, np.ndarray] | None],
           mask: np.ndarray, clusters: np.ndarray) -> dict[str, Any]:
    """The stats of the samples in `mask`, with the ratio to each reference ("constvel", the
    stronger "baseline") that is given."""
    row = _stats(err["bh"][mask], err["px"][mask])
    for ref, base in refs.items():
        if base is None or not row["agents"]:
            continue
        ratio, se = REFERENCES[ref]
        b = base["bh"][mask]
        row[ratio] = float(err["bh"][mask].mean() / b.mean()) if b.mean() > 0 else None
        row[se] = ratio_se(err["bh"][mask], b, clusters[mask])
    return row


def _density_label(n: np.ndarray) -> np.ndarray:
    out = np.empty(len(n), object)
    for low, high, label in DENSITY_BINS:
        out[(n >= low) & (n <= (np.inf if high is None else high))] = label
    return out


def stronger_baseline(results: dict[str, dict[int, dict[str, np.ndarray]]], k: int
                      ) -> str | None:
    """The baseline (of BASELINES run) with the lower mean error at horizon k; ties: the
    first. Every model is compared with it, so none wins by denoising its velocity alone."""
    run = [b for b in BASELINES if b in results and len(results[b][k]["bh"])]
    return min(run, key=lambda b: results[b][k]["bh"].mean()) if run else None


def summarize(the_plan: Plan, results: dict[str, dict[int, dict[str, np.ndarray]]],
              tracks: Sequence[GtTracks]) -> list[dict[str, Any]]:
    """One row per (model, horizon), in model order then horizon: the interface's fields,
    with `baseline` (the stronger of constvel and constvel-fit at this horizon) and the
    ratio to it beside the ratio to constvel, in every breakdown."""
    out = []
    for name, errs in results.items():
        for k in the_plan.horizons:
            ctx, err = the_plan.context[k], errs[k]
            best = stronger_baseline(results, k)
            refs = {"constvel": results[BASELINE][k] if BASELINE in results else None,
                    "baseline": results[best][k] if best is not None else None}
            base = refs["constvel"]
            clusters = ctx["sequence"] * 10**9 + the_plan.origin[ctx["origin"].astype(int)] \
                // CLUSTER_FRAMES if len(ctx["origin"]) else np.zeros(0, np.int64)
            everyone = np.ones(len(err["bh"]), bool)
            row = {"motion": name, "horizon": k, "baseline": best,
                   **_group(err, refs, everyone, clusters)}
            if base is None:
                row["ratio_to_constvel"] = None
            types = np.asarray(ctx["type"], np.int64)
            row["by_type"] = {AGENT_TYPES[t]: _group(err, refs, types == t, clusters)
                              for t in np.unique(types)}
            labels = _density_label(np.asarray(ctx["density"], np.int64))
            row["by_density"] = {label: _group(err, refs, labels == label, clusters)
                                 for *_, label in DENSITY_BINS if (labels == label).any()}
            inter = np.asarray(ctx["interacting"], bool)
            row["interacting"] = _group(err, refs, inter, clusters)
            row["free"] = _group(err, refs, ~inter, clusters)
            seqs = np.asarray(ctx["sequence"], np.int64)
            row["sequences"] = {tracks[s].name: _group(err, refs, seqs == s, clusters)
                                for s in np.unique(seqs)}
            out.append(row)
    return out


def prediction_benchmark(tracks: Sequence[GtTracks], models: dict[str, Callable[[], MotionModel]],
                         horizons: Iterable[int] = DEFAULT_HORIZONS,
                         history: int = DEFAULT_HISTORY, stride: int = DEFAULT_STRIDE
                         ) -> list[dict[str, Any]]:
    """Every model on one plan, the baselines first (constvel and constvel-fit, added with
    their defaults when missing: the ratios need them). `models` maps a name to a factory,
    so every model starts fresh."""
    from roadtrack.trackers.motion import get_motion_model

    first = {b: models.get(b, lambda b=b: get_motion_model(b)) for b in BASELINES}
    models = {**first, **{k: v for k, v in models.items() if k not in first}}
    the_plan = plan(tracks, horizons, history, stride)
    results = {name: errors(the_plan, rollout(make(), tracks, the_plan))
               for name, make in models.items()}
    return summarize(the_plan, results, tracks)


def mean_error(model: MotionModel, tracks: Sequence[GtTracks], the_plan: Plan, horizon: int
               ) -> float:
    """The mean error in box heights at one horizon of the plan: `harness tune`'s objective."""
    return float(errors(the_plan, rollout(model, tracks, the_plan))[horizon]["bh"].mean())


def format_prediction(rows: list[dict[str, Any]]) -> str:
    """The overall error and both ratios, then where each model gains or loses against the
    stronger baseline (ratio per group, at each k)."""
    horizons = sorted({r["horizon"] for r in rows})
    models = list(dict.fromkeys(r["motion"] for r in rows))
    by = {(r["motion"], r["horizon"]): r for r in rows}
    width = 36

    def cell(r: dict[str, Any] | None, key: str) -> str:
        if not r or r.get(key) is None:
            return "-"
        se = {ratio: error for ratio, error in REFERENCES.values()}.get(key)
        spread = r.get(se) if se else None
        return f"{r[key]:.3f}" + (f"±{spread:.3f}" if spread is not None else "")

    def table(title: str, key: str, names: list[str]) -> list[str]:
        head = "".join(f"{f'k={k}':>14}" for k in horizons)
        return [f"{title:<{width}}{head}"] + [
            f"{m:<{width}}" + "".join(f"{cell(by[m, k], key):>14}" for k in horizons)
            for m in names]

    lines = table("error (box heights)", "error_bh", models)
    lines += ["", *table("ratio to constvel", "ratio_to_constvel", models)]
    best = " ".join(f"k={k}: {by[models[0], k].get('baseline')}" for k in horizons)
    lines += ["", f"ratio to the stronger baseline ({best})"]
    groups: list[tuple[str, Callable[[dict[str, Any]], dict[str, Any] | None]]] = [
        ("all", lambda r: r), ("interacting", lambda r: r["interacting"]),
        ("free", lambda r: r["free"])]
    base_rows = [by[models[0], k] for k in horizons]
    for label in dict.fromkeys(d for r in base_rows for d in r["by_density"]):
        groups.append((f"density {label}", lambda r, lab=label: r["by_density"].get(lab)))
    for t in dict.fromkeys(t for r in base_rows for t in r["by_type"]):
        groups.append((t, lambda r, t=t: r["by_type"].get(t)))
    for m in models:
        if m in BASELINES:
            continue
        for label, pick in groups:
            n = pick(by[m, horizons[0]])
            count = f" (n={n['agents']})" if n else ""
            lines.append(f"{m + ' ' + label + count:<{width}}"[:width].ljust(width) + "".join(
                f"{cell(pick(by[m, k]), 'ratio_to_baseline'):>14}" for k in horizons))
    return "\n".join(lines)
