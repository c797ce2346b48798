"""Training samples for the `learned` motion model, from gt tracks (`GtTracks`).

The prediction benchmark's state convention (harness/bench/prediction.py): at an origin frame
t the scene is every agent with a gt box at t and t - 1, its state the gt centre and size at t
and the velocity c_t - c_{t-1} (px/frame). Each scene agent is one sample:

  * history: its gt centres at t - L + 1 .. t (L = `config.carry_length`, the newest last),
    valid over the contiguous run of frames with a gt box that ends at t, 0 elsewhere: exactly
    what `TrackHistory` holds after being fed the gt of every frame (a track absent one frame
    restarts);
  * features: `trackers.motion.learned.features` over the whole scene at once (the neighbours
    are the other scene agents), so training sees what inference computes;
  * targets: per horizon k, the gt centre and box height at t + k, and whether there is one
    (absent, or past the sequence's end: masked out).

Origins are t = 2, 2 + stride, ... while t + 1 is a frame; samples with no target at any
horizon are dropped (their features were still computed with them in the scene).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, fields

import numpy as np

from roadtrack.harness.bench.prediction import GtTracks
from roadtrack.trackers.motion.learned import FeatureConfig, features

DEFAULT_HORIZONS = (1,)  # longer ones run away in closed loop (docs/learned.md)
DEFAULT_STRIDE = 2
FIRST_ORIGIN = 2  # t - 1 must be a frame (frame 0 is unused)
DEFAULT_FEATURES = FeatureConfig()


@dataclass(frozen=True)
class Samples:
    """n samples; float32 arrays, as the network and the loss take them."""

    own: np.ndarray  # (n, own_size)
    nbr: np.ndarray  # (n, K, nbr_size)
    mask: np.ndarray  # (n, K) 1: a neighbour within the radius
    base: np.ndarray  # (n, 2) constvel-fit's velocity, px/frame
    heights: np.ndarray  # (n,) box height at t, px
    positions: np.ndarray  # (n, 2) c_t, px
    targets: np.ndarray  # (n, H, 2) gt centre at t + k, px (0 where not ok)
    target_h: np.ndarray  # (n, H) gt box height at t + k, px (1 where not ok)
    target_ok: np.ndarray  # (n, H) 1: there is a gt box at t + k
    horizons: tuple[int, ...]
    sequence: np.ndarray  # (n,) int64 index of the GtTracks in the list given
    origin: np.ndarray  # (n,) int64 the frame t
    track: np.ndarray  # (n,) int64 gt id

    def __len__(self) -> int:
        return len(self.own)


_ARRAYS = ("own", "nbr", "mask", "base", "heights", "positions", "targets", "target_h",
           "target_ok", "sequence", "origin", "track")


def gt_history(tracks: GtTracks, t: int, columns: np.ndarray, length: int
               ) -> tuple[np.ndarray, np.ndarray]:
    """(positions (n, length, 2), valid (n, length)) of the track columns at frame t, the
    newest (t) last, as `TrackHistory` holds them fed every frame's gt: valid over the run of
    present frames ending at t, positions 0 where not valid."""
    columns = np.asarray(columns, np.int64)
    frames = np.arange(t - length + 1, t + 1)
    inside = frames >= 1
    safe = np.where(inside, frames, 0)
    centres = tracks.centres[safe][:, columns]  # (length, n, 2)
    present = ~np.isnan(centres[..., 0]) & inside[:, None]
    # a run ending at t: present here and at every later frame up to t
    valid = np.flip(np.cumprod(np.flip(present, axis=0), axis=0), axis=0).astype(bool)
    positions = np.where(valid[..., None], np.nan_to_num(centres), 0.0)
    return positions.transpose(1, 0, 2), valid.T


def origins(tracks: GtTracks, stride: int = DEFAULT_STRIDE) -> range:
    return range(FIRST_ORIGIN, tracks.length, stride)


def samples(tracks: GtTracks | Sequence[GtTracks], config: FeatureConfig = DEFAULT_FEATURES,
            horizons: Iterable[int] = DEFAULT_HORIZONS, stride: int = DEFAULT_STRIDE,
            drop_empty: bool = True) -> Samples:
    """Every (origin, scene agent) sample of one or several sequences (see the module
    docstring); `sequence` numbers them in the order given."""
    many = [tracks] if isinstance(tracks, GtTracks) else list(tracks)
    horizons = tuple(int(k) for k in horizons)
    if not horizons or min(horizons) < 1 or len(set(horizons)) != len(horizons):
        raise ValueError(f"horizons must be distinct whole numbers >= 1, got {horizons}")
    if isinstance(stride, bool) or not isinstance(stride, (int, np.integer)) or stride < 1:
        raise ValueError(f"stride must be a whole number >= 1, got {stride!r}")
    parts = [_one(s, tr, config, horizons, int(stride), drop_empty) for s, tr in
             enumerate(many)]
    return concat(parts) if parts else _empty(config, horizons)


def _one(s: int, tr: GtTracks, config: FeatureConfig, horizons: tuple[int, ...], stride: int,
         drop_empty: bool) -> Samples:
    length = config.carry_length
    ks = np.asarray(horizons, np.int64)
    parts: list[dict[str, np.ndarray]] = []
    for t in origins(tr, stride):
        scene = np.flatnonzero(tr.present(t) & tr.present(t - 1))
        if not len(scene):
            continue
        p = tr.centres[t, scene]
        v = p - tr.centres[t - 1, scene]
        sizes = tr.sizes[t, scene]
        types = tr.types[scene]
        past, valid = gt_history(tr, t, scene, length)
        f = features(p, v, sizes, types, past, valid, config)
        future = t + ks
        inside = future <= tr.length
        at = np.where(inside, future, 0)
        gt = tr.centres[at][:, scene].transpose(1, 0, 2)  # (n, H, 2)
        gt_h = tr.sizes[at][:, scene, 1].T  # (n, H)
        ok = inside[None, :] & ~np.isnan(gt[..., 0])
        keep = ok.any(axis=1) if drop_empty else np.ones(len(scene), bool)
        if not keep.any():
            continue
        parts.append({
            "own": f["own"][keep], "nbr": f["nbr"][keep], "mask": f["mask"][keep],
            "base": f["base"][keep], "heights": f["heights"][keep], "positions": p[keep],
            "targets": np.where(ok[..., None], np.nan_to_num(gt), 0.0)[keep],
            "target_h": np.where(ok, np.nan_to_num(gt_h, nan=1.0), 1.0)[keep],
            "target_ok": ok[keep],
            "sequence": np.full(int(keep.sum()), s, np.int64), "origin": np.full(
                int(keep.sum()), t, np.int64), "track": tr.ids[scene[keep]]})
    if not parts:
        return _empty(config, horizons)
    return _pack({k: np.concatenate([part[k] for part in parts]) for k in _ARRAYS}, horizons)


def _pack(arrays: dict[str, np.ndarray], horizons: tuple[int, ...]) -> Samples:
    out = {k: np.ascontiguousarray(v, np.int64 if k in ("sequence", "origin", "track")
                                   else np.float32) for k, v in arrays.items()}
    return Samples(horizons=horizons, **out)


def _empty(config: FeatureConfig, horizons: tuple[int, ...]) -> Samples:
    n, k, h = 0, config.neighbours, len(horizons)
    shapes = {"own": (n, config.own_size), "nbr": (n, k, config.nbr_size), "mask": (n, k),
              "base": (n, 2), "heights": (n,), "positions": (n, 2), "targets": (n, h, 2),
              "target_h": (n, h), "target_ok": (n, h), "sequence": (n,), "origin": (n,),
              "track": (n,)}
    return _pack({k: np.zeros(s) for k, s in shapes.items()}, horizons)


def concat(parts: Sequence[Samples]) -> Samples:
    """One Samples of several (same horizons); `sequence` keeps each part's numbering."""
    if not parts:
        raise ValueError("concat: no samples given")
    horizons = parts[0].horizons
    if any(p.horizons != horizons for p in parts):
        raise ValueError("concat: the samples have different horizons")
    names = [f.name for f in fields(Samples) if f.name != "horizons"]
    return _pack({k: np.concatenate([getattr(p, k) for p in parts]) for k in names}, horizons)
