"""`harness tune`: the search space, the seeded resumable study, the report and the fragment.

Everything runs on generated synth sequences (no data root needed): 60-frame density scenes
of about 20 agents, a few trials each.
"""

from __future__ import annotations

import dataclasses
import inspect
import json
import typing
from pathlib import Path

import pytest
import yaml

from roadtrack.harness.cli import main
from roadtrack.harness.runs.config import load_config
from roadtrack.harness.runs.track import make_tracker
from roadtrack.harness.tune import parse_objective, tune
from roadtrack.trackers.motion import MOTION_MODELS, get_motion_model
from roadtrack.trackers.motion.params import Range, Search, declared_types
from roadtrack.trackers.tracker import TrackerConfig, tracker_search

TRAIN = ["synth-front-20-f60"]
TEST = ["synth-front-20-f60-seed1"]
PARAMS = ["tau", "phi", "radius_factor", "neighbor_dist"]  # simcai: none constrains another


def _tune(tmp_path: Path, trials: int = 4, **kwargs):
    """A small prediction tune of simcai; every file under tmp_path."""
    args = {"motion": "simcai", "dataset": "synth", "train": TRAIN, "test": TEST,
            "objective": "prediction:10", "trials": trials, "params": PARAMS,
            "data_root": tmp_path / "data", "tune_dir": tmp_path / "tune", "progress": None}
    args.update(kwargs)
    return tune(**args)


# --- the search ranges: inside each parameter's check ---------------------------------------


def _inside(search: Search, check: Range) -> bool:
    return search.low in check and search.high in check


def _integer_hint(hint) -> bool:
    args = typing.get_args(hint) or (hint,)
    return int in args


@pytest.mark.parametrize("name", sorted(MOTION_MODELS))
def test_motion_search_lies_inside_the_checks(name: str) -> None:
    cls = MOTION_MODELS[name]
    params = inspect.signature(cls).parameters
    hints = declared_types(cls.__init__)
    for key, search in cls.search.items():
        assert isinstance(search, Search)
        assert key in params, f"{name}.search names {key!r}, not a constructor parameter"
        check = cls.checks.get(key)
        assert check is None or isinstance(check, Range), f"{name}.{key}: not a number"
        if isinstance(check, Range):
            assert _inside(search, check), f"{name}.{key}: {search} outside {check}"
        assert search.integer == _integer_hint(hints[key]), f"{name}.{key}: int vs float"


def test_constvel_has_no_search_space() -> None:
    assert not MOTION_MODELS["constvel"].search


def test_tracker_search_lies_inside_the_checks() -> None:
    fields = {f.name: f for f in dataclasses.fields(TrackerConfig)}
    hints = declared_types(TrackerConfig)
    assert tracker_search(), "no tracker parameter is searchable"
    for key, search in tracker_search().items():
        assert key in fields
        check = fields[key].metadata["check"]
        assert isinstance(check, Range) and _inside(search, check), f"{key}: {search} {check}"
        assert search.integer == _integer_hint(hints[key]), f"tracker.{key}: int vs float"


# --- objectives and validation ---------------------------------------------------------------


def test_parse_objective() -> None:
    assert parse_objective("prediction").horizon == 10
    assert parse_objective("prediction:5").label == "prediction:5"
    assert parse_objective("mota").kind == "MOTA"
    assert parse_objective("HOTA").direction == "maximize"
    assert parse_objective("prediction:3").direction == "minimize"
    for bad in ("prediction:0", "prediction:x", "prediction:-2", "MOTP", ""):
        with pytest.raises(ValueError, match="objective"):
            parse_objective(bad)


@pytest.mark.parametrize("change, message", [
    ({"test": TRAIN}, "in both --train-sequences and --test-sequences"),
    ({"objective": "prediction:0"}, "horizon"),
    ({"objective": "MOTP"}, "expected prediction"),
    ({"motion": "constvel", "params": None}, "constvel has nothing to tune"),
    ({"motion": "nope"}, "unknown motion model 'nope'"),
    ({"dataset": "nope"}, "unknown dataset 'nope'"),
    ({"train": ["no-such-sequence"]}, "'no-such-sequence' is not a synth train sequence"),
    ({"test": ["no-such-sequence"]}, "--test-sequences: 'no-such-sequence'"),
    ({"trials": 0}, "--trials must be a whole number >= 1"),
    ({"params": ["tau", "bogus"]}, "searchable: d_pub"),
    ({"params": ["tracker.max_age"]}, "tunes motion parameters only"),
    ({"seeds": 2}, "applies to the tracking objectives"),
    ({"train": []}, "at least one"),
])
def test_bad_input_is_a_clear_value_error(tmp_path: Path, change, message) -> None:
    with pytest.raises(ValueError, match=message):
        _tune(tmp_path, **change)
    assert not (tmp_path / "tune").exists()  # nothing half-written


