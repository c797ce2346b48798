"""The search space of `harness tune`: which parameters, where, and where the search starts.

A motion model declares where its scalar parameters may be searched (`search`, beside its
`checks`); the tracker's come from `tracker_search()`. In `--params` and in the study a motion
parameter goes by its own name (`tau`), a tracker parameter with the prefix `tracker.`
(`tracker.max_age`), so the two never clash. Each dimension's starting value is the config's
(`motion: {M: ...}`, `Config.tracker_params`), else the constructor's or `TrackerConfig`'s
default; None (SimCAI's per-type defaults) or a value outside the range is kept as it is in
the defaults trial and only searched in the others.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from roadtrack.trackers.motion import MOTION_MODELS
from roadtrack.trackers.motion.params import Search
from roadtrack.trackers.tracker import TrackerConfig, tracker_search

TRACKER_PREFIX = "tracker."


@dataclass(frozen=True)
class Dimension:
    """One searched parameter."""

    name: str  # as in --params and the study: "tau", "tracker.max_age"
    owner: str  # "motion" or "tracker"
    key: str  # the constructor's / TrackerConfig's name: "tau", "max_age"
    search: Search
    start: Any  # the starting value (config, else default); None: the default stands as is

    @property
    def enqueued(self) -> bool:
        """Whether the defaults trial can give the start through the sampler (in range)."""
        s = self.search
        return (isinstance(self.start, (int, float)) and not isinstance(self.start, bool)
                and math.isfinite(self.start) and s.low <= self.start <= s.high
                and (not s.integer or float(self.start).is_integer()))

    def cast(self, value: Any) -> int | float:
        """A plain Python int (integer dimensions) or float: what YAML and JSON write."""
        return int(value) if self.search.integer else float(value)

    def describe(self) -> dict[str, Any]:
        s = self.search
        return {"low": s.low, "high": s.high, "log": s.log, "integer": s.integer}


def motion_class(motion: str) -> type:
    cls = MOTION_MODELS.get(motion.lower())
    if cls is None:
        raise ValueError(f"unknown motion model {motion!r}; known: "
                         f"{', '.join(sorted(MOTION_MODELS))}")
    return cls


def motion_search(motion: str) -> dict[str, Search]:
    return dict(getattr(motion_class(motion), "search", {}) or {})


def searchable(motion: str, tracking: bool) -> dict[str, Search]:
    """Every name `--params` may give: the model's, then (tracking objectives) the tracker's
    with the `tracker.` prefix."""
    out = motion_search(motion)
    if tracking:
        out.update({TRACKER_PREFIX + k: v for k, v in tracker_search().items()})
    return out


def motion_defaults(motion: str) -> dict[str, Any]:
    """The constructor's defaults by parameter."""
    params = inspect.signature(motion_class(motion)).parameters
    return {k: p.default for k, p in params.items() if p.default is not inspect.Parameter.empty}


def tracker_defaults() -> dict[str, Any]:
    return {f.name: f.default for f in dataclasses.fields(TrackerConfig)}


def no_grid(where: str, values: Mapping[str, Any]) -> dict[str, Any]:
    """Single values only: a list in the config is a grid, which a search does not take."""
    for key, value in values.items():
        if isinstance(value, list):
            raise ValueError(f"{where}.{key}: {value} is a parameter grid; tune starts from "
                             "single values (the search is the grid)")
    return dict(values)


def search_space(motion: str, tracking: bool, params: Sequence[str] | None,
                 motion_base: Mapping[str, Any], tracker_base: Mapping[str, Any]
                 ) -> list[Dimension]:
    """The dimensions searched, in a fixed order: `params` (every searchable one when None,
    for the prediction objective the model's only). Unknown names and an empty space are
    ValueErrors that list what can be searched."""
    motion = motion.lower()
    allowed = searchable(motion, tracking)
    if params is None:
        names = list(allowed)
    else:
        names = list(dict.fromkeys(params))
        for name in names:
            if name in allowed:
                continue
            if not tracking and name.startswith(TRACKER_PREFIX):
                raise ValueError(f"--params {name}: the prediction objective tunes motion "
                                 "parameters only; tracker parameters need a tracking "
                                 "objective (MOTA, IDF1, HOTA)")
            hint = ""
            if tracking and TRACKER_PREFIX + name in allowed:
                hint = f" (a tracker parameter: {TRACKER_PREFIX}{name})"
            raise ValueError(f"--params {name}: not a searchable parameter of {motion}"
                             f"{' or the tracker' if tracking else ''}{hint}; searchable: "
                             f"{', '.join(allowed) or 'none'}")
    if not names:
        what = "" if tracking else " (the prediction objective tunes the motion model only)"
        tunable = ", ".join(m for m in sorted(MOTION_MODELS) if motion_search(m))
        raise ValueError(f"{motion} has nothing to tune{what}: it declares no search space; "
                         f"models that do: {tunable}")
    m_defaults, t_defaults = motion_defaults(motion), tracker_defaults()
    out = []
    for name in names:
        if name.startswith(TRACKER_PREFIX):
            key = name[len(TRACKER_PREFIX):]
            start = tracker_base.get(key, t_defaults.get(key))
            out.append(Dimension(name, "tracker", key, allowed[name], start))
        else:
            start = motion_base.get(name, m_defaults.get(name))
            out.append(Dimension(name, "motion", name, allowed[name], start))
    return out


def suggest(trial: Any, dims: Sequence[Dimension], defaults: bool
            ) -> tuple[dict[str, Any], dict[str, Any]]:
    """(motion, tracker) values of one trial. In the defaults trial the dimensions whose start
    is not in range are not suggested: their start (or default) stands."""
    motion: dict[str, Any] = {}
    tracker: dict[str, Any] = {}
    for d in dims:
        if defaults and not d.enqueued:
            continue
        s = d.search
        if s.integer:
            value = trial.suggest_int(d.name, int(math.ceil(s.low)), int(math.floor(s.high)),
                                      log=s.log)
        else:
            value = trial.suggest_float(d.name, float(s.low), float(s.high), log=s.log)
        (motion if d.owner == "motion" else tracker)[d.key] = d.cast(value)
    return motion, tracker


def defaults_params(dims: Sequence[Dimension]) -> dict[str, int | float]:
    """What the defaults trial is enqueued with: every start in range."""
    return {d.name: d.cast(d.start) for d in dims if d.enqueued}


def split_params(dims: Sequence[Dimension], values: Mapping[str, Any]
                 ) -> tuple[dict[str, Any], dict[str, Any]]:
    """A trial's params (study names) as (motion, tracker) values, in the dimensions' order."""
    motion: dict[str, Any] = {}
    tracker: dict[str, Any] = {}
    for d in dims:
        if d.name in values:
            (motion if d.owner == "motion" else tracker)[d.key] = d.cast(values[d.name])
    return motion, tracker
