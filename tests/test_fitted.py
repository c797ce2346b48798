"""Fitted variants (issue 13): `fitted: FILE` in an experiment (or `--fitted FILE`) adds one
variant per model of a `harness tune` fragment beside the defaults, and the tables say what it
was fitted on and whether the sequences scored were held out.

Synthetic data only (no data root): sparse-10 is about a second a unit.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from roadtrack.datasets.textio import DataError
from roadtrack.harness.cli import main
from roadtrack.harness.runs.config import load_config
from roadtrack.harness.runs.experiments import variants
from roadtrack.harness.runs.plan import plan

FRAGMENT = """\
motion:
  simcai: {{steer: 0.0, vertical_scale: 2.0}}
tracker: {{max_age: 40}}
tuned:
  motion: simcai
  dataset: synth
  objective: prediction:10
  train_sequences: [{train}]
  trials: 20
"""

MAIN = """\
motion:
  simcai: {{tau: 7}}
tracker: {{n_init: 2}}
experiments:
  e:
    dataset: synth
    sequences: [sparse-10]
    motion: [constvel, simcai]
    params: {{simcai: {{phi: [10, 20]}}}}
    fitted: {fragment}
tables:
  4: {{experiments: [e]}}
"""


def _files(tmp_path: Path, train: str = "urban-30", fragment: str | None = None
           ) -> tuple[Path, Path]:
    frag = tmp_path / "tune" / "best.yaml"
    frag.parent.mkdir(parents=True, exist_ok=True)
    frag.write_text(fragment if fragment is not None else FRAGMENT.format(train=train))
    main_ = tmp_path / "main.yaml"
    main_.write_text(MAIN.format(fragment="tune/best.yaml"))
    return main_, frag


def test_a_fitted_variant_joins_the_defaults_with_the_fragment_parameters(tmp_path: Path
                                                                          ) -> None:
    main_, _ = _files(tmp_path)
    config = load_config(main_)
    got = {v.name: v for v in variants(config, config.experiments["e"])}
    assert list(got) == ["constvel", "simcai phi=10", "simcai phi=20", "simcai fitted"]
    fitted = got["simcai fitted"]
    # the config's motion parameters (what the fit started from), then the fragment's; the
    # experiment's grid belongs to its default variants only
    assert fitted.motion_params == {"tau": 7, "steer": 0.0, "vertical_scale": 2.0}
    assert fitted.tracker_params["max_age"] == 40 and fitted.tracker_params["n_init"] == 2
    assert got["simcai phi=10"].tracker_params.get("max_age") != 40


@pytest.mark.parametrize("train, says", [
    ("urban-30", "scored here on sparse-10: held out"),
    ("sparse-10", "INCLUDING sparse-10, the sequences it was tuned on"),
])
def test_the_notes_say_what_it_was_fitted_on(tmp_path: Path, train: str, says: str) -> None:
    main_, _ = _files(tmp_path, train)
    _, notes = plan(load_config(main_), tmp_path, None)
    (note,) = [n for n in notes["e"] if n.startswith("simcai fitted")]
    assert f"on synth {train}" in note and "prediction:10, 20 trials" in note and says in note


@pytest.mark.parametrize("fragment, message", [
    ("motion:\n  simcai: {tau: [5, 9]}\n", "'tau' is a grid; a fitted variant is one point"),
    ("tracker: {max_age: 40}\n", "has no motion: section"),
    ("motion:\n  simcai: {steer: 3.0}\n", "steer must be"),
    ("motion:\n  simcai: {steer: 0.5}\ntuned: {motion: simcai, dataset: synth, "
     "train_sequences: [a], colour: red}\n", "unknown key"),
])
def test_bad_fragments_are_errors_naming_the_file(tmp_path: Path, fragment: str,
                                                  message: str) -> None:
    main_, _ = _files(tmp_path, fragment=fragment)
    with pytest.raises(DataError, match=message) as caught:
        load_config(main_)
    assert "yaml" in str(caught.value)


def test_a_missing_fragment_names_the_experiment_key(tmp_path: Path) -> None:
    main_ = tmp_path / "main.yaml"
    main_.write_text(MAIN.format(fragment="nowhere.yaml"))
    with pytest.raises(DataError, match=r"main.yaml:\d+: experiments.e.fitted: .*not found"):
        load_config(main_)


def test_table_iv_shows_the_fitted_row_and_the_split(tmp_path: Path, capsys) -> None:
    main_, frag = _files(tmp_path)
    # a tracker-only fit (constvel has no motion parameters): its row is not the default's
    (tmp_path / "tune" / "cv.yaml").write_text("motion: {constvel: {}}\ntracker: {max_age: 5}\n")
    main_.write_text(main_.read_text().replace("fitted: tune/best.yaml",
                                               "fitted: [tune/cv.yaml, tune/best.yaml]"))
    assert main(["run", "--config", str(main_), "--out", str(tmp_path / "runs"),
                 "--executor", "serial", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "simcai fitted" in out and "held out" in out
    assert "constvel fitted: parameters from" in out  # no tuned: record, and it says so
    (table,) = (tmp_path / "runs").glob("*/tables/table4.md")
    text = table.read_text()
    assert "simcai fitted" in text and "fitted by harness tune" in text
    rows = [line.split("|")[2:4] for line in text.splitlines() if line.startswith("| ")]
    names = [(name.strip(), source.strip()) for name, source in rows]
    # each fitted variant is a row of its own; synth is not the paper's data: no paper rows
    assert ("Const. Vel", "ours") in names and ("constvel fitted", "ours") in names
    assert {source for _, source in names} == {"source", "ours"}
    assert "Motion-model ablation on SYNTH" in text and "nothing is compared" in text
    # the short form takes it too
    assert main(["run", "--motion", "simcai", "--dataset", "synth", "--preset", "sparse-10",
                 "--fitted", str(frag), "--out", str(tmp_path / "runs2"), "--executor",
                 "serial", "--no-progress"]) == 0
    assert "simcai fitted: fitted by harness tune" in capsys.readouterr().out
