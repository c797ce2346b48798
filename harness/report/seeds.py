"""Seeds as error bars: a mean over seeds, its standard error, and which differences count.

A run with another seed of the simulated detections is another draw of the same experiment,
so a variant's number is the mean over seeds of each seed's value, ± the standard error of
that mean (sample standard deviation, ddof=1, over sqrt(n)). Two variants are compared paired
by seed (both tracked the same detections), which takes the detections' own spread out of the
difference: the difference d_s = value(s) - reference(s) counts (is marked) when
|mean d| > 2 SE(d).
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

MARK = "*"
PLUS_MINUS = "±"
SE_TEXT = ("± is the standard error of the mean over seeds (sample standard deviation, "
           "ddof=1, over the square root of the number of seeds)")

PerSeed = Mapping[int, Mapping[str, float]]  # seed -> column -> value


@dataclass(frozen=True)
class Estimate:
    """A mean over seeds, its standard error, and whether it differs from the reference."""

    mean: float
    se: float
    marked: bool = False


def mean_se(values: Sequence[float]) -> tuple[float, float]:
    """The mean and its standard error (NaN with fewer than two values)."""
    a = np.asarray(values, dtype=float)
    if len(a) == 0:
        raise ValueError("no values to average")
    if len(a) < 2:
        return float(a[0]), math.nan
    with np.errstate(invalid="ignore"):  # inf - inf (an infinite FPS): NaN, said once here
        return float(a.mean()), float(a.std(ddof=1) / math.sqrt(len(a)))


def differs(values: Mapping[int, float], reference: Mapping[int, float]) -> bool:
    """|mean d| > 2 SE(d), d paired by seed over the seeds both have (two at least)."""
    seeds = sorted(set(values) & set(reference))
    if len(seeds) < 2:
        return False
    mean, se = mean_se([values[s] - reference[s] for s in seeds])
    return bool(abs(mean) > 2 * se)  # NaN (an infinite FPS, say) is never marked


def estimates(per_seed: PerSeed, columns: Iterable[str],
              reference: PerSeed | None = None) -> dict[str, Estimate]:
    """Per column, the mean over seeds ± SE, marked where it differs from `reference`
    (the experiment's first variant; None for that variant itself)."""
    seeds = sorted(per_seed)
    out = {}
    for c in columns:
        mean, se = mean_se([per_seed[s][c] for s in seeds])
        marked = reference is not None and differs(
            {s: per_seed[s][c] for s in seeds}, {s: v[c] for s, v in reference.items()})
        out[c] = Estimate(mean, se, marked)
    return out


def seed_count(rows: pd.DataFrame) -> int:
    """How many seeds the rows (of one experiment) hold; rows without a seed count as one."""
    return int(rows["seed"].nunique()) if "seed" in rows else 1


def seeds_text(seeds: Iterable[int]) -> str:
    """'0-4' for a run of consecutive seeds, else '0, 3, 7'."""
    ordered = sorted({int(s) for s in seeds})
    if len(ordered) > 2 and ordered == list(range(ordered[0], ordered[-1] + 1)):
        return f"{ordered[0]}-{ordered[-1]}"
    return ", ".join(map(str, ordered))


def detections_text(rows: pd.DataFrame) -> list[str]:
    """The rows' distinct detection captions, several seeds named once ('gt-noise
    maskrcnn-like seed 0', ... -> 'gt-noise maskrcnn-like seeds 0-4')."""
    captions = [str(d) for d in rows["detections"]]
    if seed_count(rows) > 1:
        seeds = f"seeds {seeds_text(rows['seed'])}"
        captions = [re.sub(r"\bseed \d+\b", seeds, d) for d in captions]
    return list(dict.fromkeys(captions))


def format_estimate(estimate: Estimate, digits: int = 1) -> str:
    """'61.1 ± 0.3', with MARK appended when marked."""
    text = f"{estimate.mean:.{digits}f} {PLUS_MINUS} {estimate.se:.{digits}f}"
    return text + (MARK if estimate.marked else "")


def mark_text(reference: str) -> str:
    """What MARK means, for a caption or a printed summary."""
    return (f"{MARK} marks a value whose difference from {reference} (paired by seed) is "
            "more than twice its standard error")


def summary(rows: pd.DataFrame, columns: Sequence[str], sequence: str) -> pd.DataFrame:
    """One experiment's `sequence` rows of metrics.csv, several seeds: per variant (in run
    order), each column as 'mean ± SE', marked against the first variant."""
    rows = rows[rows["sequence"] == sequence]
    per_variant = {v: {int(r["seed"]): {c: float(r[c]) for c in columns}
                       for r in own.to_dict("records")}
                   for v, own in rows.groupby("variant", sort=False)}
    first = next(iter(per_variant), None)
    text = {v: {c: format_estimate(e) for c, e in estimates(
                values, columns, None if v == first else per_variant[first]).items()}
            for v, values in per_variant.items()}
    return pd.DataFrame.from_dict(text, orient="index", columns=list(columns)).rename_axis(
        "variant")
