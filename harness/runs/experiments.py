"""Experiments of a config, their variants (parameter grids) and the units a run executes.

An experiment is one dataset, one detection source and one or more motion models. A list
among its parameters is a grid: every point of the cartesian product is a variant. Several
seeds of simulated detections (`seed: [0, 1, 2]`, `seeds: 3`) repeat every variant once a
seed: the spread the tables show as error bars. A unit is one variant, seed and sequence: the
grain of parallelism, resumption and timing.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from roadtrack.datasets.registry import dataset_names
from roadtrack.harness.detection.stage import parse_spec
from roadtrack.harness.runs.schema import (
    ConfigError,
    check_grid,
    expect,
    grid_keys,
    grid_points,
    no_unknown,
    tracker_section,
)
from roadtrack.trackers.motion import MOTION_MODELS, get_motion_model

if TYPE_CHECKING:
    from roadtrack.harness.runs.config import Config

EXPERIMENT_KEYS = {
    "dataset", "label", "split", "sequences", "missing", "motion", "detections", "min_score",
    "seed", "seeds", "embedder", "weights", "repeats", "params", "tracker", "fitted",
}
TABLE_NUMBERS = (1, 2, 3, 4)


@dataclass(frozen=True)
class Experiment:
    name: str
    dataset: str
    label: str = ""
    split: str = "train"
    sequences: tuple[str, ...] | None = None  # None: every sequence of the split
    missing: str = "error"  # a listed sequence not under the data root: error | skip
    motion: tuple[str, ...] = ("simcai",)
    detections: str | None = None
    min_score: float | None = None
    seeds: tuple[int, ...] = (0,)  # of simulated detections; several: error bars
    embedder: str | None = None
    weights: str | None = None
    repeats: int = 1
    params: dict[str, dict[str, Any]] = field(default_factory=dict)  # per motion model
    tracker: dict[str, Any] = field(default_factory=dict)
    fitted: tuple[str, ...] = ()  # `harness tune` fragments: one more variant per model in each


@dataclass(frozen=True)
class Variant:
    """One point of an experiment's grid: a motion model and its resolved parameters."""

    name: str  # "simcai", "simcai phi=30 max_age=60"
    motion: str
    grid: dict[str, Any]  # the grid values that name it
    motion_params: dict[str, Any]
    tracker_params: dict[str, Any]


@dataclass(frozen=True)
class Unit:
    """Everything a worker needs to track one sequence with one variant (picklable)."""

    experiment: str
    variant: str
    dataset: str
    split: str
    sequence: str
    root: str
    fps: float | None
    detections: str
    seed: int
    min_score: float | None
    embedder: str | None
    weights: str | None
    cache_dir: str | None
    motion: str
    motion_params: dict[str, Any]
    tracker_params: dict[str, Any]
    repeats: int
    frames: int
    outputs: str  # the output file
    record: str  # the unit's JSON record, written last
    inputs: str = ""  # fingerprint of the sequence's data (gt, det files, frames, meta)
    seed_tag: str = ""  # "seed3" where its experiment runs several seeds, else ""

    @property
    def key(self) -> str:
        return "/".join(p for p in (self.experiment, self.variant, self.seed_tag, self.sequence)
                        if p)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def seed_tag(seed: int, count: int) -> str:
    """How a seed shows in unit keys, paths and regress keys, its experiment running `count`
    seeds: nowhere with one (a single-seed run keeps the names it always had), `seed3` with
    several."""
    return f"seed{seed}" if count > 1 else ""


def takes_seed(spec: str) -> bool:
    """Whether a detection source's output depends on the seed: its constructor takes one
    (as `detector_for` passes it) and not only for random-init weights (maskrcnn's: a run
    always loads a weights file, so every seed would detect the same)."""
    from roadtrack.harness.detection.base import DETECTORS

    params = inspect.signature(DETECTORS[parse_spec(spec)[0]]).parameters
    return "seed" in params and "random_init" not in params


def slug(text: str) -> str:
    """A file-name-safe form of a variant name ('simcai phi=30' -> 'simcai_phi=30')."""
    return "".join(c if c.isalnum() or c in "=.-+" else "_" for c in text)


def fitted_name(motion: str, fragment: str, experiment: Experiment) -> str:
    """`simcai fitted`, or `simcai fitted:<file stem>` where several fragments fit it."""
    same = [f for f in experiment.fitted if motion in load_fragment(f).motion]
    return f"{motion} fitted" + (f":{Path(fragment).stem}" if len(same) > 1 else "")


