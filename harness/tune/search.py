"""`tune()`: the seeded, resumable search, then the held-out report.

The study lives in `<tune_dir>/<motion>-<dataset>-<objective>-<hash>/study.db` (SQLite). The
hash covers everything the trial values depend on: the model, dataset, data split, train
sequences and the fingerprint of their data, the objective, the search space, the starting
parameters (the config's), the detections (source per sequence, the detector's fingerprint,
seeds, min_score), the frame rate, and the sampler's seed. The same command therefore finds
the same study and runs only the trials missing to reach `trials`; anything else is a new
folder. Test sequences are not in the hash: they are never searched on, only reported.

Determinism: trials run one after the other; trial n is sampled by a TPE sampler seeded from
(seed, n), so the same command gives the same trials, bit for bit, whether it ran in one go
or was interrupted and resumed. Trial 0 is the defaults (the config's `motion:` values, else
the constructor's; the tracker's as a plain run resolves them), so the best of the search is
never worse on the train sequences than where it started. The best is taken over the first
`trials` complete trials, so it depends on `trials` only, not on how many the study holds.
"""

from __future__ import annotations

import datetime
import hashlib
import json
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from roadtrack.harness.runs.gt_split import (
    DATA_SPLIT,
    load_with_gt,
    open_dataset,
    sequence_names,
)
from roadtrack.harness.tune.objectives import (
    BASELINE,
    TRACKING_METRICS,
    Objective,
    PredictionData,
    TrackingData,
    parse_objective,
)
from roadtrack.harness.tune.space import (
    Dimension,
    defaults_params,
    motion_class,
    no_grid,
    search_space,
    split_params,
    suggest,
)

DEFAULT_TUNE_DIR = "results/tune"
NEEDS_GT = "tuning and its report score against gt"
STUDY_NAME = "tune"
SPEC_VERSION = 1


def trial_seed(seed: int, number: int) -> int:
    """The sampler seed of the trial after `number` complete ones."""
    import numpy as np

    return int(np.random.SeedSequence([int(seed), int(number)]).generate_state(1)[0])


def spec_hash(spec: dict[str, Any]) -> str:
    text = json.dumps(spec, sort_keys=True, default=str, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:10]


def study_folder(tune_dir: str | Path, motion: str, dataset: str, objective: Objective,
                 spec: dict[str, Any]) -> Path:
    return Path(tune_dir) / f"{motion}-{dataset}-{objective.slug}-{spec_hash(spec)}"


def config_detections(config: Any, dataset: str) -> tuple[str | None, str]:
    """The config's detection source for the dataset: its `datasets.<name>.detections`, else
    the one its experiments on the dataset all name; (None, why) when it names none."""
    own = config.options(dataset).detections
    if own:
        return own, f"the config's datasets.{dataset}.detections"
    specs = sorted({e.detections for e in config.experiments.values()
                    if e.dataset == dataset and e.detections})
    if len(specs) > 1:
        raise ValueError(f"the config's experiments on {dataset} use several detection sources "
                         f"({', '.join(specs)}): give --detections")
    if specs:
        return specs[0], f"the config's experiments on {dataset}"
    return None, ""


def _detections(config: Any, ds: Any, seqs: list[Any], given: str | None, seeds: int
                ) -> tuple[dict[str, str], str | None, str]:
    """(source per sequence, the source the tracker thresholds are chosen by, its origin)."""
    from roadtrack.harness.detection.stage import default_detections, parse_spec
    from roadtrack.harness.runs.experiments import takes_seed

    where = "--detections"
    if given is None:
        given, where = config_detections(config, ds.name)
    where = where or "the default: public where a sequence has det files, else gt-noise"
    specs = {s.name: given or default_detections(s) for s in seqs}
    for name, spec in specs.items():
        parse_spec(spec)  # an unknown source: a ValueError naming the known ones
        if seeds > 1 and not takes_seed(spec):
            raise ValueError(f"--seeds {seeds}: the detections of {name} ({spec}) take no "
                             "seed, so every seed would give the same numbers; give --seeds 1 "
                             "or simulated detections (--detections gt-noise)")
    return specs, given, where


def _show_score(value: float | None) -> str:
    """min_score as a person reads it: MOT's "score > 0" bound is the float above 0."""
    import numpy as np

    if value is None:
        return "none"
    for bound in (0.0, 0.1):
        if value == float(np.nextafter(bound, 1.0)):
            return f"> {bound:g}"
    return f"{value:g}"


def _check_start(motion: str, motion_base: dict[str, Any], tracker_base: dict[str, Any],
                 tracking: bool) -> None:
    """The starting parameters build a model and a tracker (a bad config value shows now)."""
    from roadtrack.trackers.motion import get_motion_model

    get_motion_model(motion, **motion_base)
    if tracking:
        from roadtrack.harness.runs.track import make_tracker

        make_tracker(motion, motion_base, tracker_base)


