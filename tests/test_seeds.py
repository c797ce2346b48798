"""Seeds as error bars (issue 12, part 4): several seeds of simulated detections per experiment,
one unit per (variant, seed, sequence), tables of mean ± standard error with paired marks.

The table tests build metrics frames whose answer is known (numpy computes it independently
here); the run tests track the synthetic dataset, so they need no licensed data.
"""

from __future__ import annotations

import io
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from roadtrack.datasets.textio import DataError
from roadtrack.harness.cli import main
from roadtrack.harness.report import seeds as seeds_mod
from roadtrack.harness.report.regress import compare, make_baseline, speed_ratios
from roadtrack.harness.report.tables import (
    FRAME_COLUMNS,
    METRICS,
    build_table,
    ours_values,
    paper_values_of,
)
from roadtrack.harness.runs.collect import METRIC_COLUMNS
from roadtrack.harness.runs.config import load_config
from roadtrack.harness.runs.plan import plan, resolved, run_folder
from roadtrack.harness.runs.units import groups_of
from roadtrack.harness.scoring.score import COLUMNS, COMBINED
from tests.test_reliability_params import _config, _load_error

SYNTH = "experiments:\n  e:\n    dataset: synth\n    sequences: [sparse-10]\n"




# -- config ------------------------------------------------------------------------------------


@pytest.mark.parametrize("lines, seeds", [
    ("", (0,)),
    ("    seed: 3\n", (3,)),
    ("    seed: [3]\n", (3,)),
    ("    seed: [4, 0, 2]\n", (4, 0, 2)),
    ("    seeds: 1\n", (0,)),
    ("    seeds: 5\n", (0, 1, 2, 3, 4)),
    ("    seed: [0, 1]\n    detections: gt-noise:clean\n", (0, 1)),
])
def test_seed_forms_parse(tmp_path: Path, lines: str, seeds: tuple[int, ...]) -> None:
    config = load_config(_config(tmp_path, SYNTH + lines))
    assert config.experiments["e"].seeds == seeds


@pytest.mark.parametrize("lines, line, message", [
    ("    seed: [0, 1]\n    seeds: 2\n", 6,
     "experiments.e.seeds: give experiments.e.seed (one, or a list) or experiments.e.seeds"),
    ("    seed: [0, 1, 1]\n", 5, "experiments.e.seed: seed 1 is given twice"),
    ("    seed: -2\n", 5, "experiments.e.seed: must be >= 0, found -2"),
    ("    seed:\n      - 0\n      - -1\n", 7, "experiments.e.seed.1: must be >= 0, found -1"),
    ("    seed: true\n", 5, "experiments.e.seed: expected a whole number, or a list of distinct "
                          "ones, found bool True"),
    ("    seed: [0, false]\n", 5, "experiments.e.seed.1: expected a whole number, found bool"),
    ("    seed: 1.5\n", 5, "experiments.e.seed: expected a whole number"),
    ("    seed: []\n", 5, "experiments.e.seed: an empty list of seeds"),
    ("    seeds: 0\n", 5, "experiments.e.seeds: must be at least 1, found 0"),
    ("    seeds: true\n", 5, "experiments.e.seeds: expected a whole number of seeds"),
    ("    seeds: [0, 1]\n", 5, "experiments.e.seeds: expected a whole number of seeds"),
    ("    seed: [0, 1]\n    detections: public\n", 5,
     "experiments.e.seed: 2 seeds, but the detections (public) take no seed"),
    ("    seeds: 3\n    detections: public:det_frcnn.txt\n", 5,
     "experiments.e.seeds: 3 seeds, but the detections (public:det_frcnn.txt) take no seed"),
    ("    seeds: 2\n    detections: hog\n", 5, "take no seed"),
])
def test_bad_seeds_name_file_key_and_line(tmp_path: Path, lines: str, line: int,
                                          message: str) -> None:
    error = _load_error(tmp_path, SYNTH + lines)
    assert error.path.endswith("bad.yaml") and error.line == line, str(error)
    assert message in str(error)