def load_fragment(path: str) -> Config:
    """A `fitted:` fragment (read once per process and path)."""
    from roadtrack.harness.runs.config import load_config

    file = Path(path).resolve()
    key = (str(file), file.stat().st_mtime_ns if file.is_file() else 0)
    if key not in _FRAGMENTS:
        _FRAGMENTS[key] = load_config(path)
    return _FRAGMENTS[key]


_FRAGMENTS: dict[tuple[str, int], Config] = {}


def fitted_note(experiment: Experiment, sequences: list[str]) -> list[str]:
    """What a table's caption says of each fitted variant: where its parameters come from,
    what they were fitted on, and whether the sequences scored here were held out."""
    notes = []
    for path in experiment.fitted:
        fragment = load_fragment(path)
        tuned = fragment.tuned or {}
        for motion in fragment.motion:
            name = fitted_name(motion, path, experiment)
            if not tuned:
                notes.append(f"{name}: parameters from {path}, which does not record what they "
                             "were fitted on")
                continue
            how = (f"fitted by harness tune ({tuned.get('objective', '?')}, "
                   f"{tuned.get('trials', '?')} trials) on {tuned.get('dataset')} "
                   f"{', '.join(tuned.get('train_sequences', []))}")
            held = held_out(tuned, sequences, "it was")
            joint = ": " if held == "held out" else ", "
            notes.append(f"{name}: {how}; scored here on {', '.join(sequences)}{joint}{held}")
    return notes


def held_out(tuned: Mapping[str, Any], sequences: list[str], subject: str) -> str:
    """"held out", or which of `sequences` a fit (`tuned:` record) was tuned on: the words
    every note about a fit uses, so none reports tuned-on sequences without saying so."""
    seen = [s for s in sequences if s in tuned.get("train_sequences", [])]
    if not seen:
        return "held out"
    return (f"INCLUDING {', '.join(seen)}, the sequences {subject} tuned on (not a held-out "
            "result)")


def fitted_variants(config: Config, experiment: Experiment, tracker: dict[str, Any]
                    ) -> list[Variant]:
    """One variant per (fragment, motion model in it): the config's `motion:` parameters of
    the model (what the fit started from), then the fragment's; its `tracker:` over the
    experiment's. The experiment's own `params` (grids of the default variants) stay out."""
    out = []
    for path in experiment.fitted:
        fragment = load_fragment(path)
        for motion, params in fragment.motion.items():
            own = {**config.motion_params(motion), **params}
            out.append(Variant(fitted_name(motion, path, experiment), motion, {}, own,
                               {**tracker, **fragment.tracker}))
    return out


def variants(config: Config, experiment: Experiment) -> list[Variant]:
    """Every motion model times every grid point, in a fixed order; then the fitted ones."""
    out = []
    tracker = {**config.tracker_params(experiment.dataset, experiment.detections),
               **experiment.tracker}  # a list anywhere in the precedence chain is a grid
    for motion in experiment.motion:
        own = {**config.motion_params(motion), **experiment.params.get(motion, {})}
        keys = grid_keys(own) + grid_keys(tracker)
        for m_point in grid_points(own):
            for t_point in grid_points(tracker):
                point = {**m_point, **t_point}
                grid = {k: point[k] for k in keys}
                name = " ".join([motion, *(f"{k}={v}" for k, v in grid.items())])
                out.append(Variant(name, motion, grid, m_point, t_point))
    return out + fitted_variants(config, experiment, tracker)


def _fitted(path: Path, where: str, value: Any) -> tuple[str, ...]:
    """`fitted: FILE` or a list: `harness tune` fragments (relative to the config file), each
    loaded and checked now; a grid in one is an error (a fit is one point)."""
    if value is None:
        return ()
    items = [value] if isinstance(value, str) else expect(path, where, value, (list,),
                                                          "a fragment file or a list of them")
    out = []
    for i, item in enumerate(items):
        key = where if isinstance(value, str) else f"{where}.{i}"
        expect(path, key, item, (str,), "a fragment file (harness tune --out)")
        file = Path(item)
        if not file.is_absolute() and path.is_file():
            file = path.parent / file
        try:
            fragment = load_fragment(str(file))
        except (OSError, ValueError) as exc:
            raise ConfigError(path, f"{key}: {exc}", key) from None
        if not fragment.motion:
            raise ConfigError(path, f"{key}: {file} has no motion: section to fit a variant "
                                    "with", key)
        for motion, params in fragment.motion.items():
            grids = [k for k, v in {**params, **fragment.tracker}.items() if isinstance(v, list)]
            if grids:
                raise ConfigError(path, f"{key}: {file}: {motion}'s {grids[0]!r} is a grid; a "
                                        "fitted variant is one point", key)
        out.append(str(file))
    return tuple(out)