def command_line(motion: str, dataset: str, train: Sequence[str], test: Sequence[str],
                 objective: Objective, trials: int, seed: int, params: Sequence[str] | None,
                 config: Any, data_root: Any, detections: str | None, seeds: int | None,
                 min_score: float | None, fps: float | None, out: Any = None) -> str:
    """The command that reproduces a tune (in canonical form: the fragment's header)."""
    import shlex

    from roadtrack.harness.runs.config import Config

    parts = ["harness", "tune", "--motion", motion, "--dataset", dataset,
             "--train-sequences", ",".join(train)]
    if test:
        parts += ["--test-sequences", ",".join(test)]
    parts += ["--objective", objective.label, "--trials", str(trials), "--seed", str(seed)]
    if params:
        parts += ["--params", ",".join(params)]
    configs = config.paths if isinstance(config, Config) else (
        [] if config is None else [config] if isinstance(config, (str, Path)) else config)
    for c in configs:
        parts += ["--config", str(c)]
    for flag, value in (("--data-root", data_root), ("--detections", detections),
                        ("--seeds", seeds), ("--min-score", min_score), ("--fps", fps),
                        ("--out", out)):
        if value is not None:
            parts += [flag, str(value)]
    return " ".join(shlex.quote(p) for p in parts)


def _best(trials: list[Any], objective: Objective) -> Any:
    best = trials[0]
    for t in trials[1:]:
        if objective.better(t.value, best.value):
            best = t
    return best


def finished(study: Any) -> list[Any]:
    """The trials that count towards `trials`, by number: complete ones and infeasible ones
    (pruned: their parameters did not build a model or tracker)."""
    import optuna

    states = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED)
    return sorted(study.get_trials(deepcopy=False, states=states), key=lambda t: t.number)


def _complete(trials: list[Any]) -> list[Any]:
    import optuna

    return [t for t in trials if t.state == optuna.trial.TrialState.COMPLETE]


Scorer = Callable[[dict[str, Any], dict[str, Any]], dict[str, Any]]


def run_study(db: Path, objective: Objective, dims: list[Dimension], trials: int, seed: int,
              score: Scorer, spec: dict[str, Any],
              check: Callable[[dict[str, Any], dict[str, Any]], None] | None = None,
              progress: Callable[[str], None] | None = print) -> tuple[Any, list[Any], int]:
    """Create or resume the study in `db` and run the trials missing to reach `trials`, one
    at a time (ask and tell). `score(motion_values, tracker_values)` scores one trial's
    searched values; `check(...)` raises a ValueError where they build no model or tracker
    (SimCAI's d_pub <= d_soc): such a trial is recorded as pruned (infeasible), which TPE
    ranks below every complete one. Returns the study, its first `trials` finished trials
    and how many ran now."""
    import math

    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    db.parent.mkdir(parents=True, exist_ok=True)
    storage = optuna.storages.RDBStorage(f"sqlite:///{db.resolve()}")
    study = optuna.create_study(storage=storage, study_name=STUDY_NAME, load_if_exists=True,
                                direction=objective.direction,
                                sampler=optuna.samplers.TPESampler(seed=trial_seed(seed, 0)))
    own = json.loads(json.dumps(spec, default=str))
    if "spec" not in study.user_attrs:
        study.set_user_attr("spec", own)
    elif spec_hash(study.user_attrs["spec"]) != spec_hash(own):
        raise ValueError(f"{db}: this study was made for other settings; remove its folder "
                         "or tune in another --tune-dir")
    done = finished(study)
    if progress is not None:
        progress(f"  study {db}: {len(done)} finished trial{'s' if len(done) != 1 else ''}, "
                 f"{max(trials - len(done), 0)} to run (sampler seed {seed})")
    waiting = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.WAITING,))
    if len(done) < trials and not any(t.user_attrs.get("defaults")
                                      for t in _complete(done) + waiting):
        study.enqueue_trial(defaults_params(dims), user_attrs={"defaults": True})

    ran = 0
    complete = _complete(done)
    best: Any = _best(complete, objective) if complete else None
    while len(done) < trials:
        study.sampler = optuna.samplers.TPESampler(seed=trial_seed(seed, len(done)))
        start = time.perf_counter()
        trial = study.ask()
        defaults = bool(trial.user_attrs.get("defaults"))
        try:
            motion_values, tracker_values = suggest(trial, dims, defaults)
            try:
                if check is not None:
                    check(motion_values, tracker_values)
            except ValueError as exc:
                if defaults:
                    raise
                trial.set_user_attr("infeasible", str(exc))
                study.tell(trial, state=optuna.trial.TrialState.PRUNED)
                value = None
            else:
                scores = score(motion_values, tracker_values)
                value = float(scores[objective.key])
                if not math.isfinite(value):
                    raise ValueError(f"trial {trial.number}: {objective.label} is {value} "
                                     f"with {trial.params}")
                trial.set_user_attr("scores", {k: v for k, v in scores.items()
                                               if k != "per_seed"})
                study.tell(trial, value)
        except BaseException:  # Ctrl-C included: the trial is failed, a rerun redoes it
            study.tell(trial, state=optuna.trial.TrialState.FAIL)
            raise
        ran += 1
        done = finished(study)
        last = next(t for t in done if t.number == trial.number)
        if value is not None and (best is None or objective.better(value, best.value)):
            best = last
        if progress is not None:
            why = last.user_attrs.get("infeasible", "")
            what = f"{objective.label} {value:.4f}" if value is not None else \
                f"infeasible ({why[:60] + '...' if len(why) > 60 else why})"
            tag = "  (defaults)" if defaults else ""
            progress(f"  trial {len(done):>3}/{trials}  {what}  best {best.value:.4f} (trial "
                     f"{best.number})  {time.perf_counter() - start:.1f} s{tag}")
    return study, done[:trials], ran


