"""A run's plots: FPS against agents per frame, metric bars, cost scaling.

Figures are built on `matplotlib.figure.Figure` with an Agg canvas, never through pyplot, so
nothing global (backend, open figures) changes and runs in worker processes stay independent.
PNGs are saved at a fixed dpi without the Software tag, so the same inputs give the same bytes.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import LogFormatter

from roadtrack.harness.scoring.score import COMBINED

DPI = 100
METRICS = ("MOTA", "IDF1", "HOTA")
METRIC_COLOURS = {"MOTA": "#4c72b0", "IDF1": "#dd8452", "HOTA": "#55a868"}
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")
PALETTE = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
           "#7f7f7f", "#bcbd22", "#17becf")


def write_plots(metrics: pd.DataFrame, timings: pd.DataFrame, folder: Path) -> list[Path]:
    """Write `fps_vs_agents.png` and one `metrics_<experiment>.png` per scored experiment."""
    figures: dict[str, Figure] = {}
    if len(_fps_points(timings)):
        figures["fps_vs_agents.png"] = fps_figure(timings)
    for experiment in _scored_experiments(metrics):
        figures[f"metrics_{_file_part(experiment)}.png"] = metrics_figure(metrics, experiment)
    if not figures:
        return []
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    return sorted(save_figure(fig, folder / name) for name, fig in figures.items())


def plot_scaling(results: list[dict[str, Any]], path: Path) -> Path:
    """Write the cost per frame against agents per frame of `bench_dataset`-style results."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return save_figure(scaling_figure(results), path)


def save_figure(fig: Figure, path: Path) -> Path:
    """Save as PNG at a fixed dpi with no Software tag: byte-identical for identical figures."""
    fig.savefig(path, format="png", dpi=DPI, metadata={"Software": None})
    return path


def _new_figure(width: float, height: float) -> tuple[Figure, Axes]:
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.add_subplot()


class _PlainLogFormatter(LogFormatter):
    """LogFormatter's choice of which ticks to label, written as plain numbers (0.1, 20)."""

    def __call__(self, x: float, pos: int | None = None) -> str:
        return f"{x:g}" if super().__call__(x, pos) else ""


def _log_log(ax: Axes) -> None:
    """Both axes log scale, ticks as plain numbers rather than 2x10^1."""
    for axis, set_scale in ((ax.xaxis, ax.set_xscale), (ax.yaxis, ax.set_yscale)):
        set_scale("log")
        axis.set_major_formatter(_PlainLogFormatter())
        axis.set_minor_formatter(_PlainLogFormatter())


