"""Training the `learned` motion model: `train()` (the seeded loop) and `train_motion()` (the
`harness train-motion` run: sequences in, weights npz and a run folder out). docs/learned.md.

The loss is the prediction benchmark's error for a constant-velocity rollout of the predicted
velocity: for each valid (sample, horizon k), |c_t + k v - gt_{t+k}| / h_{t+k} with
v = base + h_t * net(...), averaged. It is the plain distance (its square root smoothed by
1e-8 px^2 so the gradient exists at 0), not a squared or Huber loss: the benchmark reports the
mean distance in box heights, so this minimises exactly what is reported, and a distance is
already robust (an outlier counts linearly, it does not dominate as under a square).

Split discipline: normalisation statistics come from the train samples only; the validation
samples choose the epoch (early stopping) and nothing else. Epoch 0 is the untrained network,
whose last layer is zero, so its correction is exactly 0 and its loss is constvel-fit's: it is
a candidate for the best epoch, so the model kept never does worse on validation than the
fair baseline.

Determinism: on the CPU, the same data, settings and seed give the same weights bit for bit
(torch.manual_seed for the initial weights, a numpy Generator(seed) for the batch order, one
thread, deterministic algorithms; the torch settings are restored afterwards). A GPU run
(`device="cuda"`) is deterministic on the same GPU and software, not equal to the CPU's.
"""

from __future__ import annotations

import copy
import datetime
import hashlib
import json
import math
import os
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from roadtrack.harness.bench.prediction import GtTracks
from roadtrack.harness.learn.data import (
    DEFAULT_FEATURES,
    DEFAULT_HORIZONS,
    DEFAULT_STRIDE,
    Samples,
    samples,
)
from roadtrack.harness.runs.gt_split import (
    DATA_SPLIT,
    load_with_gt,
    open_dataset,
    sequence_names,
)
from roadtrack.trackers.motion.learned import FeatureConfig, forward

DEFAULT_TRAIN_DIR = "results/train"
SPEC_VERSION = 1
SMOOTH = 1e-8  # px^2 under the square root of the training loss (a gradient at 0)
EVAL_BATCH = 8192
STD_FLOOR = 1e-6


# --- normalisation --------------------------------------------------------------------------


def _binary(x: np.ndarray) -> np.ndarray:
    """Per column: every value is 0 or 1 (one-hot types, step-ok flags, unused columns)."""
    if not len(x):
        return np.ones(x.shape[1], bool)
    return ((x == 0) | (x == 1)).all(axis=0)


