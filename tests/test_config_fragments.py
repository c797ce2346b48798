"""Config fragments: `--config A --config B` merges the files in order, later ones winning key
by key, so a small file (a tuning command's `motion: {simcai: {tau: 7}}`) changes only what it
names. Each file is still checked on its own (errors name it and its line), and the run
folder's hash follows the merged parameters, so different fragments never share units.

The runs track the synthetic dataset (no data root, about a second a unit).
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from roadtrack.datasets.textio import DataError
from roadtrack.harness.cli import build_parser, main
from roadtrack.harness.runs.config import Config, load_config, merge_configs
from roadtrack.harness.runs.experiments import Experiment, variants
from roadtrack.harness.runs.plan import plan, resolved, run_folder
from roadtrack.harness.runs.schema import ConfigError

MAIN = """\
data_root: data
tracker: {max_age: 120, n_init: 2}
motion:
  simcai: {tau: 10, phi: 30, rho: 0.5}
  rvo: {time_horizon: 5.0}
datasets:
  traf: {fps: 30, detections: gt-noise, tracker: {high_score: 0.5}}
experiments:
  e: {dataset: synth, sequences: [sparse-10], motion: simcai}
  f: {dataset: synth, sequences: [sparse-10], motion: [constvel, simcai], label: F}
tables:
  4: {experiments: [e]}