def test_config_is_repeatable() -> None:
    from roadtrack.harness.cli import build_parser

    args = build_parser().parse_args(["tune", "--motion", "simcai", "--dataset", "synth",
                                      "--train-sequences", "a", "--objective", "MOTA",
                                      "--trials", "1", "--config", "x.yaml", "--config",
                                      "y.yaml"])
    assert args.config == ["x.yaml", "y.yaml"] and args.seed == 0


def test_cli_bad_input_exits_2(tmp_path: Path, capsys) -> None:
    code = main(["tune", "--motion", "simcai", "--dataset", "synth", "--train-sequences",
                 "a,b", "--test-sequences", "b", "--objective", "prediction", "--trials", "2",
                 "--tune-dir", str(tmp_path)])
    assert code == 2
    assert "b is in both --train-sequences and --test-sequences" in capsys.readouterr().err


# --- the prediction objective: fragment, resume, determinism ---------------------------------


def test_prediction_tune_writes_a_fragment_run_accepts(tmp_path: Path) -> None:
    out = tmp_path / "frag" / "best.yaml"
    result = _tune(tmp_path, out=out, json_path=tmp_path / "r.json")
    folder = Path(result["folder"])
    assert folder.parent == tmp_path / "tune" and folder.name.startswith(
        "simcai-synth-prediction10-")
    for name in ("study.db", "tune.json", "best.yaml"):
        assert (folder / name).is_file()
    assert json.loads((tmp_path / "r.json").read_text())["best_params"] == result["best_params"]
    assert result["split"] == {"train": TRAIN, "test": TEST}
    assert result["trials"] == 4 and result["trials_run"] == 4
    assert set(result["scores"]) == {"train", "test"}
    for scores in result["scores"].values():
        assert set(scores) == {"tuned", "defaults", "constvel"}
        assert scores["constvel"]["ratio_to_constvel"] == 1.0
    # defaults are trial 0: the best on train is never worse
    train = result["scores"]["train"]
    assert result["best_value"] == train["tuned"]["error"] <= train["defaults"]["error"]

    for path in (out, folder / "best.yaml"):
        text = path.read_text()
        assert "train (tuned on)" in text and "test (held out)" in text
        assert "command: harness tune --motion simcai" in text
        data = yaml.safe_load(text)
        assert set(data) == {"motion", "tuned"} and set(data["motion"]["simcai"]) <= set(PARAMS)
        assert all(type(v) in (int, float) for v in data["motion"]["simcai"].values())
        cfg = load_config(path)
        assert cfg.motion_params("simcai") == result["motion_params"]
        get_motion_model("simcai", **cfg.motion_params("simcai"))
        assert cfg.tuned["train_sequences"] == TRAIN and cfg.tuned["test_sequences"] == TEST
        assert cfg.tuned["value"] == result["best_value"] and cfg.tuned["trials"] == 4
    # and as the last of several --config files
    base = tmp_path / "base.yaml"
    base.write_text("motion: {simcai: {eps: 0.2, tau: 3}}\n")
    merged = load_config([base, out])
    assert merged.motion_params("simcai") == {"eps": 0.2, "tau": 3, **result["motion_params"]}
    # and as a fitted variant beside the defaults
    from roadtrack.harness.runs.experiments import fitted_note, variants

    exp_file = tmp_path / "exp.yaml"
    exp_file.write_text(f"experiments:\n  e: {{dataset: synth, motion: simcai, "
                        f"fitted: {out}}}\n")
    config = load_config(exp_file)
    fitted = [v for v in variants(config, config.experiments["e"]) if v.name == "simcai fitted"]
    assert fitted and fitted[0].motion_params == result["motion_params"]
    (note,) = fitted_note(config.experiments["e"], TEST)
    assert "held out" in note and "INCLUDING" not in note


def test_resume_runs_only_the_missing_trials(tmp_path: Path) -> None:
    first = _tune(tmp_path, trials=3)
    again = _tune(tmp_path, trials=3)
    assert again["trials_run"] == 0 and again["folder"] == first["folder"]
    assert again["best_params"] == first["best_params"]
    more = _tune(tmp_path, trials=5)
    assert more["trials_run"] == 2 and more["trials_in_study"] == 5
    assert more["folder"] == first["folder"]
    # fewer than the study holds: the best of the first 3, as before
    assert _tune(tmp_path, trials=3)["best_params"] == first["best_params"]


def _trial_params(result) -> list[dict]:
    import optuna

    study = optuna.load_study(study_name="tune", storage=f"sqlite:///{result['study']}")
    return [t.params for t in study.trials if t.state.name == "COMPLETE"]