def _names(path: Path, key: str, value: Any, known: list[str] | None = None,
           what: str = "name") -> tuple[str, ...]:
    items = [value] if isinstance(value, str) else expect(path, key, value, (list,),
                                                          "a name or a list of names")
    for i, item in enumerate(items):
        expect(path, f"{key}.{i}", item, (str,), "a name")
        if known is not None and item.lower() not in known:
            raise ConfigError(path, f"{key}: unknown {what} {item!r}; known: {', '.join(known)}",
                              f"{key}.{i}" if not isinstance(value, str) else key)
    return tuple(i.lower() if known is not None else i for i in items)


def _optional(path: Path, key: str, value: Any, types: tuple[type, ...], what: str) -> Any:
    return None if value is None else expect(path, key, value, types, what)


def _embedder(path: Path, key: str, value: Any) -> str | None:
    """A registered embedder's name (or None): a typo otherwise fails only when a run starts
    computing features."""
    from roadtrack.harness.detection.base import EMBEDDERS  # the package registers them

    if _optional(path, key, value, (str,), "a name") is None:
        return None
    if value not in EMBEDDERS:
        raise ConfigError(path, f"{key}: unknown embedder {value!r}; known: "
                                f"{', '.join(sorted(EMBEDDERS))}", key)
    return value


def _one_seed(path: Path, key: str, value: Any, what: str = "a whole number") -> int:
    seed = expect(path, key, value, (int,), what)
    if seed < 0:  # numpy's generators refuse it, but only deep in a run
        raise ConfigError(path, f"{key}: must be >= 0, found {seed}", key)
    return seed


def _seeds(path: Path, where: str, data: dict[str, Any]) -> tuple[int, ...]:
    """`seed: 3`, `seed: [0, 1, 2]` (distinct) or `seeds: N` (0..N-1), one of them."""
    if "seed" in data and "seeds" in data:
        raise ConfigError(path, f"{where}.seeds: give {where}.seed (one, or a list) or "
                                f"{where}.seeds (a count), not both", f"{where}.seeds")
    if "seeds" in data:
        count = expect(path, f"{where}.seeds", data["seeds"], (int,),
                       "a whole number of seeds (seeds 0 to N-1)")
        if count < 1:
            raise ConfigError(path, f"{where}.seeds: must be at least 1, found {count}",
                              f"{where}.seeds")
        return tuple(range(count))
    value = data.get("seed", 0)
    if not isinstance(value, list):
        return (_one_seed(path, f"{where}.seed", value,
                          "a whole number, or a list of distinct ones"),)
    if not value:
        raise ConfigError(path, f"{where}.seed: an empty list of seeds", f"{where}.seed")
    seeds = [_one_seed(path, f"{where}.seed.{i}", v) for i, v in enumerate(value)]
    for i, seed in enumerate(seeds):
        if seed in seeds[:i]:
            raise ConfigError(path, f"{where}.seed: seed {seed} is given twice (a repeat "
                                    "would be identical)", f"{where}.seed.{i}")
    return tuple(seeds)


def check_seeded(path: Path | str, key: str, seeds: tuple[int, ...], spec: str) -> None:
    """Several seeds need detections that take one: otherwise every seed repeats one run.
    An unknown source is left to the check that names it (its own key)."""
    try:
        seeded = len(seeds) < 2 or takes_seed(spec)
    except ValueError:
        return
    if not seeded:
        raise ConfigError(path, f"{key}: {len(seeds)} seeds, but the detections ({spec}) take "
                                "no seed, so every seed would give the same numbers; give one "
                                "seed, or simulated detections (gt-noise)", key)