def _file_part(name: str) -> str:
    """An experiment name made safe for a file name (names are config keys, usually safe)."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", str(name)) or "_"


# --- FPS against agents per frame -------------------------------------------------------------


def _fps_points(timings: pd.DataFrame) -> pd.DataFrame:
    """Rows a log-log plot can show: positive, finite FPS and agents per frame."""
    if timings is None or not len(timings) or not {"fps", "agents_per_frame"} <= set(timings):
        return pd.DataFrame(columns=["variant", "dataset", "agents_per_frame", "fps"])
    frame = timings.copy()
    frame["fps"] = pd.to_numeric(frame["fps"], errors="coerce")
    frame["agents_per_frame"] = pd.to_numeric(frame["agents_per_frame"], errors="coerce")
    if "variant" not in frame:
        frame["variant"] = frame["motion"] if "motion" in frame else "roadtrack"
    if "dataset" not in frame:
        frame["dataset"] = ""
    ok = np.isfinite(frame["fps"]) & np.isfinite(frame["agents_per_frame"])
    ok &= (frame["fps"] > 0) & (frame["agents_per_frame"] > 0)
    return frame[ok]


def fps_figure(timings: pd.DataFrame) -> Figure:
    """Tracker-only FPS per unit against agents per frame: a colour per variant, log-log."""
    points = _fps_points(timings)
    fig, ax = _new_figure(7.0, 4.8)
    variants = list(pd.unique(points["variant"].astype(str)))
    datasets = list(pd.unique(points["dataset"].astype(str)))
    several = len(datasets) > 1
    for i, variant in enumerate(variants):
        colour = PALETTE[i % len(PALETTE)]
        for j, dataset in enumerate(datasets):
            rows = points[(points["variant"].astype(str) == variant)
                          & (points["dataset"].astype(str) == dataset)]
            if len(rows):
                ax.plot(rows["agents_per_frame"], rows["fps"], linestyle="none",
                        marker=MARKERS[j % len(MARKERS)], color=colour, alpha=0.85)
    handles = [Line2D([], [], color=PALETTE[i % len(PALETTE)], marker="o", linestyle="none",
                      label=v) for i, v in enumerate(variants)]
    if several:
        handles += [Line2D([], [], color="0.4", marker=MARKERS[j % len(MARKERS)],
                           linestyle="none", label=f"dataset {d}") for j, d in enumerate(datasets)]
    _log_log(ax)
    ax.set_xlabel("agents per frame (detections fed to the tracker)")
    ax.set_ylabel("tracker-only speed (frames/s)")
    ax.set_title("Tracker-only FPS against agents per frame")
    ax.grid(True, which="both", alpha=0.3)
    if handles:
        ax.legend(handles=handles, fontsize="small", loc="best")
    return fig


# --- metric bars ------------------------------------------------------------------------------


def _combined(metrics: pd.DataFrame) -> pd.DataFrame:
    if metrics is None or not len(metrics) or not {"experiment", "sequence"} <= set(metrics):
        return pd.DataFrame(columns=["experiment", "variant", *METRICS])
    rows = metrics[metrics["sequence"].astype(str) == COMBINED].copy()
    for name in METRICS:
        rows[name] = pd.to_numeric(rows[name], errors="coerce") if name in rows else np.nan
    return rows


def _scored_experiments(metrics: pd.DataFrame) -> list[str]:
    """Experiments with a COMBINED row holding at least one of the plotted scores."""
    rows = _combined(metrics)
    scored = rows[rows[list(METRICS)].notna().any(axis=1)]
    return [str(e) for e in pd.unique(scored["experiment"].astype(str))]


def metrics_figure(metrics: pd.DataFrame, experiment: str) -> Figure:
    """MOTA, IDF1 and HOTA of each variant's COMBINED row, as grouped bars in percent."""
    rows = _combined(metrics)
    rows = rows[rows["experiment"].astype(str) == str(experiment)]
    rows = rows.drop_duplicates(subset="variant", keep="first")
    variants = [str(v) for v in rows["variant"]]
    fig, ax = _new_figure(max(6.0, 1.3 * len(variants) + 2.0), 4.8)
    x = np.arange(len(variants), dtype=float)
    width = 0.8 / len(METRICS)
    lowest = 0.0
    for k, name in enumerate(METRICS):
        values = rows[name].to_numpy(float)
        heights = np.nan_to_num(values, nan=0.0)
        bars = ax.bar(x + (k - 1) * width, heights, width, label=name,
                      color=METRIC_COLOURS[name])
        labels = ["n/a" if math.isnan(v) else f"{v:.1f}" for v in values]
        ax.bar_label(bars, labels=labels, padding=2, fontsize=7)
        lowest = min(lowest, float(heights.min(initial=0.0)))
    ax.set_ylim(_bottom(lowest), 100)
    if lowest < 0:
        ax.axhline(0, color="0.2", linewidth=0.8)
    tilt = len(variants) > 3
    ax.set_xticks(x, variants, rotation=20 if tilt else 0, ha="right" if tilt else "center")
    ax.set_xlabel("variant")
    ax.set_ylabel("score (%)")
    ax.set_title(_metrics_title(rows, experiment), pad=14)
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize="small")
    ax.grid(True, axis="y", alpha=0.3)
    return fig


def _bottom(lowest: float) -> float:
    """0, or below a negative MOTA with room for its label (down to a multiple of 10)."""
    return 0.0 if lowest >= 0 else 10.0 * math.floor((lowest - 5.0) / 10.0)


def _metrics_title(rows: pd.DataFrame, experiment: str) -> str:
    label = _single(rows.get("label"), experiment)
    detections = _single(rows.get("detections"), "")
    title = f"{label}: MOTA, IDF1, HOTA per variant (all sequences)"
    return f"{title}\n{detections}" if detections else title


def _single(column: pd.Series | None, default: str) -> str:
    values = [] if column is None else list(pd.unique(column.dropna().astype(str)))
    return values[0] if len(values) == 1 else default


# --- cost scaling -----------------------------------------------------------------------------


def _cost_ms(result: dict[str, Any]) -> float:
    """Median latency per frame; the sum of the mean stage times when the latency is absent."""
    latency = (result.get("latency_ms") or {}).get("median")
    if latency is not None:
        return float(latency)
    return float(sum((result.get("stages_ms") or {}).values()))