def test_a_seed_list_on_the_datasets_public_option_is_refused(tmp_path: Path) -> None:
    """The source may come from `datasets.<name>.detections`, not the experiment."""
    error = _load_error(tmp_path, "datasets: {synth: {detections: public}}\n" + SYNTH
                        + "    seeds: 2\n")
    assert "experiments.e.seeds: 2 seeds, but the detections (public) take no seed" in str(error)


def test_a_seed_list_on_default_public_detections_is_refused_when_planned(
        shared_data: Path, tmp_path: Path) -> None:
    """MOT15's TUD-Campus has det files, so its default source is public: known only when
    the run is planned, and refused there, naming the experiment and sequence."""
    config = load_config(_config(tmp_path, f"data_root: {shared_data}\nexperiments:\n  m:\n"
                                           "    dataset: mot15\n    sequences: [TUD-Campus]\n"
                                           "    seeds: 2\n"))
    with pytest.raises(DataError, match=r"experiments\.m \(TUD-Campus's default detections\): "
                                        r"2 seeds, but the detections \(public\) take no seed"):
        plan(config, shared_data, None)


# -- units, keys, paths, hash ------------------------------------------------------------------


def _plan(tmp_path: Path, lines: str, motion: str = "[constvel, rvo]") -> tuple:
    config = load_config(_config(tmp_path, SYNTH + f"    motion: {motion}\n" + lines))
    units, _ = plan(config, Path("."), None)
    return config, units


def test_one_seed_plans_what_it_always_did(tmp_path: Path) -> None:
    """Keys, paths and the resolved config (so the run folder's hash) do not change."""
    config, units = _plan(tmp_path, "")
    assert [u.key for u in units] == ["e/constvel/sparse-10", "e/rvo/sparse-10"]
    assert units[1].outputs == "outputs/e/rvo/SYNTH-train/roadtrack/data/sparse-10.txt"
    assert units[1].record == "units/e__rvo__sparse-10.json"
    spec = resolved(config, Path("."), units)
    assert spec["experiments"]["e"]["seed"] == 0 and isinstance(
        spec["experiments"]["e"]["seed"], int)
    folders = set()
    for lines in ("", "    seed: 0\n", "    seed: [0]\n", "    seeds: 1\n"):
        config, units = _plan(tmp_path, lines)
        folders.add(run_folder(config, resolved(config, Path("."), units), tmp_path).name)
    assert len(folders) == 1
    config, units = _plan(tmp_path, "    seed: 2\n")
    assert {u.seed for u in units} == {2} and units[0].key == "e/constvel/sparse-10"


def test_several_seeds_plan_a_unit_per_variant_seed_and_sequence(tmp_path: Path) -> None:
    config, units = _plan(tmp_path, "    seed: [5, 7]\n")
    assert [(u.variant, u.seed) for u in units] == [("constvel", 5), ("rvo", 5),
                                                    ("constvel", 7), ("rvo", 7)]
    assert units[3].key == "e/rvo/seed7/sparse-10"
    assert units[3].outputs == "outputs/e/rvo/seed7/SYNTH-train/roadtrack/data/sparse-10.txt"
    assert units[3].record == "units/e__rvo__seed7__sparse-10.json"
    assert len({u.key for u in units}) == len({u.outputs for u in units}) == len(
        {u.record for u in units}) == 4
    # a group shares its detections: one seed a group
    assert [[u.seed for u in g] for g in groups_of(units)] == [[5, 5], [7, 7]]
    spec = resolved(config, Path("."), units)
    assert spec["experiments"]["e"]["seed"] == [5, 7]
    changed, other = _plan(tmp_path, "    seed: [5, 8]\n")
    assert run_folder(config, spec, tmp_path) != run_folder(
        changed, resolved(changed, Path("."), other), tmp_path)


# -- the command line --------------------------------------------------------------------------


SHORT = ["run", "--dataset", "synth", "--preset", "sparse-10", "--motion", "constvel",
         "--executor", "serial", "--no-progress"]


