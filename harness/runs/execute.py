"""Execute a run: plan it, run the incomplete units (detections first), collect.

The one path every tracking command takes (`run`, `compare`, `bench --motion`,
`bench --scaling`, `demo`, `table`, `regress`): units go to an executor, each group of them
is tracked and timed by `units.run_group`, and scores come from the files they leave.
"""

from __future__ import annotations

import json
import signal
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import pandas as pd
import yaml

from roadtrack.datasets.atomic import write_text_atomic
from roadtrack.harness.runs.collect import collect
from roadtrack.harness.runs.config import Config
from roadtrack.harness.runs.executors import (
    ExecutorLost,
    Interrupted,
    execute,
    interrupt_within,
)
from roadtrack.harness.runs.experiments import Unit, slug
from roadtrack.harness.runs.fingerprint import fingerprint
from roadtrack.harness.runs.plan import code_hash, plan, resolved, run_folder
from roadtrack.harness.runs.submission import zip_submission
from roadtrack.harness.runs.units import detect_unit, groups_of, is_complete, run_group

MAX_UNITS = 500  # paper.yaml plans 92


@dataclass
class RunOptions:
    executor: str = "process"
    workers: int | None = None
    scheduler: str | None = None
    progress: bool = True
    fresh: bool = False  # redo every unit, even those complete
    only: tuple[str, ...] | None = None  # a subset of the experiments
    # Benchmarks time and need no scores: scoring a 3,000-agent scene costs minutes (and
    # HOTA's dense id matrices more memory than this machine has), none of it timed.
    score: bool = True
    max_units: int = MAX_UNITS  # more units to run than this is refused (a grid typo)
    log: Callable[[str], None] | None = None  # where "N units planned, M to run" goes


@dataclass
class Run:
    folder: Path
    units: list[Unit]
    metrics: pd.DataFrame
    timings: pd.DataFrame
    notes: dict[str, list[str]] = field(default_factory=dict)  # per experiment
    ran: int = 0  # units run now (the others were complete already)
    tables: list[Any] = field(default_factory=list)  # the paper's tables it describes
    records: dict[str, dict[str, Any]] = field(default_factory=dict)  # by unit key
    # metrics_by_class.csv: per class (and class averages) where a dataset has classes
    class_metrics: pd.DataFrame = field(default_factory=pd.DataFrame)
    class_tables: list[Any] = field(default_factory=list)  # per experiment with classes


def _rooted(unit: Unit, folder: Path) -> Unit:
    return replace(unit, outputs=str(folder / unit.outputs), record=str(folder / unit.record))


def _progress(total: int, frames: int, desc: str, enabled: bool) -> Any:
    from tqdm import tqdm

    # disable=None: tqdm draws only on a terminal, so CI logs get no carriage-return spam
    bar = tqdm(total=total, desc=desc, unit="unit",
               disable=None if enabled and total else True, dynamic_ncols=True)
    bar.frames_total = frames
    bar.frames_done = 0
    return bar


def _units_of(item: Any) -> tuple[Unit, ...]:
    return item if isinstance(item, tuple) else (item,)


def _standing(items: list[Any]) -> str:
    """What an interrupted or failed phase leaves: how many units are complete in the run
    folder, so the user knows that rerunning resumes rather than restarts.

    The tracking phase is given every unit still to run, so with the records already in the
    folder its count is the run's; the detection phase tracks none, so it gives no total.
    """
    units = [u for i in items for u in _units_of(i)]
    if not units:
        return "run the same command again to resume"
    folder = Path(units[0].record).parent.parent
    mine = {Path(u.record).name for u in units}
    before = sum(1 for p in (folder / "units").glob("*.json") if p.name not in mine)
    if not all(isinstance(i, tuple) for i in items):  # detections: no unit tracked yet
        return f"{before} units complete in {folder}; run the same command again to resume"
    done = before + sum(is_complete(u) for u in units)
    return (f"{done} of {before + len(units)} units complete in {folder}; run the same "
            "command again to resume")