def test_same_seed_same_best_bit_for_bit(tmp_path: Path) -> None:
    # 12 trials: past TPE's 10 random start-up trials, so its model's picks are compared too
    a = _tune(tmp_path / "a", trials=12, seed=3)
    b = _tune(tmp_path / "b", trials=12, seed=3)
    assert a["best_params"] == b["best_params"] and a["best_value"] == b["best_value"]
    assert a["scores"] == b["scores"] and _trial_params(a) == _trial_params(b)
    # stopped after 7 trials and resumed: the very same trials
    _tune(tmp_path / "c", trials=7, seed=3)
    c = _tune(tmp_path / "c", trials=12, seed=3)
    assert c["trials_run"] == 5 and _trial_params(c) == _trial_params(a)
    assert c["best_params"] == a["best_params"] and c["best_value"] == a["best_value"]
    other = _tune(tmp_path / "d", trials=3, seed=4)
    assert other["folder"] != a["folder"]


@pytest.mark.parametrize("at_call", [1, 3])  # in the defaults trial; in trial 1
def test_an_interrupted_trial_runs_again(tmp_path: Path, monkeypatch, at_call: int) -> None:
    from roadtrack.harness.tune import PredictionData

    real, calls = PredictionData.error, []

    def interrupted(self, motion, params):
        calls.append(motion)
        if len(calls) == at_call:
            raise KeyboardInterrupt
        return real(self, motion, params)

    monkeypatch.setattr(PredictionData, "error", interrupted)
    with pytest.raises(KeyboardInterrupt):
        _tune(tmp_path / "x", trials=4, seed=1)
    monkeypatch.undo()
    resumed = _tune(tmp_path / "x", trials=4, seed=1)
    whole = _tune(tmp_path / "y", trials=4, seed=1)
    assert resumed["trials_run"] == (4 if at_call == 1 else 3)
    assert _trial_params(resumed) == _trial_params(whole)
    assert resumed["best_params"] == whole["best_params"]


def test_config_values_start_the_search_and_hash(tmp_path: Path) -> None:
    cfg = tmp_path / "start.yaml"
    cfg.write_text("motion: {simcai: {tau: 7.5, phi: 70}}\n")  # phi outside the range (1-60)
    result = _tune(tmp_path, trials=2, config=[cfg])
    assert result["start"]["tau"] == 7.5 and result["start"]["phi"] == 70
    plain = _tune(tmp_path, trials=2)
    assert plain["folder"] != result["folder"]  # the starting defaults are in the hash
    defaults = result["scores"]["train"]["defaults"]["error"]
    assert result["best_value"] <= defaults
    import optuna

    study = optuna.load_study(study_name="tune", storage=f"sqlite:///{result['study']}")
    trial0 = study.trials[0]
    assert trial0.user_attrs["defaults"] and trial0.params["tau"] == 7.5
    assert "phi" not in trial0.params  # out of range: kept as the config gives it
    assert trial0.value == defaults


# --- a tracking objective, end to end through the CLI ----------------------------------------


def test_mota_tune_end_to_end(tmp_path: Path, capsys) -> None:
    cfg = tmp_path / "c.yaml"
    cfg.write_text("datasets: {synth: {tracker: {max_age: 60}}}\n")
    out = tmp_path / "mota.yaml"
    args = ["tune", "--motion", "rvo", "--dataset", "synth", "--train-sequences", TRAIN[0],
            "--test-sequences", TEST[0], "--objective", "MOTA", "--trials", "2",
            "--params", "radius_factor,tracker.max_age,tracker.gate", "--config", str(cfg),
            "--no-cache", "--data-root", str(tmp_path / "data"), "--tune-dir",
            str(tmp_path / "tune"), "--out", str(out), "--json", str(tmp_path / "t.json")]
    assert main(args) == 0
    printed = capsys.readouterr().out
    assert "train (tuned on)" in printed and "test (held out)" in printed
    assert "trial   2/2" in printed
    result = json.loads((tmp_path / "t.json").read_text())
    assert result["objective"] == "MOTA" and result["detections"] == {TRAIN[0]: "gt-noise"}
    train = result["scores"]["train"]
    assert result["best_value"] == train["tuned"]["MOTA"] >= train["defaults"]["MOTA"]
    assert result["start"]["tracker.max_age"] == 60  # the config's, per dataset
    data = yaml.safe_load(out.read_text())
    assert set(data["tracker"]) == {"max_age", "gate"}
    # the dataset's own tracker section would win over `tracker`: the fragment sets it there
    assert data["datasets"]["synth"]["tracker"] == {"max_age": data["tracker"]["max_age"]}
    merged = load_config([cfg, out])
    tracker = merged.tracker_params("synth")
    assert tracker["max_age"] == result["tracker_params"]["max_age"]
    make_tracker("rvo", merged.motion_params("rvo"), tracker)
    assert main(args) == 0  # resumed: nothing to run
    assert "0 to run" in capsys.readouterr().out
