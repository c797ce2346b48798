"""The flags commands share: one name and one meaning per concept, defined once here.

Every flag defaults to None (or False) so a command can tell what the user gave, and a flag
given where it cannot apply is an error (`refuse`), never silently dropped.
"""

from __future__ import annotations

import argparse
from typing import Any

DEFAULT_RUNS = "results/runs"


def csv_list(text: str) -> list[str]:
    return [s.strip() for s in text.split(",") if s.strip()]


def _items(text: str) -> list[str]:
    """Split at the commas outside brackets and quotes, so 'type_params={car: {tau: 5,
    phi: 9}}' stays one item (and 'max_age=[60,120]' one item, refused as a grid)."""
    items, depth, quote, start = [], 0, "", 0
    for i, c in enumerate(text):
        if quote:
            quote = "" if c == quote else quote
        elif c in "'\"" and text[:i].rstrip()[-1:] in ("=", ",", "[", "{", ":", ""):
            quote = c  # a quoted YAML scalar (an apostrophe inside a word is no quote)
        elif c in "[{":
            depth += 1
        elif c in "]}":
            depth = max(depth - 1, 0)
        elif c == "," and depth == 0:
            items.append(text[start:i])
            start = i + 1
    items.append(text[start:])
    return [s.strip() for s in items if s.strip()]


def key_values(text: str) -> dict[str, Any]:
    """'a=1,b=x' -> {'a': 1, 'b': 'x'} (values read as YAML scalars).

    Bad input is an argparse error naming the item (exit 2), never a YAML traceback. A list
    is refused: on the command line it would be a parameter grid, and grids belong in a
    config file, where their variants are named (docs/experiments.md).
    """
    import yaml

    out = {}
    for item in _items(text):
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {item!r}")
        try:
            parsed = yaml.safe_load(value)
        except yaml.YAMLError as exc:
            problem = getattr(exc, "problem", None) or type(exc).__name__
            raise argparse.ArgumentTypeError(f"{item!r}: {value!r} is not a YAML value "
                                             f"({problem})") from None
        if isinstance(parsed, list):
            raise argparse.ArgumentTypeError(
                f"{item!r}: a list is a parameter grid; grids belong in a config file "
                "(experiments.<name>.tracker or .params, docs/experiments.md)")
        if key.strip() in out:
            raise argparse.ArgumentTypeError(f"{key.strip()!r} is given twice")
        out[key.strip()] = parsed
    return out


def seed_value(text: str) -> int | list[int]:
    """`--seed 3` (one seed) or `--seed 0,1,2` (a list: one run each); the config check says
    what is wrong with the values (negative, repeated), naming the flag."""
    try:
        values = [int(item) for item in csv_list(text)]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number or a comma list of them, "
                                         f"got {text!r}") from None
    if not values:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}")
    return values if "," in text else values[0]


def finite_float(text: str) -> float:
    """A number flag: nan and inf are errors (a NaN threshold silently keeps nothing)."""
    import math

    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def positive_float(text: str) -> float:
    value = finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def flag(dest: str) -> str:
    return "--" + dest.replace("_", "-")


def given(args: argparse.Namespace, dest: str) -> bool:
    value = getattr(args, dest, None)
    return value not in (None, False, {}, [])


def refuse(args: argparse.Namespace, dests: tuple[str, ...] | list[str], why: str) -> None:
    """A ValueError naming the first of `dests` the user gave: it cannot apply here."""
    for dest in dests:
        if given(args, dest):
            raise ValueError(f"{flag(dest)} {why}")


def add_data(p: argparse.ArgumentParser) -> None:
    p.add_argument("--data-root", help="folder holding MOT15/, MOT17/, TRAF/ ... (default: "
                   "$ROADTRACK_DATA, else the config's data_root, else ./data)")
    add_config(p)


CONFIG_HELP = ("harness config file (YAML; docs/experiments.md); repeat it to merge several: "
               "later files override earlier ones key by key, so a fragment (e.g. tuned "
               "motion: {simcai: {tau: 7}}) changes only what it names")