def scaling_figure(results: list[dict[str, Any]]) -> Figure:
    """Cost per frame against agents per frame, a line per motion, with a slope-1 reference."""
    if not results:
        raise ValueError("plot_scaling: no results to plot")
    fig, ax = _new_figure(7.0, 4.8)
    points = [(str(r["motion"]), float(r["agents_per_frame"]), _cost_ms(r)) for r in results]
    points = [p for p in points if p[1] > 0 and p[2] > 0 and math.isfinite(p[1] * p[2])]
    motions = list(dict.fromkeys(m for m, _, _ in points))
    for i, motion in enumerate(motions):
        xy = sorted((x, y) for m, x, y in points if m == motion)
        ax.plot([p[0] for p in xy], [p[1] for p in xy], marker="o",
                color=PALETTE[i % len(PALETTE)], label=motion)
    if points:
        _reference_slope(ax, [p[1] for p in points], [p[2] for p in points])
    _log_log(ax)
    ax.set_xlabel("agents per frame (detections fed to the tracker)")
    ax.set_ylabel("cost per frame (ms, median)")
    ax.set_title(_scaling_title(results))
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small", loc="best")
    return fig


def _reference_slope(ax: Axes, xs: Iterable[float], ys: Iterable[float]) -> None:
    """A dashed y proportional to x through the points' geometric mean: linear cost."""
    lx, ly = np.log(np.asarray(list(xs))), np.log(np.asarray(list(ys)))
    x = np.exp([lx.min(), lx.max()]) if lx.min() < lx.max() else np.exp(lx[0]) * np.array([.5, 2])
    y = np.exp(ly.mean() - lx.mean()) * x
    ax.plot(x, y, linestyle="--", color="0.5", label="slope 1 (linear)")


def _scaling_title(results: list[dict[str, Any]]) -> str:
    exponents = {str(r["motion"]): float(r["exponent"]) for r in results
                 if r.get("exponent") is not None}
    title = "Tracker cost per frame against agents per frame"
    if not exponents:
        return title
    fitted = ", ".join(f"{m} {e:.2f}" for m, e in exponents.items())
    return f"{title}\nfitted exponent: {fitted}"


# --- motion prediction error against horizon --------------------------------------------------


def plot_prediction(rows: list[dict[str, Any]], path: Path) -> Path:
    """Write the error against horizon of `bench --prediction` rows (one line per model)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return save_figure(prediction_figure(rows), path)


def prediction_figure(rows: list[dict[str, Any]]) -> Figure:
    """Left: mean error (box heights) against horizon, log-log; right: the ratio to constvel."""
    if not rows:
        raise ValueError("plot_prediction: no results to plot")
    fig = Figure(figsize=(10.0, 4.2), layout="constrained")
    FigureCanvasAgg(fig)
    error_ax, ratio_ax = fig.subplots(1, 2)
    motions = list(dict.fromkeys(str(r["motion"]) for r in rows))
    for i, motion in enumerate(motions):
        own = sorted((r for r in rows if r["motion"] == motion and r["error_bh"] is not None),
                     key=lambda r: r["horizon"])
        ks = [r["horizon"] for r in own]
        style = dict(marker=MARKERS[i % len(MARKERS)], color=PALETTE[i % len(PALETTE)],
                     label=motion)
        error_ax.plot(ks, [r["error_bh"] for r in own], **style)
        ratios = [(r["horizon"], r["ratio_to_constvel"], r.get("ratio_se") or 0.0) for r in own
                  if r.get("ratio_to_constvel") is not None]
        if ratios:
            ratio_ax.errorbar([x for x, _, _ in ratios], [y for _, y, _ in ratios],
                              yerr=[2 * e for _, _, e in ratios], capsize=3, **style)
    _log_log(error_ax)
    error_ax.set_xlabel("horizon k (frames)")
    error_ax.set_ylabel("mean error at k (gt box heights)")
    error_ax.set_title("Closed-loop prediction error from gt state")
    ratio_ax.set_xscale("log")
    ratio_ax.xaxis.set_major_formatter(_PlainLogFormatter())
    ratio_ax.axhline(1.0, color="0.5", linestyle="--")
    ratio_ax.set_xlabel("horizon k (frames)")
    ratio_ax.set_ylabel("error / constvel's (± 2 SE)")
    ratio_ax.set_title("Ratio to constant velocity (below 1: better)")
    for ax in (error_ax, ratio_ax):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize="small", loc="best")
    return fig
