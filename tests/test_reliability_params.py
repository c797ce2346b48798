"""Parameter reliability (the fault-injection report): every bad parameter value is an error
at load or parse time that names it, on both paths the report names (a config file and the
command line), never a silently different result or a traceback from deep inside a run.

Each test names the item of the report it pins down; all of them failed on b8cbb56.
"""

from __future__ import annotations

import math
import typing
from dataclasses import fields
from pathlib import Path

import pytest

from roadtrack.datasets.textio import DataError
from roadtrack.harness.cli import main
from roadtrack.harness.cli.options import key_values
from roadtrack.harness.runs.config import load_config
from roadtrack.trackers.motion import MOTION_MODELS, get_motion_model
from roadtrack.trackers.tracker import TrackerConfig

# Four lines of a config with one experiment that needs no data root; what a test adds to the
# experiment starts on line 5.
BASE = "experiments:\n  e:\n    dataset: synth\n    sequences: [sparse-10]\n"
SHORT = ["run", "--dataset", "synth", "--sequences", "sparse-10", "--executor", "serial",
         "--no-progress", "--no-cache", "--motion"]  # the motion model(s) come next


def _config(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    return path


def _load_error(tmp_path: Path, text: str) -> DataError:
    with pytest.raises(DataError) as info:
        load_config(_config(tmp_path, text))
    return info.value


def _cli(args: list[str], tmp_path: Path, capsys) -> tuple[int, str]:
    """(exit status, stderr) of `harness ...`; argparse errors exit through SystemExit."""
    try:
        rc = main([*args, "--out", str(tmp_path / "runs")])
    except SystemExit as exc:
        rc = exc.code
    return rc, capsys.readouterr().err


def _hints(obj: object) -> dict[str, object]:
    hints = typing.get_type_hints(obj)
    hints.pop("return", None)
    return hints


def _numeric(hint: object) -> bool:
    args = typing.get_args(hint) or (hint,)
    return any(a in (int, float) for a in args)


def _numeric_params() -> list[tuple[str, str]]:
    """(owner, parameter) of every number a user can set: tracker and motion models."""
    out = [("tracker", f.name) for f in fields(TrackerConfig)
           if _numeric(_hints(TrackerConfig)[f.name])]
    for name, cls in sorted(MOTION_MODELS.items()):
        hints = _hints(cls.__init__)
        out += [(name, p) for p, h in hints.items() if _numeric(h)]
    return out


def _build(owner: str, **params: object) -> object:
    return TrackerConfig(**params) if owner == "tracker" else get_motion_model(owner, **params)


# -- 1. non-finite numbers --------------------------------------------------------------------

@pytest.mark.parametrize(("owner", "param"), _numeric_params())
def test_item1_nan_is_an_error_for_every_number(owner: str, param: str) -> None:
    """Item 1: NaN (and inf, except min_score whose -inf default means "no cut") is refused by
    every numeric tracker and motion parameter, with a message naming it and the value."""
    with pytest.raises(ValueError, match=rf"\b{param} must be .*got nan"):
        _build(owner, **{param: math.nan})
    if (owner, param) == ("tracker", "min_score"):
        assert TrackerConfig(min_score=-math.inf).min_score == -math.inf
        return
    for inf in (math.inf, -math.inf):
        with pytest.raises(ValueError, match=rf"\b{param} must be .*got -?inf"):
            _build(owner, **{param: inf})


def test_item1_nan_max_cost_in_a_config_names_the_key_and_line(tmp_path: Path) -> None:
    """Item 1, config path: `max_cost: .nan` (MOTA 3.5 instead of 90.7) and a NaN motion
    parameter are load errors pointing at their own line."""
    error = _load_error(tmp_path, BASE + "    tracker:\n      max_cost: .nan\n")
    assert error.line == 6 and "experiments.e.tracker: max_cost must be" in str(error)
    error = _load_error(tmp_path, BASE + "    motion: simcai\n    params:\n"
                                         "      simcai: {eps: 0.2, tau: .inf}\n")
    assert error.line == 7 and "tau must be a finite number > 0 or null, got inf" in str(error)
    error = _load_error(tmp_path, "tracker:\n  gate: .nan\n")
    assert error.line == 2 and "gate" in str(error)
    error = _load_error(tmp_path, BASE + "    min_score: .nan\n")
    assert error.line == 5 and "min_score" in str(error)


def test_item1_nan_on_the_command_line_is_exit_2(tmp_path: Path, capsys) -> None:
    """Item 1, command-line path: `--tracker-param max_cost=.nan` ran to exit 0; now exit 2."""
    rc, err = _cli([*SHORT, "constvel", "--tracker-param", "max_cost=.nan"], tmp_path, capsys)
    assert rc == 2 and "harness run: error: --tracker-param: max_cost must be" in err
    rc, err = _cli([*SHORT, "rvo", "--motion-param", "time_horizon=.inf"],
                   tmp_path, capsys)
    assert rc == 2 and "time_horizon must be a finite number > 0, got inf" in err


# -- 2. wrong types and ranges ----------------------------------------------------------------

@pytest.mark.parametrize(("owner", "params", "expected"), [
    ("tracker", {"max_age": 1.5}, "max_age must be an integer >= 0, got 1.5"),
    ("tracker", {"n_init": True}, "n_init must be an integer >= 1, got True"),
    ("tracker", {"n_init": 1.5}, "n_init must be an integer >= 1, got 1.5"),
    ("tracker", {"use_numba": "maybe"}, "use_numba must be true or false, got 'maybe'"),
    ("tracker", {"gate": -3}, "gate must be a finite number > 0, got -3"),
    ("tracker", {"gate": "abc"}, "gate must be a finite number > 0, got 'abc'"),
    ("tracker", {"max_cost": 3.0}, "max_cost must be a finite number in [0, 2], got 3.0"),
    ("tracker", {"high_score": "high"}, "high_score must be a finite number or null"),
    ("tracker", {"motion_max_misses": 2.5}, "motion_max_misses must be an integer >= 0 or null"),
    ("tracker", {"output": 1}, "output must be one of 'detection', 'filter', got 1"),
    ("rvo", {"max_neighbors": 2.5}, "rvo: max_neighbors must be an integer >= 0, got 2.5"),
    ("rvo", {"radius_factor": True}, "rvo: radius_factor must be a finite number >= 0"),
    ("simcai", {"use_numba": "maybe"}, "simcai: use_numba must be true or false"),
    ("simcai", {"phi": 120}, "simcai: phi must be a finite number in [0, 90] or null, got 120"),
    ("simcai", {"max_candidates": False}, "simcai: max_candidates must be an integer >= 0 or"),
    ("simcai", {"type_params": {"car": {"tau": "5"}}}, "['car']['tau'] is '5'"),
    ("socialforce", {"potential": 3}, "potential must be one of 'elliptical', 'circular'"),
    ("socialforce", {"type_params": {"car": {"radius_factor": True}}}, "is True"),
])
def test_item2_wrong_types_and_ranges_are_errors(owner: str, params: dict,
                                                  expected: str) -> None:
    """Item 2: each parameter is checked by its declared type (int: no float or bool; bool:
    only true/false; float: no bool; str choices) and range; the error names the parameter,
    the value and what is expected."""
    with pytest.raises(ValueError) as info:
        _build(owner, **params)
    assert expected in str(info.value)


def test_item2_every_number_declares_a_range_and_the_used_values_pass() -> None:
    """Item 2: ranges are declared beside every numeric field and constructor parameter, and
    the values the configs and tests use (ints for floats, None where optional) still pass."""
    for f in fields(TrackerConfig):
        if _numeric(_hints(TrackerConfig)[f.name]):
            assert f.metadata.get("check") is not None, f.name
    for name, cls in MOTION_MODELS.items():
        for param, hint in _hints(cls.__init__).items():
            if _numeric(hint):
                assert param in cls.checks, (name, param)
        get_motion_model(name)
    TrackerConfig(n_init=1, max_age=0, gate=3, max_cost=0.99, high_score=0.5, birth_score=0.85,
                  min_score=-1, motion_max_misses=None, iou_buffer=0.1, fuse_score=True)
    get_motion_model("simcai", tau=3, phi=45, eps=0.5, max_candidates=None, use_numba=False,
                     type_params={"car": {"tau": 1e9}})
    get_motion_model("socialforce", potential="circular", neighbor_dist=2.0, max_speed_factor=100)


def test_item2_wrong_types_in_a_config_and_on_the_command_line(tmp_path: Path,
                                                               capsys) -> None:
    """Item 2, both paths: `max_age: 1.5`, `n_init: true` in a config are load errors at their
    line; `--tracker-param n_init=1.5` and `use_numba=maybe` are exit 2."""
    error = _load_error(tmp_path, BASE + "    tracker:\n      gate: 3\n      max_age: 1.5\n")
    assert error.line == 7 and "max_age must be an integer >= 0, got 1.5" in str(error)
    error = _load_error(tmp_path, "tracker: {n_init: true}\n" + BASE)
    assert error.line == 1 and "n_init must be an integer >= 1, got True" in str(error)
    for item, expected in (("n_init=1.5", "n_init must be an integer >= 1, got 1.5"),
                           ("use_numba=maybe", "use_numba must be true or false")):
        rc, err = _cli([*SHORT, "constvel", "--tracker-param", item], tmp_path, capsys)
        assert rc == 2 and expected in err, err


# -- 3. values that never parse -----------------------------------------------------------

def test_item3_a_string_gate_is_an_error_not_a_numba_typing_error(tmp_path: Path,
                                                                  capsys) -> None:
    """Item 3: `gate: abc` reached numba (TypingError traceback); now a load error at its line
    and exit 2 on the command line."""
    error = _load_error(tmp_path, BASE + "    tracker: {gate: abc}\n")
    assert error.line == 5 and "gate must be a finite number > 0, got 'abc'" in str(error)
    rc, err = _cli([*SHORT, "constvel", "--tracker-param", "gate=abc"], tmp_path, capsys)
    assert rc == 2 and "--tracker-param: gate must be" in err


@pytest.mark.parametrize(("value", "expected"), [
    ("max_age=[60,120]", "'max_age=[60,120]': a list is a parameter grid; grids belong in a "
                         "config file"),
    ("max_age=[60", "'max_age=[60': '[60' is not a YAML value"),
    ("gate=@x", "'gate=@x': '@x' is not a YAML value"),
])
def test_item3_unparsable_or_grid_values_on_the_command_line(value: str, expected: str,
                                                             tmp_path: Path, capsys) -> None:
    """Item 3: an unparsable `--tracker-param` value raised a yaml ParserError traceback, and
    a list was cut at its comma; both are now argparse errors (exit 2) naming the item."""
    rc, err = _cli([*SHORT, "constvel", "--tracker-param", value], tmp_path, capsys)
    assert rc == 2 and f"argument --tracker-param: {expected}" in err, err
    rc, err = _cli([*SHORT, "constvel", "--motion-param", value.replace("max_age", "constvel.x")],
                   tmp_path, capsys)
    assert rc == 2 and "argument --motion-param" in err
    # commas inside brackets no longer split an item: a mapping value stays whole
    assert key_values("simcai.type_params={car: {tau: 5, phi: 9}},simcai.eps=0.1") == {
        "simcai.type_params": {"car": {"tau": 5, "phi": 9}}, "simcai.eps": 0.1}


# -- 4. duplicate keys ------------------------------------------------------------------------

def test_item4_duplicate_keys_are_errors_naming_both_lines(tmp_path: Path, capsys) -> None:
    """Item 4: a key given twice (an experiment defined twice dropped one) is an error at any
    level, naming the key and both lines; YAML merge keys may still override."""
    text = BASE + "  e:\n    dataset: synth\n"
    error = _load_error(tmp_path, text)
    assert error.line == 5 and "duplicate key 'experiments.e' (lines 2 and 5)" in str(error)
    error = _load_error(tmp_path, BASE + "    tracker:\n      max_age: 60\n      n_init: 2\n"
                                         "      max_age: 90\n")
    assert error.line == 8 and "'experiments.e.tracker.max_age' (lines 6 and 8)" in str(error)
    error = _load_error(tmp_path, "tracker: {gate: 2, gate: 3}\n")
    assert error.line == 1 and "duplicate key 'tracker.gate'" in str(error)
    rc, err = _cli(["run", "--config", str(_config(tmp_path, text))], tmp_path, capsys)
    assert rc == 2 and "bad.yaml:5: duplicate key 'experiments.e'" in err
    merged = load_config(_config(tmp_path, BASE + "    tracker: {<<: {max_age: 60, n_init: 2}, "
                                                  "max_age: 90}\n"))
    assert merged.experiments["e"].tracker == {"max_age": 90, "n_init": 2}


# -- 5. seed and embedder ---------------------------------------------------------------------

def test_item5_seed_and_embedder_are_checked_at_load(tmp_path: Path, capsys) -> None:
    """Item 5: `seed: -1` and `embedder: bogus` failed deep in a run, naming no file or key;
    now load errors at their line (the embedder's listing the registered ones), and exit 2
    naming the flag on the command line."""
    error = _load_error(tmp_path, BASE + "    seed: -1\n")
    assert error.line == 5 and "experiments.e.seed: must be >= 0, found -1" in str(error)
    error = _load_error(tmp_path, BASE + "    seed: 1\n    embedder: bogus\n")
    assert error.line == 6 and str(error).endswith(
        "experiments.e.embedder: unknown embedder 'bogus'; known: cnn, hist")
    assert load_config(_config(tmp_path, BASE + "    embedder: hist\n")).experiments[
        "e"].embedder == "hist"
    rc, err = _cli([*SHORT, "constvel", "--seed", "-1"], tmp_path, capsys)
    assert rc == 2 and "harness run: error: --seed: must be >= 0, found -1" in err
    rc, err = _cli([*SHORT, "constvel", "--embedder", "bogus"], tmp_path, capsys)
    assert rc == 2 and "harness run: error: --embedder: unknown embedder 'bogus'" in err


@pytest.mark.parametrize("argv, message", [
    (["--fps", "nan"], "expected a finite number"),
    (["--fps", "-3"], "expected a positive number"),
    (["--min-score", "inf"], "expected a finite number"),
    (["--tracker-param", "max_age=1,max_age=2"], "'max_age' is given twice"),
])
def test_number_flags_and_repeated_keys_on_the_command_line(argv: list[str], message: str,
                                                            capsys) -> None:
    """Items 1 and 5 on the command line: `--fps nan` was copied into the run unchecked, and
    a key given twice in one flag silently kept the last value."""
    with pytest.raises(SystemExit) as exit_info:
        main(["run", "--motion", "constvel", "--dataset", "synth", "--preset", "sparse-10",
              *argv])
    assert exit_info.value.code == 2
    assert message in capsys.readouterr().err