@pytest.mark.parametrize("argv, message", [
    (["--seed", "0,1", "--seeds", "2"], "--seeds: give --seed (one, or a list) or --seeds"),
    (["--seed", "0,2,0"], "--seed: seed 0 is given twice"),
    (["--seeds", "0"], "--seeds: must be at least 1, found 0"),
    (["--seed", "0,1", "--detections", "public"], "--seed: 2 seeds, but the detections "
                                                  "(public) take no seed"),
])
def test_short_form_seed_errors_name_the_flag(tmp_path: Path, capsys, argv: list[str],
                                              message: str) -> None:
    assert main([*SHORT, "--out", str(tmp_path), *argv]) == 2
    assert message in capsys.readouterr().err


def test_a_seed_flag_that_is_no_list_of_numbers_is_a_usage_error(capsys) -> None:
    with pytest.raises(SystemExit) as caught:
        main([*SHORT, "--seed", "1,x"])
    assert caught.value.code == 2
    assert "--seed: expected a whole number or a comma list of them, got '1,x'" in (
        capsys.readouterr().err)


@pytest.mark.parametrize("argv, message", [
    (["run", "--config", "CONFIG", "--seeds", "2"], "--seeds applies to the short form"),
    (["bench", "--motion", "constvel", "--dataset", "synth", "--seeds", "2"],
     "--seeds does not apply to bench --motion"),
    (["bench", "--motion", "constvel", "--dataset", "synth", "--seed", "0,1"],
     "--seed: a benchmark times one seed"),
    (["bench", "--scaling", "--seed", "0,1"], "--seed: a benchmark times one seed"),
])
def test_seed_lists_are_refused_where_they_cannot_apply(tmp_path: Path, capsys,
                                                        argv: list[str], message: str) -> None:
    config = _config(tmp_path, SYNTH)
    argv = [str(config) if a == "CONFIG" else a for a in argv]
    assert main([*argv, "--out", str(tmp_path)]) == 2
    assert message in capsys.readouterr().err


# -- a real run --------------------------------------------------------------------------------


def _scores(rows: pd.DataFrame) -> pd.DataFrame:
    return rows[["variant", "sequence", *COLUMNS]].reset_index(drop=True)