def _drive(fn: Callable, items: list[Any], options: RunOptions, desc: str) -> list[Any]:
    """Run `fn` on every item (a unit, or a group of units) with a bar of units and frames.

    Ctrl-C or SIGTERM (`Interrupted`) and a lost executor stop the executor first (queued
    units cancelled, workers stopped), then re-raise with what is complete and how to resume:
    the completed units are kept, and the CLI prints that one line instead of a traceback.
    """
    bar = _progress(sum(len(_units_of(i)) for i in items),
                    sum(u.frames for i in items for u in _units_of(i)), desc, options.progress)
    results = []
    stream = execute(fn, items, options.executor, options.workers, options.scheduler)
    try:
        for item, result in stream:
            results.append(result)
            bar.frames_done += sum(u.frames for u in _units_of(item))
            bar.set_postfix_str(f"frames {bar.frames_done}/{bar.frames_total}", refresh=False)
            bar.update(len(_units_of(item)))
    except (KeyboardInterrupt, SystemError) as exc:
        interrupt = interrupt_within(exc)
        if interrupt is None:  # a SystemError of its own: a crash, shown as one
            raise
        _close(stream)  # before counting: no worker may still be writing
        signum = getattr(interrupt, "signum", signal.SIGINT)
        raise Interrupted(f"interrupted: {_standing(items)}", signum) from None
    except ExecutorLost as exc:
        _close(stream)
        raise ExecutorLost(f"{exc}; {_standing(items)}") from None
    finally:
        _close(stream)
        bar.close()
    return results


def _close(stream: Any) -> None:
    """Stop the executor now (a generator's cleanup runs on close), not when it is collected."""
    close = getattr(stream, "close", None)
    if close is not None:
        close()


def execute_run(config: Config, root: Path, out_root: Path, cache_dir: Path | None,
                options: RunOptions) -> Run:
    """Plan, run the incomplete units (detections first, once per input), collect."""
    units, notes = plan(config, root, cache_dir)  # all of them: the folder is the config's
    spec = resolved(config, root, units)
    folder = run_folder(config, spec, out_root)
    if options.only is not None:
        unknown = [n for n in options.only if n not in config.experiments]
        if unknown:
            raise ValueError(f"no experiment {unknown[0]!r}; defined: "
                             f"{', '.join(config.experiments)}")
        units = [u for u in units if u.experiment in options.only]
        notes = {n: notes[n] for n in options.only}
    units = [_rooted(u, folder) for u in units]
    todo = [u for u in units if options.fresh or not is_complete(u)]
    if len(todo) > options.max_units:  # before anything is written
        raise ValueError(f"{len(todo)} units to run ({len(units)} planned) is more than "
                         f"{options.max_units}; check the config's grids, or confirm with "
                         f"--max-units {len(todo)}")
    if options.log is not None:
        options.log(f"{len(units)} units planned, {len(todo)} to run, "
                    f"{len(units) - len(todo)} complete")
    folder.mkdir(parents=True, exist_ok=True)
    write_text_atomic(folder / "config.yaml", yaml.safe_dump(spec, sort_keys=False))
    stamp = {**fingerprint(), "code_hash": code_hash(),
             "created": datetime.now(timezone.utc).isoformat(timespec="seconds")}
    write_text_atomic(folder / "fingerprint.json", json.dumps(stamp, indent=2) + "\n")
    if cache_dir is not None:
        inputs = {(u.dataset, u.sequence, u.split, u.detections, u.seed, u.embedder): u
                  for u in todo}
        _drive(detect_unit, list(inputs.values()), options, "detecting")
    _drive(run_group, groups_of(todo), options, "tracking")
    metrics, timings, records, by_class = collect(config, units, with_scores=options.score)
    run = Run(folder, units, metrics, timings, notes, len(todo), records=records,
              class_metrics=by_class)
    if len(metrics):
        write_text_atomic(folder / "metrics.csv", metrics.to_csv(index=False))  # exact floats
    if len(by_class):
        write_text_atomic(folder / "metrics_by_class.csv", by_class.to_csv(index=False))
    write_text_atomic(folder / "timings.csv", timings.to_csv(index=False))
    for name in {u.experiment for u in units if u.split == "test"}:
        notes[name].extend(_submissions(folder, [u for u in units if u.experiment == name]))
    return run


def _submissions(folder: Path, units: list[Unit]) -> list[str]:
    out = []
    for variant, tag in dict.fromkeys((u.variant, u.seed_tag) for u in units
                                      if u.split == "test"):
        own = [u for u in units if (u.variant, u.seed_tag) == (variant, tag)
               and u.split == "test"]
        data = Path(own[0].outputs).parent
        name = "-".join(["roadtrack", slug(variant), *([tag] if tag else [])])
        archive = zip_submission(data, [u.sequence for u in own], name, data.parts[-3])
        shown = f"{variant} {tag}" if tag else variant
        out.append(f"{shown}: submission for the benchmark server written to "
                   f"{archive.relative_to(folder)} ({', '.join(u.sequence for u in own)})")
    return out