def parse_experiment(path: Path, name: str, data: Any,
                     option_detections: dict[str, str | None] | None = None) -> Experiment:
    """One experiment; `option_detections`: the datasets' `detections` options (the source
    where the experiment names none)."""
    where = f"experiments.{name}"
    option_detections = option_detections or {}
    expect(path, where, data, (dict,), "a mapping")
    no_unknown(path, where, set(data), EXPERIMENT_KEYS)
    if "dataset" not in data:
        raise ConfigError(path, f"{where}: 'dataset' is required", where)
    dataset = _names(path, f"{where}.dataset", data["dataset"], dataset_names(), "dataset")
    if len(dataset) != 1:
        raise ConfigError(path, f"{where}.dataset: one dataset per experiment", f"{where}.dataset")
    split = data.get("split", "train")
    if split not in ("train", "test"):
        raise ConfigError(path, f"{where}.split: expected train or test, found {split!r}",
                          f"{where}.split")
    missing = data.get("missing", "error")
    if missing not in ("error", "skip"):
        raise ConfigError(path, f"{where}.missing: expected error or skip, found {missing!r}",
                          f"{where}.missing")
    sequences = data.get("sequences")
    motion = _names(path, f"{where}.motion", data.get("motion", "simcai"), sorted(MOTION_MODELS),
                    "motion model")
    detections = _optional(path, f"{where}.detections", data.get("detections"), (str,),
                           "a detection source, e.g. public:det.txt or gt-noise")
    if detections is not None:
        try:
            parse_spec(detections)
        except ValueError as exc:
            raise ConfigError(path, f"{where}.detections: {exc}", f"{where}.detections") from None
    params = expect(path, f"{where}.params", data.get("params") or {}, (dict,),
                    "a mapping of motion model to parameters")
    for model, values in params.items():
        if model not in motion:
            raise ConfigError(path, f"{where}.params: {model!r} is not one of this experiment's "
                                    f"motion models ({', '.join(motion)})",
                              f"{where}.params.{model}")
        expect(path, f"{where}.params.{model}", values, (dict,), "a mapping of parameters")
        check_grid(path, f"{where}.params.{model}", values,
                    lambda model=model, **p: get_motion_model(model, **p))
    tracker = tracker_section(path, f"{where}.tracker", data.get("tracker") or {})
    repeats = expect(path, f"{where}.repeats", data.get("repeats", 1), (int,), "a whole number")
    if repeats < 1:
        raise ConfigError(path, f"{where}.repeats: must be at least 1", f"{where}.repeats")
    min_score = _optional(path, f"{where}.min_score", data.get("min_score"), (int, float),
                          "a number")
    if min_score is not None and math.isnan(min_score):  # NaN keeps no detection at all
        raise ConfigError(path, f"{where}.min_score: must be a number, found NaN",
                          f"{where}.min_score")
    seeds = _seeds(path, where, data)
    spec = detections or option_detections.get(dataset[0])
    if spec is not None:
        check_seeded(path, f"{where}.{'seeds' if 'seeds' in data else 'seed'}", seeds, spec)
    return Experiment(
        name=name, dataset=dataset[0],
        label=_optional(path, f"{where}.label", data.get("label"), (str,), "text") or name,
        split=split,
        sequences=None if sequences is None else _names(path, f"{where}.sequences", sequences),
        missing=missing, motion=motion,
        detections=detections,
        min_score=None if min_score is None else float(min_score),
        seeds=seeds, embedder=_embedder(path, f"{where}.embedder", data.get("embedder")),
        weights=_optional(path, f"{where}.weights", data.get("weights"), (str,), "a file path"),
        repeats=repeats, params={k: dict(v) for k, v in params.items()}, tracker=dict(tracker),
        fitted=_fitted(path, f"{where}.fitted", data.get("fitted")),
    )


def parse_experiments(path: Path, data: Any,
                      option_detections: dict[str, str | None] | None = None
                      ) -> dict[str, Experiment]:
    sections = expect(path, "experiments", data or {}, (dict,),
                      "a mapping of experiment name to its settings")
    out = {}
    for name, section in sections.items():
        name = str(name)
        if name != slug(name) or not name:
            raise ConfigError(path, f"experiments: name {name!r} may hold only letters, digits "
                                    "and = . - +", f"experiments.{name}")
        out[name] = parse_experiment(path, name, section, option_detections)
    return out


def parse_tables(path: Path, data: Any, experiments: dict[str, Experiment]
                 ) -> dict[int, tuple[str, ...]]:
    """`tables: {1: {experiments: [traf]}}`: which experiments feed each paper table."""
    sections = expect(path, "tables", data or {}, (dict,), "a mapping of table number to settings")
    out = {}
    for number, section in sections.items():
        key = f"tables.{number}"
        if number not in TABLE_NUMBERS:
            raise ConfigError(path, f"tables: unknown table {number!r}; the paper has "
                                    f"{', '.join(map(str, TABLE_NUMBERS))}", key)
        expect(path, key, section, (dict,), "a mapping")
        no_unknown(path, key, set(section), {"experiments"})
        names = _names(path, f"{key}.experiments", section.get("experiments", []))
        for name in names:
            if name not in experiments:
                raise ConfigError(path, f"{key}.experiments: no experiment {name!r}; defined: "
                                        f"{', '.join(experiments) or 'none'}",
                                  f"{key}.experiments")
        if not names:
            raise ConfigError(path, f"{key}.experiments: name at least one experiment", key)
        out[int(number)] = names
    return out