def add_config(p: argparse.ArgumentParser, default: str = "") -> None:
    """`--config FILE`, repeatable: the files in the order given, merged by `load_config`
    (None: none given). `default` names in the help what the command reads without one."""
    p.add_argument("--config", action="append", metavar="FILE",
                   help=CONFIG_HELP + (f" (default {default})" if default else ""))


def add_selection(p: argparse.ArgumentParser) -> None:
    p.add_argument("--dataset", help="dataset name (harness datasets list)")
    p.add_argument("--split", choices=["train", "test"], help="default train")
    p.add_argument("--sequences", type=csv_list, help="comma-separated subset of sequences")
    p.add_argument("--preset", help="synth only: a scene preset (sparse-10 ... extreme-3000), "
                   "the same as --sequences NAME")


def add_detections(p: argparse.ArgumentParser) -> None:
    p.add_argument("--detections", help="NAME[:ARG]: public[:FILE] (the sequence's det/FILE), "
                   "gt-noise[:PRESET] (simulated from gt: maskrcnn-like, clean, noisy), hog, "
                   "maskrcnn; default: the config's, else public where the sequence has det/, "
                   "else gt-noise")
    p.add_argument("--min-score", type=finite_float, help="drop detections scoring below this")
    p.add_argument("--embedder", help="appearance features for the tracker's cosine term "
                   "(cnn, hist); weight it with --tracker-param lambda_appearance=0.3")
    p.add_argument("--weights", help="weights file of the detector (maskrcnn)")
    p.add_argument("--seed", type=seed_value, help="seed of simulated detections (default 0); "
                   "a comma list (0,1,2) runs each, for error bars")
    p.add_argument("--seeds", type=int, metavar="N", help="run seeds 0 to N-1 of simulated "
                   "detections, for error bars (instead of --seed)")
    p.add_argument("--fps", type=positive_float, help="frame rate where the files have none "
                   "(TRAF)")


def add_cache(p: argparse.ArgumentParser, no_cache: bool = True) -> None:
    p.add_argument("--cache-dir", help="detection and feature cache (default: "
                   "$ROADTRACK_CACHE, else the config's cache_dir, else results/cache)")
    if no_cache:
        p.add_argument("--no-cache", action="store_true", help="compute detections afresh, "
                       "store nothing")


def add_tracking(p: argparse.ArgumentParser, motion_default: str = "") -> None:
    p.add_argument("--motion", type=csv_list, help="motion model(s), e.g. simcai or "
                   "constvel,simcai" + (f" (default {motion_default})" if motion_default else ""))
    p.add_argument("--motion-param", type=key_values, metavar="[MODEL.]K=V,...",
                   help="motion model parameters: simcai.tau=10 for one model, tau=10 for every "
                   "model given (see the model's docstring)")
    p.add_argument("--tracker-param", type=key_values, metavar="K=V,...",
                   help="tracker parameters, e.g. n_init=3,max_age=30 (trackers/tracker.py)")
    p.add_argument("--repeats", type=int, help="timed passes per unit after a warm-up pass "
                   "(median FPS; default 1, bench 3)")


def add_executor(p: argparse.ArgumentParser, default: str = "process",
                 fresh: bool = True) -> None:
    from roadtrack.harness.runs.executors import EXECUTORS

    p.add_argument("--executor", choices=EXECUTORS, default=default,
                   help=f"serial, process (a pool over units) or dask (default {default})")
    p.add_argument("--workers", type=int, help="processes (default: the cores this process "
                   "may use)")
    p.add_argument("--scheduler", help="Dask scheduler address, tcp://host:port (default with "
                   "--executor dask: a LocalCluster on this machine)")
    if fresh:
        p.add_argument("--fresh", action="store_true", help="rerun units already complete")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--max-units", type=int, help="refuse to run more units than this "
                   "(default 500, harness/runs/execute.py): a grid typo can expand to thousands")
    p.add_argument("--out", default=DEFAULT_RUNS, help="folder the run folders go under "
                   f"(<out>/<config>-<hash>/; default {DEFAULT_RUNS})")


def add_json(p: argparse.ArgumentParser, what: str) -> None:
    p.add_argument("--json", metavar="PATH", help=f"also write {what} as JSON to PATH")