@pytest.mark.slow
def test_a_run_with_three_seeds(tmp_path: Path, capsys) -> None:
    out = tmp_path / "run.json"
    config = _config(tmp_path, SYNTH + "    motion: [constvel, rvo]\n    seeds: 3\n"
                                       "tables:\n  4: {experiments: [e]}\n")
    assert main(["run", "--config", str(config), "--executor", "serial", "--no-progress",
                 "--out", str(tmp_path / "runs"), "--json", str(out),
                 "--cache-dir", str(tmp_path / "cache")]) == 0
    printed = capsys.readouterr().out
    (folder,) = (tmp_path / "runs").iterdir()
    metrics = pd.read_csv(folder / "metrics.csv")
    combined = metrics[metrics.sequence == COMBINED]
    assert list(zip(combined.variant, combined.seed, strict=True)) == [
        ("constvel", 0), ("rvo", 0), ("constvel", 1), ("rvo", 1), ("constvel", 2), ("rvo", 2)]
    assert set(pd.read_csv(folder / "timings.csv").seed) == {0, 1, 2}
    # seeds draw different detections, so different numbers
    records = [json.loads(p.read_text()) for p in sorted((folder / "units").glob("*.json"))]
    assert {r["detections_caption"] for r in records} == {
        f"gt-noise maskrcnn-like seed {s}" for s in range(3)}
    assert len({(r["seed"], r["detections"]) for r in records if r["variant"] == "rvo"}) == 3
    cv = combined[combined.variant == "constvel"]
    assert cv.FN.nunique() == 3 and cv.MOTA.nunique() == 3
    # the same seed gives the same numbers: seed 1 alone, the run a single seed always was
    assert main(["run", "--dataset", "synth", "--preset", "sparse-10", "--motion",
                 "constvel,rvo", "--seed", "1", "--executor", "serial", "--no-progress",
                 "--out", str(tmp_path / "one"), "--cache-dir", str(tmp_path / "cache")]) == 0
    (single,) = (tmp_path / "one").iterdir()
    alone = pd.read_csv(single / "metrics.csv")
    pd.testing.assert_frame_equal(_scores(alone), _scores(metrics[metrics.seed == 1]))
    assert (single / "outputs/synth/rvo/SYNTH-train/roadtrack/data/sparse-10.txt").read_bytes() \
        == (folder / "outputs/e/rvo/seed1/SYNTH-train/roadtrack/data/sparse-10.txt").read_bytes()
    # the table: numpy's mean and standard error over the seeds' COMBINED rows
    table = pd.read_csv(folder / "tables/table4.csv")
    for motion, tracker in (("constvel", "Const. Vel"), ("rvo", "RVO")):
        per_seed = pd.DataFrame([ours_values(r) for _, r in
                                 combined[combined.variant == motion].iterrows()])
        row = table[(table.tracker == tracker) & (table.source == "ours")].iloc[0]
        assert row.seeds == 3
        for column in METRICS:
            values = per_seed[column].to_numpy()
            assert row[column] == pytest.approx(values.mean(), rel=1e-12), column
            assert row[f"{column}_se"] == pytest.approx(
                values.std(ddof=1) / math.sqrt(3), rel=1e-9, abs=1e-12), column
    markdown = (folder / "tables/table4.md").read_text()
    assert "±" in markdown and "3 seeds (0-2)" in markdown and "standard error" in markdown
    assert "gt-noise maskrcnn-like seeds 0-2" in markdown
    assert "± is the standard error" in printed and "COMBINED over 3 seeds (0-2)" in printed
    # --json: per variant, per seed, the single-seed shape
    variant = json.loads(out.read_text())["experiments"]["e"]["variants"]["rvo"]
    assert set(variant) == {"motion", "seeds"} and set(variant["seeds"]) == {"0", "1", "2"}
    one = variant["seeds"]["1"]
    assert one["combined"]["MOTA"] == alone[(alone.variant == "rvo")
                                            & (alone.sequence == COMBINED)].MOTA.iloc[0]
    assert one["detections"]["caption"] == "gt-noise maskrcnn-like seed 1"
    # regress compares seed by seed
    baseline = make_baseline(metrics, str(config), {})
    assert "e/rvo/seed2/sparse-10" in baseline["accuracy"] and "e/rvo/seed2" in baseline["speed"]
    assert compare(baseline, metrics).ok


# -- tables: mean ± SE and the marks -----------------------------------------------------------


BASE_SCORES = {c: 1.0 for c in COLUMNS} | {
    "MT": 5, "PT": 3, "ML": 2, "GT_IDs": 10, "FN": 100, "GT_Dets": 1000, "IDSW": 10,
    "FPS": 100.0, "agents_per_frame": 10.0, "FPS_floor": 100.0}


def _row(variant: str, seed: int, sequence: str = COMBINED, **scores: float) -> dict:
    # on TRAF, the paper's data, so that the tables compare with the paper's rows
    return {"experiment": "e", "label": "TRAF gt", "dataset": "traf", "split": "train",
            "variant": variant, "motion": variant.split()[0], "params": "{}", "seed": seed,
            "detections": f"gt-noise maskrcnn-like seed {seed}", "sequence": sequence,
            **BASE_SCORES, **scores}


def _frame(values: dict[str, list[float]], column: str = "MOTA") -> pd.DataFrame:
    """Variants (the first is the reference) with `column` per seed, through a CSV trip."""
    rows = [_row(v, s, "S1", **{column: x}) for v, xs in values.items()
            for s, x in enumerate(xs)]
    rows += [_row(v, s, **{column: x}) for v, xs in values.items() for s, x in enumerate(xs)]
    frame = pd.DataFrame(rows, columns=list(METRIC_COLUMNS))
    return pd.read_csv(io.StringIO(frame.to_csv(index=False)))


def _ours(table, tracker: str) -> pd.Series:
    frame = table.frame
    return frame[(frame.tracker == tracker) & (frame.source == "ours")].iloc[0]


def _expected_mark(values: list[float], reference: list[float]) -> bool:
    d = np.asarray(values) - np.asarray(reference)
    return bool(abs(d.mean()) > 2 * d.std(ddof=1) / math.sqrt(len(d)))