"""


def _write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_later_files_win_key_by_key(tmp_path: Path) -> None:
    main_ = _write(tmp_path, "main.yaml", MAIN)
    tuned = _write(tmp_path, "tune/tuned.yaml", "motion: {simcai: {tau: 7, phi: 12}}\n"
                   "tracker: {max_age: 40}\n"
                   "datasets: {traf: {min_score: 0.2, tracker: {birth_score: 0.9}}}\n")
    last = _write(tmp_path, "last.yaml", "motion: {simcai: {tau: 5}}\n"
                  "experiments:\n  f: {dataset: synth, sequences: [sparse-10], motion: rvo}\n"
                  "tables:\n  1: {experiments: [f]}\n")
    config = load_config([main_, tuned, last])
    assert config.motion == {"simcai": {"tau": 5, "phi": 12, "rho": 0.5},  # last tau, then phi
                             "rvo": {"time_horizon": 5.0}}  # untouched by the fragments
    assert config.tracker == {"max_age": 40, "n_init": 2}
    traf = config.options("traf")
    assert (traf.fps, traf.detections, traf.min_score) == (30.0, "gt-noise", 0.2)
    assert traf.tracker == {"high_score": 0.5, "birth_score": 0.9}
    assert config.experiments["f"].motion == ("rvo",)  # replaced whole: its label is gone
    assert config.experiments["f"].label == "f" and config.experiments["e"].motion == ("simcai",)
    assert config.tables == {4: ("e",), 1: ("f",)}
    assert config.data_root == str((tmp_path / "data").resolve())  # relative to main.yaml
    assert config.path == str(main_) and config.paths == (str(main_), str(tuned), str(last))
    (simcai,) = variants(config, config.experiments["e"])
    assert simcai.motion_params == {"tau": 5, "phi": 12, "rho": 0.5}
    assert simcai.tracker_params["max_age"] == 40 and simcai.tracker_params["n_init"] == 2
    # the order matters: the main config given last wins over the fragments
    assert load_config([tuned, main_]).motion["simcai"] == {"tau": 10, "phi": 30, "rho": 0.5}


def test_one_path_keeps_working(tmp_path: Path) -> None:
    main_ = _write(tmp_path, "main.yaml", MAIN)
    for given in (main_, str(main_), [main_], (str(main_),)):
        config = load_config(given)
        assert config.path == str(main_) and config.paths == (str(main_),)
        assert config.motion["simcai"]["tau"] == 10
    assert load_config(None) == Config() == load_config([])


def test_paths_stay_relative_to_their_own_file(tmp_path: Path) -> None:
    main_ = _write(tmp_path, "main.yaml", MAIN)
    fragment = _write(tmp_path, "sub/frag.yaml", "data_root: mine\ncache_dir: cache\n")
    config = load_config([main_, fragment])
    assert config.data_root == str((tmp_path / "sub" / "mine").resolve())
    assert config.cache_dir == str((tmp_path / "sub" / "cache").resolve())


def test_a_fragment_alone_is_a_config(tmp_path: Path) -> None:
    fragment = _write(tmp_path, "tuned.yaml", "motion: {simcai: {tau: 7, phi: 12}}\n")
    config = load_config(fragment)
    assert config.motion == {"simcai": {"tau": 7, "phi": 12}} and not config.experiments
    assert config.path == str(fragment)


@pytest.mark.parametrize("text, line, message", [
    ("tracker: {max_age: 40}\nmotion:\n  simcai: {tau: 7, phii: 12}\n", 3,
     "motion.simcai: motion model 'simcai' has no parameter 'phii'"),
    ("motion:\n  simcai:\n    tau: -1\n", 3, "tau"),
    ("tracker:\n  max_ag: 40\n", 2, "unknown key 'max_ag' in tracker"),
])
def test_a_bad_fragment_names_itself_and_its_line(tmp_path: Path, text: str, line: int,
                                                  message: str) -> None:
    main_ = _write(tmp_path, "main.yaml", MAIN)
    fragment = _write(tmp_path, "frag.yaml", text)
    with pytest.raises(DataError) as info:
        load_config([main_, fragment])
    assert info.value.path == str(fragment) and info.value.line == line
    assert message in info.value.reason


def test_a_bad_fragment_on_the_command_line(tmp_path: Path, capsys) -> None:
    main_ = _write(tmp_path, "main.yaml", MAIN)
    fragment = _write(tmp_path, "frag.yaml", "motion:\n  simcai: {tau: 7, phii: 12}\n")
    assert main(["run", "--config", str(main_), "--config", str(fragment), "--no-progress",
                 "--out", str(tmp_path / "runs")]) == 2
    assert f"{fragment}:2: motion.simcai: motion model 'simcai' has no parameter 'phii'" in (
        capsys.readouterr().err)


def test_tables_must_name_experiments_of_the_merged_config(tmp_path: Path) -> None:
    main_ = _write(tmp_path, "main.yaml", MAIN)
    # a fragment's table may name an experiment of the files before it ...
    ok = _write(tmp_path, "ok.yaml", "tables:\n  2: {experiments: [f]}\n")
    assert load_config([main_, ok]).tables == {4: ("e",), 2: ("f",)}
    # ... but not one that exists nowhere: the error names the fragment and its line
    bad = _write(tmp_path, "bad.yaml", "motion: {simcai: {tau: 7}}\n"
                 "tables:\n  2: {experiments: [nowhere]}\n")
    with pytest.raises(DataError) as info:
        load_config([main_, bad])
    assert info.value.path == str(bad) and info.value.line == 3
    assert "no experiment 'nowhere'; defined: e, f" in info.value.reason
    # merged directly, a table left pointing nowhere is refused too
    orphan = Config(tables={1: ("gone",)}, paths=("x.yaml",))
    with pytest.raises(ConfigError, match="tables.1.experiments: no experiment 'gone' in the "
                                          "merged config"):
        merge_configs([Config(paths=("a.yaml",)), orphan])
    kept = merge_configs([orphan, Config(experiments={"gone": Experiment("gone", "synth")})])
    assert kept.tables == {1: ("gone",)}


def test_config_is_repeatable_on_every_command_that_reads_one() -> None:
    parser = build_parser()
    for argv in (["run"], ["compare"], ["datasets", "list"], ["table", "4"],
                 ["regress", "--baseline", "b.json"], ["detect", "--detections", "hog"],
                 ["bench", "--motion", "simcai"]):
        args = parser.parse_args([*argv, "--config", "a.yaml", "--config", "b.yaml"])
        assert args.config == ["a.yaml", "b.yaml"], argv
        assert parser.parse_args(argv).config is None, argv  # the default stays "none given"


def _spec(config: Config) -> tuple[Path, list, dict]:
    units, _ = plan(config, Path("."), None)
    spec = resolved(config, Path("."), units)
    return run_folder(config, spec, Path("runs")), units, spec


def test_the_run_folder_hashes_the_merged_parameters(tmp_path: Path) -> None:
    main_ = _write(tmp_path, "main.yaml", MAIN)
    tau7 = _write(tmp_path, "tau7.yaml", "motion: {simcai: {tau: 7}}\n")
    tau8 = _write(tmp_path, "tau8.yaml", "motion: {simcai: {tau: 8}}\n")
    age = _write(tmp_path, "age.yaml", "tracker: {max_age: 40}\n")
    alone, base_units, base_spec = _spec(load_config(main_))
    assert "configs" not in base_spec  # one file: the spec (and hash) it always had
    folders, simcai = {alone}, {}
    for fragment in (tau7, tau8, age):
        folder, units, spec = _spec(load_config([main_, fragment]))
        assert folder.name.startswith("main-")  # named after the first file
        assert spec["configs"] == [str(main_), str(fragment)]
        folders.add(folder)
        simcai[fragment.stem] = [(u.key, u.motion_params, u.tracker_params["max_age"])
                                 for u in units if u.motion == "simcai"]
    assert len(folders) == 4  # every fragment its own folder: no unit reused across them
    assert simcai["tau7"][0][1]["tau"] == 7 and simcai["tau8"][0][1]["tau"] == 8
    assert simcai["age"][0][1:] == ({"tau": 10, "phi": 30, "rho": 0.5}, 40)
    # the same files again: the same folder, so a run resumes
    assert _spec(load_config([main_, tau7]))[0] == _spec(load_config([main_, tau7]))[0]


def test_run_with_a_config_and_a_fragment(tmp_path: Path, capsys) -> None:
    main_ = _write(tmp_path, "main.yaml", "motion: {simcai: {tau: 10, phi: 30}}\n"
                   "experiments:\n  e: {dataset: synth, sequences: [sparse-10], "
                   "motion: simcai}\n")
    fragment = _write(tmp_path, "results/tune/simcai-synth.yaml",
                      "motion: {simcai: {tau: 7, phi: 12}}\ntracker: {max_age: 40}\n")
    out = tmp_path / "runs"
    argv = ["run", "--config", str(main_), "--config", str(fragment), "--executor", "serial",
            "--no-progress", "--no-cache", "--out", str(out)]
    assert main(argv) == 0
    assert "1 of 1 units run now" in capsys.readouterr().out
    (folder,) = out.iterdir()
    assert folder.name.startswith("main-")
    spec = yaml.safe_load((folder / "config.yaml").read_text())
    assert spec["configs"] == [str(main_), str(fragment)]
    simcai = spec["experiments"]["e"]["variants"]["simcai"]
    assert simcai["motion_params"] == {"tau": 7, "phi": 12}
    assert simcai["tracker_params"]["max_age"] == 40
    assert main(argv) == 0  # the same files: resumed, nothing run again
    assert "0 of 1 units run now" in capsys.readouterr().out
    # a fragment alone is a config too: its parameters reach the short form
    assert main(["run", "--config", str(fragment), "--motion", "simcai", "--dataset", "synth",
                 "--preset", "sparse-10", "--executor", "serial", "--no-progress",
                 "--no-cache", "--out", str(tmp_path / "short")]) == 0
    capsys.readouterr()
    (short,) = (tmp_path / "short").iterdir()
    spec = yaml.safe_load((short / "config.yaml").read_text())
    assert spec["experiments"]["synth"]["variants"]["simcai"]["motion_params"] == {
        "tau": 7, "phi": 12}


def test_without_experiments_the_error_names_every_file(tmp_path: Path, capsys) -> None:
    a = _write(tmp_path, "a.yaml", "tracker: {max_age: 40}\n")
    b = _write(tmp_path, "b.yaml", "motion: {simcai: {tau: 7}}\n")
    assert main(["run", "--config", str(a), "--config", str(b), "--no-progress"]) == 2
    assert f"{a} + {b}: no experiments to run" in capsys.readouterr().err