def tune(motion: str, dataset: str, train: Sequence[str], test: Sequence[str] | None = None,
         objective: str | Objective = "prediction", trials: int = 20, *, seed: int = 0,
         params: Sequence[str] | None = None, config: Any = None, data_root: Any = None,
         detections: str | None = None, seeds: int | None = None,
         min_score: float | None = None, fps: float | None = None, cache_dir: Any = None,
         tune_dir: str | Path = DEFAULT_TUNE_DIR, out: str | Path | None = None,
         json_path: str | Path | None = None, command: str | None = None,
         progress: Callable[[str], None] | None = print) -> dict[str, Any]:
    """Tune `motion`'s parameters (and, for MOTA/IDF1/HOTA, the tracker's) on the `train`
    sequences of `dataset`, then score the best, the defaults and constvel on train and on the
    held-out `test` sequences. Writes `<folder>/study.db`, `tune.json` and `best.yaml` (and
    `out`, `json_path` where given); returns what tune.json holds.

    `config`: paths as `load_config` takes them (None, a path, a list) or a loaded Config.
    `cache_dir`: the detection cache (None: $ROADTRACK_CACHE, else the config's, else
    results/cache; False: no cache). Bad input is a ValueError saying what is wrong."""
    from roadtrack.harness.runs.plan import input_fingerprint
    from roadtrack.harness.tune.report import write_outputs

    obj = objective if isinstance(objective, Objective) else parse_objective(objective)
    given_min_score = min_score
    motion = motion.lower()
    motion_class(motion)  # unknown: the known ones
    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise ValueError(f"--trials must be a whole number >= 1, got {trials!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"--seed must be a whole number >= 0, got {seed!r}")
    if not obj.tracking:
        for flag, value in (("--detections", detections), ("--seeds", seeds),
                            ("--min-score", min_score)):
            if value is not None:
                raise ValueError(f"{flag} applies to the tracking objectives "
                                 f"({', '.join(TRACKING_METRICS)}): prediction:k scores the "
                                 "motion model on gt alone")
    n_seeds = 1 if seeds is None else seeds
    if isinstance(n_seeds, bool) or not isinstance(n_seeds, int) or n_seeds < 1:
        raise ValueError(f"--seeds must be a whole number >= 1, got {seeds!r}")
    train = sequence_names("--train-sequences", train)
    test = sequence_names("--test-sequences", test)
    if not train:
        raise ValueError("--train-sequences: name at least one sequence to tune on")
    overlap = [n for n in test if n in train]
    if overlap:
        raise ValueError(f"{overlap[0]} is in both --train-sequences and --test-sequences: a "
                         "held-out sequence must not be tuned on")

    cfg, ds, root, fps = open_dataset(config, dataset, data_root, fps, {
        "--train-sequences": train, "--test-sequences": test})
    train_seqs = load_with_gt(ds, root, train, fps, NEEDS_GT)

    motion_base = no_grid(f"motion.{motion}", cfg.motion_params(motion))
    specs: dict[str, str] | None = None
    tracker_base: dict[str, Any] = {}
    det_note = ""
    cache = None
    if obj.tracking:
        from roadtrack.harness.detection.cache import StageCache, resolve_cache_dir
        from roadtrack.harness.detection.stage import detector_for

        specs, chosen, det_note = _detections(cfg, ds, train_seqs, detections, n_seeds)
        min_score = min_score if min_score is not None else cfg.min_score(ds.name)
        tracker_base = no_grid("tracker", cfg.tracker_params(ds.name, chosen))
        if cache_dir is not False:
            cache = StageCache(resolve_cache_dir(cache_dir, cfg.cache_dir))
    dims = search_space(motion, obj.tracking, params, motion_base, tracker_base)
    _check_start(motion, motion_base, tracker_base, obj.tracking)

    spec: dict[str, Any] = {
        "version": SPEC_VERSION, "motion": motion, "dataset": ds.name, "data_split": DATA_SPLIT,
        "train": train, "objective": obj.label, "fps": fps,
        "search": {d.name: d.describe() for d in dims}, "motion_start": motion_base,
        "inputs": {s.name: input_fingerprint(s) for s in train_seqs},
        "sampler": {"name": "TPESampler", "seed": seed},
    }
    if obj.tracking:
        assert specs is not None
        spec.update({
            "tracker_start": tracker_base, "detections": specs, "seeds": n_seeds,
            "min_score": min_score,
            "detectors": {f"{n}/{s}": detector_for(specs[n], s).fingerprint()
                          for n in train for s in range(n_seeds)},
        })
    folder = study_folder(tune_dir, motion, ds.name, obj, spec)
    db = folder / "study.db"
    if command is None:
        command = command_line(motion, ds.name, train, test, obj, trials, seed, params, cfg,
                               data_root, detections, seeds, given_min_score, fps, out)

    def make_data(seqs: list[Any]) -> PredictionData | TrackingData:
        if not obj.tracking:
            return PredictionData(seqs, obj.horizon or 0)
        own, _, _ = _detections(cfg, ds, seqs, detections, n_seeds)
        return TrackingData(seqs, own, n_seeds, min_score, cache)

    say = progress or (lambda line: None)
    what = f"{len(dims)} parameter{'s' if len(dims) > 1 else ''}"
    if len(dims) <= 8:
        what += f" ({', '.join(d.name for d in dims)})"
    say(f"tune {motion} on {ds.name}: {obj.label} ({obj.direction}), {what}; "
        f"train (tuned on) {', '.join(train)}"
        + (f"; test (held out) {', '.join(test)}" if test else "; no held-out test sequences"))
    if obj.tracking:
        assert specs is not None
        say(f"  detections {', '.join(sorted(set(specs.values())))} ({det_note}), "
            f"{n_seeds} seed{'s' if n_seeds > 1 else ''}, min_score {_show_score(min_score)}")
    train_data = make_data(train_seqs)

    def score(motion_values: dict[str, Any], tracker_values: dict[str, Any]) -> dict[str, Any]:
        return train_data.scores(motion, {**motion_base, **motion_values},
                                 {**tracker_base, **tracker_values})

    def check(motion_values: dict[str, Any], tracker_values: dict[str, Any]) -> None:
        _check_start(motion, {**motion_base, **motion_values},
                     {**tracker_base, **tracker_values}, obj.tracking)

    study, done, ran = run_study(db, obj, dims, trials, seed, score, spec, check, progress)
    best = _best(_complete(done), obj)
    best_motion, best_tracker = split_params(dims, best.params)

    candidates = {
        "tuned": (motion, {**motion_base, **best_motion}, {**tracker_base, **best_tracker}),
        "defaults": (motion, motion_base, tracker_base),
        BASELINE: (BASELINE, {}, tracker_base),
    }
    sets = {"train": train_data}
    if test:
        sets["test"] = make_data(load_with_gt(ds, root, test, fps, NEEDS_GT))
    scores = {label: {name: data.scores(m, mp, tp) for name, (m, mp, tp) in candidates.items()}
              for label, data in sets.items()}
    tuned_train = scores["train"]["tuned"][obj.key]
    if tuned_train != best.value:
        import warnings

        warnings.warn(f"the best trial's {obj.label} was {best.value!r}; scored again it is "
                      f"{tuned_train!r} (the objective is not deterministic)", stacklevel=2)

    result: dict[str, Any] = {
        "command": command, "date": datetime.datetime.now().isoformat(timespec="seconds"),
        "folder": str(folder), "study": str(db), "hash": folder.name.rsplit("-", 1)[-1],
        "motion": motion, "dataset": ds.name, "data_split": DATA_SPLIT,
        "split": {"train": train, "test": test},
        "objective": obj.label, "direction": obj.direction, "trials": trials,
        "trials_run": ran, "trials_in_study": len(finished(study)),
        "infeasible": sum(1 for t in done if t.value is None), "seed": seed,
        "search": {d.name: d.describe() for d in dims},
        "start": {d.name: d.start for d in dims},
        "best_trial": best.number, "best_value": best.value,
        "best_params": {d.name: d.cast(best.params[d.name]) for d in dims
                        if d.name in best.params},
        "motion_params": best_motion,
        "tracker_params": best_tracker if obj.tracking else None,
        "detections": specs, "seeds": n_seeds if obj.tracking else None,
        "min_score": min_score if obj.tracking else None,
        "scores": scores,
    }
    write_outputs(result, cfg, folder, out, json_path)
    return result