FIRST = [50.0, 60.0, 70.0, 80.0]  # a wide spread between seeds


@pytest.mark.parametrize("values, marked", [
    ([51.0, 61.1, 70.9, 81.0], True),   # d = 1 +- 0.1: paired, clearly apart (unpaired not)
    ([51.0, 59.0, 71.0, 78.8], False),  # d = 1, -1, 1, -1.2: no consistent difference
    ([53.0, 61.0, 72.9, 81.0], True),   # d = 3, 1, 2.9, 1: mean 1.98, 2 SE 1.13
    (FIRST, False),                     # identical: d = 0, SE 0, never marked
])
def test_marks_follow_twice_the_paired_standard_error(values: list[float],
                                                      marked: bool) -> None:
    assert _expected_mark(values, FIRST) == marked  # numpy agrees with the expectation
    table = build_table(4, _frame({"constvel": FIRST, "rvo": values}), ["e"])
    row = _ours(table, "RVO")
    assert ("MOTA" in row.marked.split()) == marked
    assert (row.MOTA == pytest.approx(np.mean(values)))
    assert _ours(table, "Const. Vel").marked == ""  # the reference is never marked
    cell = table.markdown().split("| RVO ")[1].split("\n")[0]
    assert (f"{np.mean(values):.1f} ± " in cell) and (("*" in cell) == marked)


def test_the_mark_is_at_twice_the_standard_error_not_once_or_three_times() -> None:
    """Two seeds, d = (a, 1): mean (a+1)/2, SE |a-1|/2, so 2 SE = |mean| at a = 3."""
    for a, marked in ((2.9, True), (3.1, False)):
        frame = _frame({"constvel": [10.0, 10.0], "simcai": [10.0 + a, 11.0]}, "HOTA")
        row = _ours(build_table(4, frame, ["e"]), "SimCAI")
        assert ("HOTA" in row.marked.split()) == marked, a
        assert row.marked.split() == (["HOTA"] if marked else [])  # only the metric that moved


def test_a_difference_only_pairing_reveals_is_marked() -> None:
    """Unpaired, the seeds' spread (SE about 6.5) swamps a difference of 1; paired, it is
    1 +- 0.04: marked. An implementation that compares means with unpaired SEs fails here."""
    other = [x + 1.0 + e for x, e in zip(FIRST, (0.0, 0.1, -0.1, 0.0), strict=True)]
    se_first = np.std(FIRST, ddof=1) / 2
    assert 1.0 < 2 * math.hypot(se_first, np.std(other, ddof=1) / 2)  # unpaired: not marked
    row = _ours(build_table(4, _frame({"constvel": FIRST, "rvo": other}), ["e"]), "RVO")
    assert "MOTA" in row.marked.split()


def test_seeded_table_columns_caption_and_csv() -> None:
    values = {"constvel": FIRST, "simcai": [51.0, 61.1, 70.9, 81.0]}
    table = build_table(4, _frame(values), ["e"])
    csv = pd.read_csv(io.StringIO(table.csv()))
    assert [c for c in csv.columns if c.startswith("MOTA")] == ["MOTA", "MOTA_se", "MOTA_noFP",
                                                                "MOTA_noFP_se"]
    ours = csv[(csv.tracker == "SimCAI") & (csv.source == "ours")].iloc[0]
    assert ours.MOTA == pytest.approx(np.mean(values["simcai"]))
    assert ours.MOTA_se == pytest.approx(np.std(values["simcai"], ddof=1) / 2)
    assert ours.seeds == 4 and ours.marked == "MOTA"
    # the diff with the paper is the mean's, with no ± of its own
    diff = csv[(csv.tracker == "SimCAI") & (csv.source == "diff")].iloc[0]
    paper = paper_values_of(4, "TRAF", "SimCAI")["MOTA_noFP"]
    assert pd.isna(diff.MOTA_se) and diff.MOTA_noFP == pytest.approx(1.0 - paper)
    assert "4 seeds (0-3)" in table.caption and "standard error" in table.caption
    assert "from Const. Vel (paired by seed)" in table.caption
    assert r"$\pm$" in table.latex() and "±" not in table.latex()
    # per-sequence cells (Table I) are means over seeds too
    one = build_table(1, _frame(values), ["e"])
    seq = one.frame[(one.frame.block == "S1") & (one.frame.tracker == "RoadTrack (SimCAI)")]
    assert seq.MOTA.iloc[0] == pytest.approx(np.mean(values["simcai"]))