def _stats(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    x = np.asarray(x, np.float64)
    if not len(x):
        return np.zeros(x.shape[1]), np.ones(x.shape[1])
    mean, std = x.mean(axis=0), np.maximum(x.std(axis=0), STD_FLOOR)
    binary = _binary(x)  # left as they are: 0/1 already, and a constant one stays harmless
    return np.where(binary, 0.0, mean), np.where(binary, 1.0, std)


def norms(train: Samples) -> dict[str, np.ndarray]:
    """own_mean/own_std over the train samples, nbr_mean/nbr_std over their neighbour slots
    within the radius (the padding is no neighbour); 0/1 columns keep mean 0, std 1."""
    own_mean, own_std = _stats(train.own)
    nbr_mean, nbr_std = _stats(train.nbr[train.mask > 0])
    return {"own_mean": own_mean, "own_std": own_std, "nbr_mean": nbr_mean, "nbr_std": nbr_std}


# --- the loss -------------------------------------------------------------------------------


def _tensors(s: Samples, device: Any) -> dict[str, Any]:
    import torch

    offsets = s.targets.astype(np.float64) - s.positions.astype(np.float64)[:, None, :]
    arrays = {"own": s.own, "nbr": s.nbr, "mask": s.mask, "base": s.base, "heights": s.heights,
              "offsets": np.where(s.target_ok[..., None] > 0, offsets, 0.0),
              "target_h": s.target_h, "ok": s.target_ok}
    out = {k: torch.as_tensor(np.ascontiguousarray(v, np.float32), device=device)
           for k, v in arrays.items()}
    out["k"] = torch.as_tensor(np.asarray(s.horizons, np.float32), device=device)
    return out


def _errors(net: Any, t: dict[str, Any], rows: Any, smooth: float) -> Any:
    """(b, H) error in box heights at t + k of the rows' constant-velocity rollouts."""
    import torch

    correction = net(t["own"][rows], t["nbr"][rows], t["mask"][rows])
    v = t["base"][rows] + t["heights"][rows, None] * correction
    d = t["k"][None, :, None] * v[:, None, :] - t["offsets"][rows]
    dist = torch.sqrt((d * d).sum(dim=-1) + smooth)
    return dist / t["target_h"][rows]


def evaluate(net: Any, t: dict[str, Any]) -> tuple[float, list[float]]:
    """The mean error over the valid (sample, horizon) pairs, and per horizon."""
    import torch

    n, horizons = len(t["own"]), len(t["k"])
    total = torch.zeros(horizons, dtype=torch.float64, device=t["own"].device)
    count = torch.zeros(horizons, dtype=torch.float64, device=t["own"].device)
    net.eval()
    with torch.no_grad():
        for start in range(0, n, EVAL_BATCH):
            rows = torch.arange(start, min(start + EVAL_BATCH, n), device=t["own"].device)
            ok = t["ok"][rows]
            err = torch.where(ok > 0, _errors(net, t, rows, 0.0), torch.zeros_like(ok))
            total += err.double().sum(dim=0)
            count += ok.double().sum(dim=0)
    total, count = total.cpu().numpy(), count.cpu().numpy()
    per = [float(a / c) if c else math.nan for a, c in zip(total, count, strict=True)]
    return float(total.sum() / max(count.sum(), 1.0)), per


def numpy_loss(arrays: dict[str, np.ndarray], s: Samples) -> tuple[float, list[float]]:
    """The same mean error with the numpy forward in float64 (what tracking computes)."""
    correction = forward(arrays, s.own.astype(np.float64), s.nbr.astype(np.float64),
                         s.mask > 0)
    v = s.base.astype(np.float64) + s.heights.astype(np.float64)[:, None] * correction
    offsets = s.targets.astype(np.float64) - s.positions.astype(np.float64)[:, None, :]
    d = np.asarray(s.horizons, np.float64)[None, :, None] * v[:, None, :] - offsets
    err = np.hypot(d[..., 0], d[..., 1]) / s.target_h.astype(np.float64)
    ok = s.target_ok > 0
    per = [float(err[ok[:, j], j].mean()) if ok[:, j].any() else math.nan
           for j in range(ok.shape[1])]
    return float(err[ok].mean()) if ok.any() else math.nan, per


# --- the loop -------------------------------------------------------------------------------


@contextmanager
def _deterministic(device: str) -> Iterator[None]:
    """One CPU thread and deterministic algorithms while training; restored afterwards."""
    import torch

    threads, strict = torch.get_num_threads(), torch.are_deterministic_algorithms_enabled()
    if device == "cuda":  # cuBLAS needs this for deterministic matrix products
        os.environ.setdefault("CUBLAS_WORKSPACE_CONFIG", ":4096:8")
    torch.set_num_threads(1)
    torch.use_deterministic_algorithms(True)
    try:
        yield
    finally:
        torch.use_deterministic_algorithms(strict)
        torch.set_num_threads(threads)


@dataclass
class TrainResult:
    """What `train` returns: the kept weights (numpy arrays, `save_weights`'s input) and how
    they were found. Losses are mean errors in box heights over the valid (sample, horizon)
    pairs; epoch 0 is the untrained network, i.e. constvel-fit."""

    arrays: dict[str, np.ndarray]
    config: FeatureConfig
    horizons: tuple[int, ...]
    curve: list[dict[str, Any]]  # per epoch: epoch, train_loss, val_loss, val_per_horizon, s
    best_epoch: int
    val_loss: float
    baseline_val_loss: float
    val_per_horizon: list[float]
    baseline_val_per_horizon: list[float]
    val_loss_numpy: float  # the kept weights' val loss with the numpy forward, float64
    settings: dict[str, Any]
    samples: dict[str, int]
    timings: dict[str, float] = field(default_factory=dict)
    stopped_early: bool = False

    @property
    def ratio(self) -> float:
        return self.val_loss / self.baseline_val_loss if self.baseline_val_loss else math.nan

    def summary(self) -> dict[str, Any]:
        """Everything but the arrays, JSON-ready."""
        out = {k: v for k, v in asdict(self).items() if k != "arrays"}
        out["config"] = asdict(self.config)
        out["ratio"] = self.ratio
        return out


def _as_samples(data: Samples | Sequence[GtTracks], config: FeatureConfig,
                horizons: tuple[int, ...], stride: int) -> Samples:
    if isinstance(data, Samples):
        if data.horizons != horizons:
            raise ValueError(f"samples have horizons {data.horizons}, training {horizons}")
        if data.own.shape[1] != config.own_size or data.nbr.shape[1:] != (
                config.neighbours, config.nbr_size):
            raise ValueError("samples were made with another feature config")
        return data
    return samples(data, config, horizons, stride)


def train(train_tracks: Samples | Sequence[GtTracks], val_tracks: Samples | Sequence[GtTracks],
          horizons: Sequence[int] = DEFAULT_HORIZONS, epochs: int = 60, seed: int = 0,
          config: FeatureConfig = DEFAULT_FEATURES, hidden: int = 32, head: int = 64,
          lr: float = 1e-3, batch: int = 512, patience: int = 8, progress: bool = True,
          stride: int = DEFAULT_STRIDE, device: str = "cpu") -> TrainResult:
    """Train the correction network on the train samples (GtTracks, or `data.samples`),
    early-stopped on the validation ones; see the module docstring. Bad settings or no
    samples are ValueErrors."""
    import torch
    from tqdm import tqdm

    from roadtrack.harness.learn.network import MotionNet, export_arrays

    horizons = tuple(int(k) for k in horizons)
    for name, value, low in (("epochs", epochs, 0), ("seed", seed, 0), ("hidden", hidden, 1),
                             ("head", head, 1), ("batch", batch, 1), ("patience", patience, 1)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
            raise ValueError(f"{name} must be a whole number >= {low}, got {value!r}")
    if not (isinstance(lr, (int, float)) and math.isfinite(lr) and lr > 0):
        raise ValueError(f"lr must be a positive number, got {lr!r}")
    if device not in ("cpu", "cuda"):
        raise ValueError(f"device must be cpu or cuda, got {device!r}")
    if device == "cuda" and not torch.cuda.is_available():
        raise ValueError("--device cuda: torch sees no CUDA device here")

    start = time.perf_counter()
    tr = _as_samples(train_tracks, config, horizons, stride)
    va = _as_samples(val_tracks, config, horizons, stride)
    for what, s in (("train", tr), ("validation", va)):
        if not len(s) or not (s.target_ok > 0).any():
            raise ValueError(f"no {what} samples: the {what} sequences have no agent with gt "
                             f"at two consecutive frames and a later one at {horizons}")
    data_s = time.perf_counter() - start

    with _deterministic(device):
        start = time.perf_counter()
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(seed)
            net = MotionNet(config.own_size, config.nbr_size, hidden, head)
        net.set_norms(**norms(tr))
        net.to(device)
        t_train, t_val = _tensors(tr, device), _tensors(va, device)
        optimiser = torch.optim.Adam(net.parameters(), lr=lr)
        rng = np.random.Generator(np.random.PCG64(seed))

        train_loss, _ = evaluate(net, t_train)
        val_loss, val_per = evaluate(net, t_val)
        curve = [{"epoch": 0, "train_loss": train_loss, "val_loss": val_loss,
                  "val_per_horizon": val_per, "seconds": 0.0}]
        baseline, baseline_per = val_loss, val_per
        best = (0, val_loss, val_per, copy.deepcopy(net.state_dict()))
        stopped = False
        bar = tqdm(total=epochs, desc="train-motion", unit="epoch", disable=not progress,
                   leave=False)
        n = len(tr)
        try:
            for epoch in range(1, epochs + 1):
                began = time.perf_counter()
                net.train()
                order = rng.permutation(n)
                for i in range(0, n, batch):
                    rows = torch.as_tensor(order[i:i + batch], device=device)
                    ok = t_train["ok"][rows]
                    if not bool((ok > 0).any()):
                        continue
                    err = _errors(net, t_train, rows, SMOOTH)
                    loss = (err * ok).sum() / ok.sum()
                    optimiser.zero_grad(set_to_none=True)
                    loss.backward()
                    optimiser.step()
                train_loss, _ = evaluate(net, t_train)
                val_loss, val_per = evaluate(net, t_val)
                curve.append({"epoch": epoch, "train_loss": train_loss, "val_loss": val_loss,
                              "val_per_horizon": val_per,
                              "seconds": time.perf_counter() - began})
                if val_loss < best[1]:
                    best = (epoch, val_loss, val_per, copy.deepcopy(net.state_dict()))
                bar.update(1)
                bar.set_postfix(train=f"{train_loss:.4g}", val=f"{val_loss:.4g}",
                                best=f"{best[1]:.4g}@{best[0]}", base=f"{baseline:.4g}")
                if not math.isfinite(train_loss):
                    raise ValueError(f"epoch {epoch}: the train loss is {train_loss} (try a "
                                     "smaller lr)")
                if epoch - best[0] >= patience:
                    stopped = epoch < epochs
                    break
        finally:
            bar.close()
        net.load_state_dict(best[3])
        train_s = time.perf_counter() - start
    arrays = export_arrays(net.cpu())
    val_numpy, _ = numpy_loss(arrays, va)
    settings = {"horizons": list(horizons), "epochs": epochs, "seed": seed, "hidden": hidden,
                "head": head, "lr": lr, "batch": batch, "patience": patience, "stride": stride,
                "device": device, "loss": "mean |c_t + k v - gt_{t+k}| / h_{t+k}"}
    counts = {"train": len(tr), "val": len(va), "train_pairs": int((tr.target_ok > 0).sum()),
              "val_pairs": int((va.target_ok > 0).sum())}
    return TrainResult(arrays, config, horizons, curve, best[0], best[1], baseline, best[2],
                       baseline_per, val_numpy, settings, counts,
                       {"data_s": data_s, "train_s": train_s}, stopped)


# --- the run: `harness train-motion` --------------------------------------------------------


def parse_horizons(text: str | Sequence[int]) -> tuple[int, ...]:
    items = text.split(",") if isinstance(text, str) else list(text)
    try:
        values = tuple(int(str(k).strip()) for k in items if str(k).strip())
    except ValueError:
        raise ValueError(f"--horizons: expected whole numbers like 1,10,30, got {text!r}"
                         ) from None
    if not values or min(values) < 1 or len(set(values)) != len(values):
        raise ValueError(f"--horizons: expected distinct whole numbers >= 1, got {text!r}")
    return tuple(sorted(values))


def feature_config(history: int | None = None, neighbours: int | None = None,
                   radius: float | None = None, window: int | None = None) -> FeatureConfig:
    """The defaults, with what is given; out-of-range values are errors naming the flag."""
    base = FeatureConfig()
    values = {"history": base.history if history is None else history,
              "neighbours": base.neighbours if neighbours is None else neighbours,
              "radius": base.radius if radius is None else radius,
              "window": base.window if window is None else window}
    for name, low in (("history", 2), ("neighbours", 0), ("window", 2)):
        value = values[name]
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
            raise ValueError(f"--{name} must be a whole number >= {low}, got {value!r}")
    if not (math.isfinite(float(values["radius"])) and values["radius"] > 0):
        raise ValueError(f"--radius must be a positive number, got {values['radius']!r}")
    return FeatureConfig(int(values["history"]), int(values["neighbours"]),
                         float(values["radius"]), int(values["window"]))


def spec_hash(spec: dict[str, Any]) -> str:
    text = json.dumps(spec, sort_keys=True, default=str, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:10]


def command_line(dataset: str, train_names: Sequence[str], val_names: Sequence[str],
                 horizons: Sequence[int], epochs: int, seed: int, config: FeatureConfig,
                 stride: int, hidden: int, head: int, lr: float, batch: int, patience: int,
                 out: Any, configs: Sequence[Any] | None, data_root: Any, fps: float | None,
                 device: str) -> str:
    """The command that reproduces a training run (canonical form, every setting spelt)."""
    import shlex

    parts = ["harness", "train-motion", "--dataset", dataset, "--train-sequences",
             ",".join(train_names), "--val-sequences", ",".join(val_names), "--horizons",
             ",".join(str(k) for k in horizons), "--epochs", str(epochs), "--seed", str(seed),
             "--window", str(config.window), "--history", str(config.history),
             "--neighbours", str(config.neighbours), "--radius", f"{config.radius:g}",
             "--stride", str(stride), "--hidden", str(hidden), "--head", str(head),
             "--lr", f"{lr:g}", "--batch", str(batch), "--patience", str(patience)]
    for c in configs or []:
        parts += ["--config", str(c)]
    for flag, value in (("--data-root", data_root), ("--fps", fps)):
        if value is not None:
            parts += [flag, str(value)]
    if device != "cpu":
        parts += ["--device", device]
    parts += ["--out", str(out)]
    return " ".join(shlex.quote(p) for p in parts)


def curve_figure(result: TrainResult) -> Any:
    """Train and val loss per epoch, the baseline's val loss as a line, the kept epoch."""
    from roadtrack.harness.report.plots import _new_figure

    fig, ax = _new_figure(6.4, 4.0)
    epochs = [c["epoch"] for c in result.curve]
    ax.plot(epochs, [c["train_loss"] for c in result.curve], marker="o", markersize=3,
            color="#1f77b4", label="train")
    ax.plot(epochs, [c["val_loss"] for c in result.curve], marker="o", markersize=3,
            color="#ff7f0e", label="validation")
    ax.axhline(result.baseline_val_loss, color="#7f7f7f", linestyle="--",
               label=f"constvel-fit (validation) {result.baseline_val_loss:.4g}")
    ax.axvline(result.best_epoch, color="#2ca02c", linestyle=":",
               label=f"kept: epoch {result.best_epoch} ({result.val_loss:.4g}, "
                     f"{result.ratio:.3f} of the baseline)")
    ax.set_xlabel("epoch (0: untrained = constvel-fit)")
    which = "horizon" if len(result.horizons) == 1 else "horizons"
    ax.set_ylabel(f"mean error at {which} {','.join(map(str, result.horizons))} (box heights)")
    ax.set_title("learned motion model: training curve")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def train_motion(dataset: str, train_names: Sequence[str], val_names: Sequence[str], out: Any,
                 *, horizons: str | Sequence[int] = DEFAULT_HORIZONS, epochs: int = 60,
                 seed: int = 0, window: int | None = None, history: int | None = None,
                 neighbours: int | None = None, radius: float | None = None,
                 stride: int = DEFAULT_STRIDE, hidden: int = 32, head: int = 64,
                 lr: float = 1e-3, batch: int = 512, patience: int = 8, config: Any = None,
                 data_root: Any = None, fps: float | None = None, json_path: Any = None,
                 train_dir: str | Path = DEFAULT_TRAIN_DIR, progress: bool = True,
                 device: str = "cpu", log: Callable[[str], None] | None = print
                 ) -> dict[str, Any]:
    """Train on `train_names`, validate on `val_names` (sequences of the dataset's train split,
    with gt), write the weights to `out` (`save_weights`, with provenance) and the run folder
    `<train_dir>/<dataset>-<hash>/` (train.json, curve.png); returns what train.json holds.
    Bad input is a ValueError saying what is wrong, raised before anything is written."""
    from roadtrack.datasets.atomic import write_text_atomic
    from roadtrack.harness.bench.prediction import sequence_tracks
    from roadtrack.harness.report.plots import save_figure
    from roadtrack.harness.runs.config import Config
    from roadtrack.harness.runs.fingerprint import fingerprint
    from roadtrack.harness.runs.plan import input_fingerprint
    from roadtrack.trackers.motion.learned import save_weights

    train_names = sequence_names("--train-sequences", train_names, required=True)
    val_names = sequence_names("--val-sequences", val_names, required=True)
    overlap = [n for n in val_names if n in train_names]
    if overlap:
        raise ValueError(f"{overlap[0]} is in both --train-sequences and --val-sequences: a "
                         "validation sequence must not be trained on")
    horizons = parse_horizons(horizons)
    features = feature_config(history, neighbours, radius, window)
    if isinstance(stride, bool) or not isinstance(stride, int) or stride < 1:
        raise ValueError(f"--stride must be a whole number >= 1, got {stride!r}")
    if isinstance(epochs, bool) or not isinstance(epochs, int) or epochs < 0:
        raise ValueError(f"--epochs must be a whole number >= 0, got {epochs!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"--seed must be a whole number >= 0, got {seed!r}")
    if device not in ("cpu", "cuda"):
        raise ValueError(f"--device must be cpu or cuda, got {device!r}")
    if device == "cuda":
        import torch

        if not torch.cuda.is_available():
            raise ValueError("--device cuda: torch sees no CUDA device here")
    if out is None or str(out) == "" or Path(out).is_dir():
        raise ValueError(f"--out must name the weights file to write (MODEL.npz), got {out!r}")

    cfg, ds, root, fps = open_dataset(config, dataset, data_root, fps, {
        "--train-sequences": train_names, "--val-sequences": val_names})
    began = time.perf_counter()
    train_seqs = load_with_gt(ds, root, train_names, fps, "training needs gt")
    val_seqs = load_with_gt(ds, root, val_names, fps, "training needs gt")
    inputs = {s.name: input_fingerprint(s) for s in (*train_seqs, *val_seqs)}
    train_tracks = [sequence_tracks(s) for s in train_seqs]
    val_tracks = [sequence_tracks(s) for s in val_seqs]
    load_s = time.perf_counter() - began

    configs = cfg.paths if isinstance(config, Config) else (
        [] if config is None else [config] if isinstance(config, (str, Path)) else list(config))
    command = command_line(ds.name, train_names, val_names, horizons, epochs, seed, features,
                           stride, hidden, head, lr, batch, patience, out, configs, data_root,
                           fps, device)
    spec = {"version": SPEC_VERSION, "dataset": ds.name, "data_split": DATA_SPLIT,
            "train": train_names, "val": val_names, "inputs": inputs, "fps": fps,
            "horizons": list(horizons), "features": asdict(features), "epochs": epochs,
            "seed": seed, "stride": stride, "hidden": hidden, "head": head, "lr": lr,
            "batch": batch, "patience": patience, "device": device}
    folder = Path(train_dir) / f"{ds.name}-{spec_hash(spec)}"
    if log is not None:
        log(f"train-motion: {ds.name}, train {','.join(train_names)}, validate "
            f"{','.join(val_names)}; run folder {folder}")

    result = train(train_tracks, val_tracks, horizons, epochs, seed, features, hidden, head, lr,
                   batch, patience, progress, stride, device)
    code = fingerprint()
    provenance = {
        "dataset": ds.name, "split": DATA_SPLIT,
        "train_sequences": {n: inputs[n] for n in train_names},
        "val_sequences": {n: inputs[n] for n in val_names},
        "horizons": list(horizons), "epochs": epochs, "best_epoch": result.best_epoch,
        "epochs_run": result.curve[-1]["epoch"], "val_loss": result.val_loss,
        "baseline_val_loss": result.baseline_val_loss, "ratio": result.ratio,
        "val_per_horizon": result.val_per_horizon,
        "baseline_val_per_horizon": result.baseline_val_per_horizon, "seed": seed,
        "settings": result.settings, "samples": result.samples, "fps": fps,
        "command": command,
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "code": {"git_sha": code["git_sha"], **{k: code[k] for k in (
            "python", "numpy", "torch") if k in code}},
    }
    stamp = save_weights(out, result.arrays, features, provenance)
    folder.mkdir(parents=True, exist_ok=True)
    save_figure(curve_figure(result), folder / "curve.png")
    summary = {"weights": str(out), "fingerprint": stamp, "folder": str(folder),
               "spec": spec, **result.summary(),
               "timings": {"load_s": load_s, **result.timings}, "provenance": provenance,
               "machine": code}
    payload = json.dumps(summary, indent=1, default=str) + "\n"
    for path in [folder / "train.json"] + ([Path(json_path)] if json_path is not None else []):
        write_text_atomic(path, payload)
    return summary


def format_curve(summary: dict[str, Any]) -> str:
    """The per-epoch table and the closing comparison with the baseline."""
    lines = [f"{'epoch':>5}  {'train':>9}  {'val':>9}  {'s':>5}"]
    for c in summary["curve"]:
        mark = "  <- kept" if c["epoch"] == summary["best_epoch"] else ""
        base = "  (untrained = constvel-fit)" if c["epoch"] == 0 else ""
        lines.append(f"{c['epoch']:>5}  {c['train_loss']:9.4g}  {c['val_loss']:9.4g}  "
                     f"{c['seconds']:5.1f}{mark}{base}")
    horizons = summary["horizons"]
    per = ", ".join(f"k={k}: {a:.4g} vs {b:.4g}" for k, a, b in zip(
        horizons, summary["val_per_horizon"], summary["baseline_val_per_horizon"], strict=True))
    lines += ["", f"val loss {summary['val_loss']:.4g} vs constvel-fit's "
              f"{summary['baseline_val_loss']:.4g}: ratio {summary['ratio']:.3f} (epoch "
              f"{summary['best_epoch']} kept; box heights, mean over "
              f"{'horizon' if len(horizons) == 1 else 'horizons'} "
              f"{','.join(map(str, horizons))})", f"per horizon: {per}"]
    return "\n".join(lines)
