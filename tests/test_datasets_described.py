"""Bring your own dataset: a MOTChallenge-layout folder described by a dataset.yaml (or
inline in a config) works like a built-in dataset, and every bad description is an error that
names its file and line."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from roadtrack.datasets import described, registry
from roadtrack.datasets.registry import dataset_names, get_dataset
from roadtrack.datasets.rules import classwise_rules_for, rules_for
from roadtrack.datasets.textio import DataError
from roadtrack.datasets.verify import verify
from roadtrack.harness.cli import main
from roadtrack.harness.runs.config import load_config
from roadtrack.trackers.agents import AgentType

# cam02 has no seqinfo.ini on purpose: its size and length are inferred (and say so).
pytestmark = pytest.mark.filterwarnings("ignore::roadtrack.datasets.notices.InferredInfoWarning")
FRAMES = 8
DESCRIPTION = """\
name: mycam
fps: 25
classes:
  - {id: 1, name: car, agent: car}
  - {id: 2, name: van, agent: car}
  - {id: 3, name: bus, agent: bus_truck}
  - {id: 4, name: others, agent: unknown}
  - {id: 9, name: ignored, agent: unknown}
scored: [car, van, bus, others]
distractors: {car: [van]}
ignored_classes: [ignored]
min_height: 10
"""


@pytest.fixture(autouse=True)
def _forget() -> None:
    """Every test starts with the built-in datasets only, and leaves them so."""
    registry.forget_descriptions()
    yield
    registry.forget_descriptions()


def write_sequence(folder: Path, classes: tuple[int, ...] = (1, 2, 3, 4, 1),
                   seqinfo: bool = True, ignored: str | None = "0,0,0,200,60\n") -> None:
    """A few vehicles moving right for FRAMES frames, one gt row of the ignored class."""
    (folder / "gt").mkdir(parents=True, exist_ok=True)
    rows = [f"{f},{i + 1},{40 + 150 * i + 4 * f},{120 + 30 * (i % 2)},{80 if c == 3 else 50},"
            f"{60 if c == 3 else 35},1,{c},1"
            for i, c in enumerate(classes) for f in range(1, FRAMES + 1)]
    rows.append("2,99,700,10,80,40,1,9,1")
    (folder / "gt" / "gt.txt").write_text("\n".join(rows) + "\n")
    if ignored is not None:
        (folder / "gt" / "ignored.txt").write_text(ignored)
    if seqinfo:
        (folder / "seqinfo.ini").write_text(
            f"[Sequence]\nname={folder.name}\nimDir=img1\nframeRate=30\nseqLength={FRAMES}\n"
            "imWidth=960\nimHeight=540\nimExt=.jpg\n")


def make_dataset(root: Path, text: str = DESCRIPTION, bench: str = "MYCAM") -> Path:
    """<root>/<bench>/{dataset.yaml, train/cam01 (seqinfo), train/cam02 (none)}."""
    write_sequence(root / bench / "train" / "cam01")
    write_sequence(root / bench / "train" / "cam02", seqinfo=False, ignored=None)
    path = root / bench / described.DESCRIPTION_FILE
    path.write_text(text)
    return path


def test_found_under_the_root_and_loaded_with_classes_and_regions(tmp_path: Path) -> None:
    make_dataset(tmp_path)
    assert "mycam" in dataset_names(tmp_path) and "mycam" not in dataset_names()
    ds = get_dataset("MyCam", tmp_path)
    assert (ds.name, ds.benchmark) == ("mycam", "MYCAM")
    assert ds.sequences(tmp_path) == ["cam01", "cam02"] and ds.available(tmp_path)
    seq = ds.load(tmp_path, "cam01")
    assert seq.benchmark == "MYCAM" and seq.info.fps == 30  # seqinfo.ini wins
    assert seq.classes.names == ("car", "van", "bus", "others", "ignored")
    assert seq.classes.scored == ("car", "van", "bus", "others")
    assert seq.classes.distractor_ids("car") == (2,)
    assert seq.classes.agent_of()[3] == AgentType.BUS_TRUCK
    assert 9 not in seq.gt.cls and len(seq.gt) == 5 * FRAMES  # ignored rows left the gt
    # regions: the gt row of class 9 (frame 2) and ignored.txt's frame 0, on every frame
    assert len(seq.ignored) == 1 + FRAMES
    assert np.array_equal(np.bincount(seq.ignored.frame)[1:], [1, 2] + [1] * (FRAMES - 2))
    assert seq.ignored.xywh[seq.ignored.cls == 9].tolist() == [[700, 10, 80, 40]]
    other = ds.load(tmp_path, "cam02")  # no seqinfo.ini: the description's frame rate
    assert other.info.fps == 25 and len(other.ignored) == 1
    assert rules_for("MYCAM").eval_classes is None  # scored over all classes at once
    classwise = classwise_rules_for("MYCAM")
    assert classwise.min_height == 10 and classwise.classes == seq.classes


def test_unknown_name_lists_built_in_and_described(tmp_path: Path) -> None:
    make_dataset(tmp_path)
    with pytest.raises(ValueError, match=r"unknown dataset 'nope'; known: .*mot15.*traf; "
                                         r"described: mycam"):
        get_dataset("nope", tmp_path)
    with pytest.raises(ValueError, match="described by <data root>/<NAME>/dataset.yaml"):
        get_dataset("nope")


def _error(root: Path, text: str) -> DataError:
    path = make_dataset(root, text)
    with pytest.raises(DataError) as info:
        described.load_description(path)
    assert info.value.path == str(path)
    return info.value


def _line(text: str, fragment: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), 1) if fragment in line)


@pytest.mark.parametrize(("old", "new", "expected", "at"), [
    ("distractors:", "distractor:", "unknown key 'distractor' (did you mean 'distractors'?)",
     "distractor:"),
    ("agent: bus_truck", "agent: truck", "classes.2.agent: unknown agent type 'truck'",
     "truck"),
    ("{id: 4,", "{id: -4,", "classes.3.id: must be a whole number >= 0", "-4"),
    ("{id: 4,", "{id: 2,", "classes.3.id: class id 2 is declared twice", "others"),
    ("{id: 4,", "{id: yes,", "classes.3.id: expected a whole number >= 0, found bool", "yes"),
    ("name: others", "name: Others", "classes.3.name: 'Others': lower case", "Others"),
    ("scored: [car, van, bus, others]", "scored: [car, truck]",
     "scored.1: unknown class 'truck'", "scored"),
    ("scored: [car, van, bus, others]", "scored: [car, ignored]",
     "scored.1: 'ignored' is an ignored class", "scored"),
    ("distractors: {car: [van]}", "distractors: {ignored: [car]}",
     "distractors.ignored: 'ignored' is not a scored class", "distractors"),
    ("distractors: {car: [van]}", "distractors: {car: [car]}",
     "distractors.car.0: 'car' cannot be a distractor of itself", "distractors"),
    ("fps: 25", "fps: 0", "fps: must be a finite number > 0", "fps"),
    ("fps: 25", "fps: fast", "fps: expected a number, found str", "fps"),
    ("min_height: 10", "min_height: -1", "min_height: must be a finite number >= 0",
     "min_height"),
    ("ignored_classes: [ignored]", "ignored_classes: ignored",
     "ignored_classes: expected a list of class names", "ignored_classes"),
    ("name: mycam", "name: MyCam", "name: 'MyCam': lower case", "MyCam"),
    ("name: mycam", "name: traf", "name: 'traf' is a built-in dataset", "traf"),
    ("name: mycam", "name: kitti", "name: 'kitti' is a built-in dataset", "kitti"),
    ("name: mycam", "name: mycam\nbenchmark: OTHER",
     "benchmark: this file is in MYCAM/, but the benchmark is OTHER", "OTHER"),
    ("min_height: 10", "min_height: 10\nfps: 30", "duplicate key 'fps' (lines 2 and 13)",
     "fps: 30"),
])
def test_each_bad_value_names_the_file_and_its_line(tmp_path: Path, old: str, new: str,
                                                    expected: str, at: str) -> None:
    text = DESCRIPTION.replace(old, new)
    error = _error(tmp_path, text)
    assert expected in error.reason
    assert error.line == _line(text, at), (error, text)


def test_required_keys_and_bad_yaml(tmp_path: Path) -> None:
    assert "'classes' is required" in _error(tmp_path, "name: mycam\n").reason
    assert "'name' is required" in _error(tmp_path, "classes: []\n").reason
    error = _error(tmp_path, "name: mycam\nclasses: [\n")
    assert "not valid YAML" in error.reason and error.line is not None


def test_a_broken_description_is_the_error_for_its_name(tmp_path: Path) -> None:
    make_dataset(tmp_path, DESCRIPTION.replace("agent: car}", "agent: auto}", 1))
    with pytest.raises(DataError, match=r"dataset.yaml:4: classes.0.agent: unknown agent type"):
        get_dataset("mycam", tmp_path)


def test_gt_of_an_undeclared_class_names_its_line(tmp_path: Path) -> None:
    make_dataset(tmp_path)
    gt = tmp_path / "MYCAM" / "train" / "cam01" / "gt" / "gt.txt"
    lines = gt.read_text().splitlines()
    lines[5] = lines[5].replace(",1,1,1", ",1,7,1")
    gt.write_text("\n".join(lines) + "\n")
    with pytest.raises(DataError) as info:
        get_dataset("mycam", tmp_path).load(tmp_path, "cam01")
    assert info.value.path == str(gt) and info.value.line == 6
    assert "class 7 (8th value) is not declared" in info.value.reason


def test_ignored_txt_is_checked_line_by_line(tmp_path: Path) -> None:
    make_dataset(tmp_path)
    ignored = tmp_path / "MYCAM" / "train" / "cam01" / "gt" / "ignored.txt"
    ds = get_dataset("mycam", tmp_path)
    for text, reason in ((f"0,0,0,10,10\n{FRAMES + 1},1,1,5,5\n", "past the sequence's last"),
                         ("0,0,0,10,10\n3,1,1,0,5\n", "width and height must be positive"),
                         ("0,0,0,10\n", "expected 5 values")):
        ignored.write_text(text)
        with pytest.raises(DataError, match=reason) as info:
            ds.load(tmp_path, "cam01")
        assert info.value.path == str(ignored)
        assert info.value.line == (1 if text.count("\n") == 1 else 2)


def test_verify_checks_regions_and_scored_classes(tmp_path: Path) -> None:
    make_dataset(tmp_path, DESCRIPTION.replace("scored: [car, van, bus, others]",
                                               "scored: [car, van, bus, others, truck]")
                 .replace("  - {id: 9,", "  - {id: 5, name: truck, agent: bus_truck}\n"
                                         "  - {id: 9,"))
    reports = verify(tmp_path, "mycam")
    assert [r.name for r in reports] == ["cam01", "cam02"]
    assert reports[0].problems == ["scored class 'truck' has no gt box in the 2 train "
                                   "sequence(s) with gt (check its id in "
                                   f"{tmp_path / 'MYCAM' / 'dataset.yaml'}, or leave it out "
                                   "of scored)"]
    assert reports[1].ok and any("no detections" in n for n in reports[1].notices)
    (tmp_path / "MYCAM" / "train" / "cam01" / "gt" / "ignored.txt").write_text(
        "0,0,0,200,60\n3,900,500,100,100\n")
    problems = verify(tmp_path, "mycam", sequences=["cam01"])[0].problems
    assert problems[0] == ("ignored region 900,500,100,100 (gt/ignored.txt line 2) is outside "
                           "the 960x540 frame")


def test_cli_list_and_verify(tmp_path: Path, capsys) -> None:
    make_dataset(tmp_path)
    assert main(["datasets", "list", "--data-root", str(tmp_path)]) == 0
    lines = {line.split()[0]: line for line in capsys.readouterr().out.splitlines() if line}
    assert lines["mycam"].split()[1] == "found" and "MYCAM: described by" in lines["mycam"]
    assert main(["datasets", "verify", "mycam", "--data-root", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "cam01" in out and "car:" in out and "traf" not in out.lower()


def test_config_inline_description(tmp_path: Path, capsys) -> None:
    write_sequence(tmp_path / "data" / "MYCAM2" / "train" / "cam01")
    inline = ("\n".join("      " + line for line in DESCRIPTION.splitlines()[1:]))
    config = tmp_path / "c.yaml"
    config.write_text(f"data_root: data\ndatasets:\n  mycam2:\n    fps: 20\n    description:\n"
                      f"{inline}\nexperiments:\n  cam: {{dataset: mycam2, motion: constvel}}\n")
    loaded = load_config(config)
    assert loaded.options("mycam2").description.benchmark == "MYCAM2"
    assert loaded.experiments["cam"].dataset == "mycam2"
    seq = get_dataset("mycam2").load(tmp_path / "data", "cam01")
    assert seq.classes.scored == ("car", "van", "bus", "others") and len(seq.gt) == 5 * FRAMES
    # in a worker process (spawned, as the process and Dask executors start them)
    code = ("from roadtrack.datasets.registry import get_dataset; "
            "print(get_dataset('mycam2').benchmark)")
    child = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                           env=dict(os.environ), check=True)
    assert child.stdout.strip() == "MYCAM2"
    bad = config.read_text().replace("agent: bus_truck", "agent: lorry")
    config.write_text(bad)
    with pytest.raises(DataError) as info:
        load_config(config)
    assert info.value.path == str(config) and info.value.line == _line(bad, "lorry")
    assert "datasets.mycam2.description.classes.2.agent: unknown agent type" in str(info.value)
    config.write_text("datasets:\n  traf:\n    description: {classes: []}\n")
    with pytest.raises(DataError, match="'traf' is a built-in dataset") as info:
        load_config(config)
    assert info.value.line == 3


def test_config_experiment_on_a_described_dataset(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.delenv("ROADTRACK_DATA", raising=False)
    make_dataset(tmp_path / "data")
    config = tmp_path / "c.yaml"
    config.write_text("data_root: data\nexperiments:\n  cam: {dataset: mycam, motion: rvo}\n")
    assert load_config(config).experiments["cam"].dataset == "mycam"
    (tmp_path / "data" / "MYCAM" / "dataset.yaml").write_text(
        DESCRIPTION.replace("fps: 25", "fps: -2"))
    registry.forget_descriptions()
    with pytest.raises(DataError, match=r"experiments.cam.dataset: .*dataset.yaml:2: fps"):
        load_config(config)


def test_harness_run_end_to_end(tmp_path: Path, capsys) -> None:
    make_dataset(tmp_path / "data")
    out = tmp_path / "run.json"
    assert main(["run", "--motion", "constvel", "--dataset", "mycam", "--data-root",
                 str(tmp_path / "data"), "--detections", "gt-noise:clean", "--out",
                 str(tmp_path / "runs"), "--executor", "serial", "--no-progress",
                 "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "mycam" in text and "traf" not in text.lower()
    payload = json.loads(out.read_text())
    variant = payload["experiments"]["mycam"]["variants"]["constvel"]
    assert set(variant["sequences"]) == {"cam01", "cam02"}
    assert variant["combined"]["GT_Dets"] == 2 * 5 * FRAMES and variant["combined"]["MOTA"] > 50
    outputs = Path(payload["run"]) / "outputs" / "mycam" / "constvel" / "MYCAM-train"
    assert (outputs / "roadtrack" / "data" / "cam01.txt").is_file()
    assert set(variant["classes"]) == {"car", "van", "bus", "others"}


def test_a_worker_process_writes_the_described_classes(tmp_path: Path, capsys) -> None:
    """Spawned workers find the description: the outputs carry its class ids, and every
    scored class is tracked (a worker without it would write class -1 and score nothing)."""
    make_dataset(tmp_path / "data")
    out = tmp_path / "run.json"
    assert main(["run", "--motion", "constvel", "--dataset", "mycam", "--data-root",
                 str(tmp_path / "data"), "--detections", "gt-noise:clean", "--out",
                 str(tmp_path / "runs"), "--executor", "process", "--workers", "1",
                 "--no-progress", "--json", str(out)]) == 0
    payload = json.loads(out.read_text())
    classes = payload["experiments"]["mycam"]["variants"]["constvel"]["classes"]
    assert all(own["combined"]["MOTA"] > 50 for own in classes.values()), classes
    (output,) = Path(payload["run"]).glob("outputs/mycam/constvel/MYCAM-train/*/data/cam01.txt")
    assert {int(line.split(",")[7]) for line in output.read_text().splitlines()} <= {1, 2, 3, 4}