def test_one_seed_tables_look_as_before() -> None:
    frame = _frame({"constvel": [50.0], "simcai": [52.0]})
    table = build_table(4, frame, ["e"])
    assert list(table.frame.columns) == list(FRAME_COLUMNS)
    assert "±" not in table.markdown() and "standard error" not in table.caption
    assert "gt-noise maskrcnn-like seed 0 " in table.caption
    unseeded = build_table(4, frame.drop(columns=["seed"]), ["e"])  # an older metrics.csv
    assert table.markdown() == unseeded.markdown() and table.csv() == unseeded.csv()


def test_fps_is_a_mean_with_its_standard_error_too() -> None:
    fps = [100.0, 110.0, 90.0]
    table = build_table(4, _frame({"constvel": fps}, "FPS"), ["e"])
    row = _ours(table, "Const. Vel")
    assert row.FPS == pytest.approx(100.0) and row.FPS_se == pytest.approx(10 / math.sqrt(3))
    assert "100.0 ± 5.8" in table.markdown()


def test_helpers() -> None:
    assert seeds_mod.seeds_text([2, 0, 1, 3]) == "0-3"
    assert seeds_mod.seeds_text([0, 3, 7]) == "0, 3, 7" and seeds_mod.seeds_text([4, 5]) == "4, 5"
    mean, se = seeds_mod.mean_se([1.0, 2.0, 6.0])
    assert mean == 3.0 and se == pytest.approx(np.std([1, 2, 6], ddof=1) / math.sqrt(3))
    assert math.isnan(seeds_mod.mean_se([4.0])[1])
    assert not seeds_mod.differs({0: 1.0}, {0: 0.0})  # one pair: no standard error
    assert not seeds_mod.differs({0: math.inf, 1: math.inf}, {0: 1.0, 1: 2.0})


# -- regress -----------------------------------------------------------------------------------


def test_regress_compares_seed_by_seed() -> None:
    frame = _frame({"constvel": [50.0, 60.0], "simcai": [51.0, 61.0]})
    frame.loc[(frame.variant == "simcai") & (frame.seed == 1), "FPS_floor"] = 50.0
    baseline = make_baseline(frame, "c.yaml", {})
    assert sorted(baseline["accuracy"]) == [
        f"e/{v}/seed{s}/{q}" for v in ("constvel", "simcai") for s in (0, 1)
        for q in (COMBINED, "S1")]
    assert speed_ratios(frame) == {"e/constvel/seed0": 1.0, "e/simcai/seed0": 1.0,
                                   "e/constvel/seed1": 1.0, "e/simcai/seed1": 0.5}
    assert compare(baseline, frame).ok
    changed = frame.copy()
    changed.loc[(changed.variant == "simcai") & (changed.seed == 1)
                & (changed.sequence == "S1"), "IDSW"] = 11
    failures = compare(baseline, changed).failures
    assert failures == ["e/simcai/seed1/S1 IDSW: baseline 10.0, now 11.0"]
    single = _frame({"constvel": [50.0], "simcai": [51.0]})
    assert sorted(make_baseline(single, "c.yaml", {})["accuracy"]) == [
        f"e/{v}/{q}" for v in ("constvel", "simcai") for q in (COMBINED, "S1")]


def test_resolved_config_of_a_seeded_run_lists_its_seeds(tmp_path: Path) -> None:
    config, units = _plan(tmp_path, "    seeds: 2\n", motion="constvel")
    spec = yaml.safe_load(yaml.safe_dump(resolved(config, Path("."), units)))
    assert spec["experiments"]["e"]["seed"] == [0, 1]
