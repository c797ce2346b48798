"""`learned`: a small network's correction to the fair constant-velocity baseline.

Each frame every track's velocity is predicted jointly from its own recent history (kept by
track id in the carry, `history.TrackHistory`) and its K nearest neighbours'. The network is
a residual on `constvel-fit` (the least-squares velocity over the last `window` frames): with
zero output it *is* the fair baseline, so whatever it gains over that baseline is what it
learned beyond denoising. Why a residual: constant velocity is a hard baseline (Schöller et
al. 2020); a net trained to correct it starts there and needs little data to stay there.

Architecture (DeepSets over neighbours): each neighbour's features go through a two-layer
ReLU MLP; the masked mean and max over neighbours are concatenated with the agent's own
features and a three-layer MLP head gives the correction, in the agent's box heights per
frame: v = v_fit + h * head(...). Every length is in units of the agent's own box height, so
one model serves near and far agents and other cameras.

Inference is numpy only (no torch: tracking needs no GPU); the weights come from an npz that
`harness train-motion` writes (torch, CPU or GPU), with their config, provenance and a
fingerprint inside. `features` is the one definition both use.

Parameters: `weights`, the npz (default: the model shipped with the package, trained on the
synthetic presets, `trackers/motion/weights/synth.npz`).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from scipy.spatial import cKDTree

from ..agents import AgentType
from .base import MotionModel, MotionState
from .history import TrackHistory, fitted_velocity, history_of
from .params import Check
from .rvo import median

SHIPPED = Path(__file__).resolve().parent / "weights" / "synth.npz"
N_TYPES = len(AgentType)
FORMAT_VERSION = 1
LAYERS = ("nbr_w1", "nbr_b1", "nbr_w2", "nbr_b2", "head_w1", "head_b1", "head_w2", "head_b2",
          "head_w3", "head_b3")
NORMS = ("own_mean", "own_std", "nbr_mean", "nbr_std")


@dataclass(frozen=True)
class FeatureConfig:
    """What the features are made of: frames of own history, neighbours, their reach (box
    heights), and the window of the baseline velocity the network corrects."""

    history: int = 10
    neighbours: int = 8
    radius: float = 8.0
    window: int = 8

    @property
    def carry_length(self) -> int:
        return max(self.history, self.window)

    @property
    def own_size(self) -> int:
        return 2 + 2 + 3 * (self.history - 1) + 2 + N_TYPES

    @property
    def nbr_size(self) -> int:
        return 2 + 2 + 1 + 1 + 1 + N_TYPES


def _one_hot(types: np.ndarray) -> np.ndarray:
    out = np.zeros((len(types), N_TYPES))
    t = np.clip(np.asarray(types, np.int64), 0, N_TYPES - 1)
    out[np.arange(len(t)), t] = 1.0
    return out


def features(positions: np.ndarray, velocities: np.ndarray, sizes: np.ndarray,
             types: np.ndarray, hist_positions: np.ndarray, hist_valid: np.ndarray,
             config: FeatureConfig) -> dict[str, np.ndarray]:
    """The network's inputs for n agents of one frame.

    positions, velocities (the state's: filter or two-step), sizes (w, h) px; types
    AgentType; hist_positions (n, L, 2) / hist_valid (n, L): the last L >= history, window
    positions, the newest (the current one) last, valid a run ending at the newest.
    Returns own (n, own_size), nbr (n, K, nbr_size), mask (n, K), base (n, 2) the fair
    baseline's velocity px/frame, and heights (n,).
    """
    n = len(positions)
    p = np.asarray(positions, np.float64).reshape(n, 2)
    v = np.asarray(velocities, np.float64).reshape(n, 2)
    h = np.maximum(np.asarray(sizes, np.float64).reshape(n, 2)[:, 1], 1e-6)
    w = np.maximum(np.asarray(sizes, np.float64).reshape(n, 2)[:, 0], 1e-6)
    L = hist_positions.shape[1]
    slope, count = fitted_velocity(hist_positions[:, L - config.window:],
                                   hist_valid[:, L - config.window:])
    base = np.where((count >= 2)[:, None], slope, v)
    past = hist_positions[:, L - config.history:]
    ok = hist_valid[:, L - config.history:]
    steps = (past[:, 1:] - past[:, :-1]) / h[:, None, None]
    step_ok = ok[:, 1:] & ok[:, :-1]
    steps = np.where(step_ok[..., None], steps, 0.0)
    median_h = float(np.median(h)) if n else 1.0
    own = np.concatenate([
        base / h[:, None], v / h[:, None], steps.reshape(n, -1), step_ok.astype(np.float64),
        np.log(h / median_h)[:, None], (w / h)[:, None], _one_hot(types)], axis=1)

    k = config.neighbours
    nbr = np.zeros((n, k, config.nbr_size))
    mask = np.zeros((n, k), bool)
    if n >= 2 and k > 0:
        want = min(k + 1, n)
        idx = neighbour_index(p, k)[:, :want - 1]
        rel = (p[idx] - p[:, None, :]) / h[:, None, None]
        dist = np.hypot(rel[..., 0], rel[..., 1])
        rel_v = (base[idx] - base[:, None, :]) / h[:, None, None]
        log_h = np.log(h[idx] / h[:, None])
        bottom = ((p[idx, 1] + h[idx] / 2) - (p[:, 1] + h / 2)[:, None]) / h[:, None]
        one_hot = _one_hot(np.asarray(types)[idx].reshape(-1)).reshape(n, want - 1, N_TYPES)
        got = np.concatenate([rel, rel_v, log_h[..., None], bottom[..., None],
                              dist[..., None], one_hot], axis=-1)
        nbr[:, :want - 1] = got
        mask[:, :want - 1] = dist < config.radius
        nbr[~mask] = 0.0
    return {"own": own, "nbr": nbr, "mask": mask, "base": base, "heights": h}


BRUTE_MAX = 128  # up to this many agents all pairs beat building a k-d tree


def neighbour_index(p: np.ndarray, k: int) -> np.ndarray:
    """(n, k) the k nearest other agents of each, nearest first (-1 where there are fewer),
    shared by the numpy features and the numba kernel: all pairs in numba up to BRUTE_MAX
    agents (ties by index), one k-d tree query above."""
    n = len(p)
    if 2 <= n <= BRUTE_MAX and k > 0:
        from .learned_kernel import nearest_brute

        return nearest_brute(np.ascontiguousarray(p, np.float64), k)
    out = np.full((n, k), -1, np.int64)
    if n >= 2 and k > 0:
        want = min(k + 1, n)
        _, idx = cKDTree(p).query(p, k=want)
        out[:, :want - 1] = np.asarray(idx).reshape(n, want)[:, 1:]  # the nearest is itself
    return out


def _relu(x: np.ndarray) -> np.ndarray:
    return np.maximum(x, 0.0)


def forward(weights: Mapping[str, np.ndarray], own: np.ndarray, nbr: np.ndarray,
            mask: np.ndarray) -> np.ndarray:
    """The correction (n, 2) in box heights per frame: the numpy twin of the torch module in
    harness/learn/network.py (the tests compare them)."""
    own = (own - weights["own_mean"]) / weights["own_std"]
    x = (nbr - weights["nbr_mean"]) / weights["nbr_std"]
    x = _relu(x @ weights["nbr_w1"] + weights["nbr_b1"])
    x = _relu(x @ weights["nbr_w2"] + weights["nbr_b2"])
    m = mask[..., None].astype(x.dtype)
    count = m.sum(axis=1)
    mean = (x * m).sum(axis=1) / np.maximum(count, 1.0)
    peak = np.where(m > 0, x, 0.0).max(axis=1) if x.shape[1] else np.zeros_like(mean)
    z = np.concatenate([own, mean, peak], axis=1)
    z = _relu(z @ weights["head_w1"] + weights["head_b1"])
    z = _relu(z @ weights["head_w2"] + weights["head_b2"])
    return z @ weights["head_w3"] + weights["head_b3"]


def fingerprint(arrays: Mapping[str, np.ndarray]) -> str:
    """sha256 over the layers and norms (names, shapes, float64 bytes), 16 hex digits."""
    digest = hashlib.sha256()
    for name in (*LAYERS, *NORMS):
        a = np.ascontiguousarray(arrays[name], np.float64)
        digest.update(f"{name}\0{a.shape}\0".encode())
        digest.update(a.tobytes())
    return digest.hexdigest()[:16]


@dataclass(frozen=True)
class Weights:
    """A trained network: its arrays, feature config, provenance and fingerprint."""

    arrays: dict[str, np.ndarray]
    config: FeatureConfig
    provenance: dict[str, Any]
    fingerprint: str


def load_weights(path: str | Path) -> Weights:
    """Read an npz of `harness train-motion`; a file that is not one is a ValueError naming
    it and what is wrong (missing array, wrong shape, bad fingerprint)."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"learned: weights file {path} not found")
    try:
        with np.load(path, allow_pickle=False) as data:
            stored = {k: np.asarray(data[k]) for k in data.files}
    except (OSError, ValueError) as exc:
        raise ValueError(f"learned: {path} is not a weights npz ({exc})") from None
    missing = [k for k in (*LAYERS, *NORMS, "config", "provenance", "fingerprint")
               if k not in stored]
    if missing:
        raise ValueError(f"learned: {path} lacks {missing[0]!r} (not written by harness "
                         "train-motion?)")
    meta = json.loads(str(stored["config"]))
    if meta.get("format") != FORMAT_VERSION:
        raise ValueError(f"learned: {path} has format {meta.get('format')}, this code reads "
                         f"{FORMAT_VERSION}")
    config = FeatureConfig(**{k: meta[k] for k in ("history", "neighbours", "radius",
                                                   "window")})
    arrays = {k: np.asarray(stored[k], np.float64) for k in (*LAYERS, *NORMS)}
    shapes = {"own_mean": (config.own_size,), "own_std": (config.own_size,),
              "nbr_mean": (config.nbr_size,), "nbr_std": (config.nbr_size,)}
    hidden = arrays["nbr_w1"].shape[1]
    shapes.update(nbr_w1=(config.nbr_size, hidden),
                  head_w1=(config.own_size + 2 * arrays["nbr_w2"].shape[1],
                           arrays["head_w1"].shape[1]), head_w3=(arrays["head_w2"].shape[1], 2))
    for name, shape in shapes.items():
        if arrays[name].shape != shape:
            raise ValueError(f"learned: {path}: {name} has shape {arrays[name].shape}, "
                             f"expected {shape} for its feature config")
    if (arrays["own_std"] <= 0).any() or (arrays["nbr_std"] <= 0).any():
        raise ValueError(f"learned: {path}: feature scales must be positive")
    stamp = fingerprint(arrays)
    if stamp != str(stored["fingerprint"]):
        raise ValueError(f"learned: {path}: the arrays' fingerprint {stamp} is not the one "
                         f"stored ({stored['fingerprint']}): the file was altered")
    return Weights(arrays, config, json.loads(str(stored["provenance"])), stamp)


def save_weights(path: str | Path, arrays: Mapping[str, np.ndarray], config: FeatureConfig,
                 provenance: Mapping[str, Any]) -> str:
    """Write the npz `load_weights` reads; returns the fingerprint."""
    arrays = {k: np.asarray(arrays[k], np.float64) for k in (*LAYERS, *NORMS)}
    stamp = fingerprint(arrays)
    meta = {"format": FORMAT_VERSION, "history": config.history,
            "neighbours": config.neighbours, "radius": config.radius, "window": config.window}
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez(tmp, **arrays, config=np.array(json.dumps(meta)),
             provenance=np.array(json.dumps(dict(provenance), default=str)),
             fingerprint=np.array(stamp))
    tmp.replace(path)
    return stamp


_LOADED: dict[tuple[str, int], Weights] = {}


def _cached(path: Path) -> Weights:
    key = (str(path.resolve()), path.stat().st_mtime_ns if path.is_file() else 0)
    if key not in _LOADED:
        _LOADED[key] = load_weights(path)
    return _LOADED[key]


def _weights_file(value: Any) -> str | None:
    if value is None:
        return None
    if not isinstance(value, str) or not value:
        return "a path to a weights npz (harness train-motion --out)"
    return None


class Learned(MotionModel):
    """A trained correction to `constvel-fit` (see the module docstring)."""

    name = "learned"
    checks: ClassVar[Mapping[str, Check]] = {"weights": _weights_file}

    def __init__(self, weights: str | None = None, use_numba: bool = True) -> None:
        self.check_params(locals())
        self.weights_path = Path(weights) if weights is not None else SHIPPED
        self.weights = _cached(self.weights_path)
        self.config = self.weights.config
        self.use_numba = bool(use_numba)  # the fused kernel, or the numpy definition

    def initial_carry(self) -> TrackHistory:
        return TrackHistory.empty(self.config.carry_length)

    def predict(self, state: MotionState, carry: Any = None) -> tuple[np.ndarray, TrackHistory]:
        n = len(state)
        history, past, valid = history_of(carry, self.config.carry_length).extended(
            state.ids, state.positions)
        if n == 0:
            return np.zeros((0, 2)), history
        if self.use_numba:
            return self._fused(state, past, valid), history
        f = features(state.positions, state.velocities, state.sizes, state.types, past, valid,
                     self.config)
        correction = forward(self.weights.arrays, f["own"], f["nbr"], f["mask"])
        return f["base"] + f["heights"][:, None] * correction, history

    def _fused(self, state: MotionState, past: np.ndarray, valid: np.ndarray) -> np.ndarray:
        from .learned_kernel import learned_velocities

        c, a = self.config, self.weights.arrays
        n = len(state)
        p = np.ascontiguousarray(state.positions, np.float64).reshape(n, 2)
        sizes = np.ascontiguousarray(state.sizes, np.float64).reshape(n, 2)
        median_h = median(np.maximum(sizes[:, 1], 1e-6))
        return learned_velocities(
            p, np.ascontiguousarray(state.velocities, np.float64).reshape(n, 2), sizes,
            np.ascontiguousarray(state.types, np.int64), past, valid,
            neighbour_index(p, c.neighbours), c.history, c.window, float(c.radius), median_h,
            N_TYPES, *(a[k] for k in (*NORMS, *LAYERS)))
