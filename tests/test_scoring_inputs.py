"""What `harness score` is given: gt the benchmark keeps nothing of, and a gt root set too high.

Both used to pass silently (MOTA -534300) or fail with a bare "no sequences": now they name
the fix. Also: the scorer finds its sequences through datasets/ (the adapters' registry).
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from roadtrack.datasets.rules import rules_for
from roadtrack.datasets.textio import DataError
from roadtrack.harness.scoring import score as score_module
from roadtrack.harness.scoring.score import load_folder_inputs, score

SEQINFO = ("[Sequence]\nname={name}\nimDir=img1\nframeRate=10\nseqLength={length}\n"
           "imWidth=640\nimHeight=480\nimExt=.jpg\n")


def _row(frame: int, ident: int, cls: int, conf: int = 1) -> str:
    return f"{frame},{ident},{10 * ident},20,30,40,{conf},{cls},1"


def make_sequence(split: Path, name: str, rows: list[str], length: int = 5) -> Path:
    """A MOTChallenge sequence folder with 9-column gt, and a tracker output equal to its gt."""
    folder = split / name
    (folder / "gt").mkdir(parents=True)
    (folder / "seqinfo.ini").write_text(SEQINFO.format(name=name, length=length))
    (folder / "gt" / "gt.txt").write_text("".join(f"{r}\n" for r in rows))
    tracker = split.parent / "tracker"
    tracker.mkdir(exist_ok=True)
    lines = [f"{r.split(',')[0]},{r.split(',')[1]},{','.join(r.split(',')[2:6])},1,-1,-1,-1"
             for r in rows]
    (tracker / f"{name}.txt").write_text("".join(f"{line}\n" for line in lines))
    return folder


CARS = [_row(f, i, cls=3) for f in range(1, 6) for i in (1, 2)]  # class 3 = car


@pytest.fixture
def cars(tmp_path: Path) -> Path:
    """Vehicle gt in two sequences: MOT17 keeps none of it."""
    split = tmp_path / "VEH" / "train"
    make_sequence(split, "VEH-01", CARS)
    make_sequence(split, "VEH-02", CARS[:4])
    return split


def test_gt_the_benchmark_keeps_nothing_of_is_refused(cars: Path) -> None:
    tracker = cars.parent / "tracker"
    with pytest.raises(DataError) as info:
        load_folder_inputs("MOT17", cars, tracker)
    message = str(info.value)
    assert str(cars) in message and "MOT17 keeps no gt box" in message
    assert "3 (car) x 14" in message  # the classes found in the gt
    assert "only class 1 (pedestrian)" in message  # what the rules keep
    assert "--benchmark TRAF or SYNTH" in message  # a benchmark that fits
    # The same gt under a benchmark that scores every class: perfect scores.
    inputs = load_folder_inputs("TRAF", cars, tracker)
    scores = score(inputs.sequences, rules_for("TRAF"))
    assert scores.combined["MOTA"] == 100.0 and scores.combined["GT_Dets"] == 14


def test_an_empty_or_ignored_sequence_among_others_is_scored(cars: Path) -> None:
    """Only the whole input keeping nothing is an error, not one sequence keeping nothing."""
    people = [_row(f, 1, cls=1) for f in range(1, 6)]
    make_sequence(cars, "MIX-01", people)
    make_sequence(cars, "MIX-02", [_row(f, 1, cls=1, conf=0) for f in range(1, 6)])  # ignored
    make_sequence(cars, "MIX-03", [_row(f, 1, cls=7) for f in range(1, 6)])  # static people
    inputs = load_folder_inputs("MOT17", cars, cars.parent / "tracker")
    assert [s.name for s in inputs.sequences] == ["MIX-01", "MIX-02", "MIX-03", "VEH-01", "VEH-02"]
    scores = score(inputs.sequences, rules_for("MOT17"))
    assert scores.combined["GT_Dets"] == 5 and scores.sequences["VEH-01"]["GT_Dets"] == 0
    # ...and one sequence alone that keeps nothing is refused when it is all that is scored.
    with pytest.raises(DataError, match="MOT17 keeps no gt box"):
        load_folder_inputs("MOT17", cars, cars.parent / "tracker", ["MIX-02"])


def test_all_gt_marked_ignore_says_so(tmp_path: Path) -> None:
    split = tmp_path / "X" / "train"
    make_sequence(split, "S", [_row(f, 1, cls=1, conf=0) for f in range(1, 4)])
    with pytest.raises(DataError, match=r"every gt box is marked 0 \(ignore\) in the conf"):
        load_folder_inputs("TRAF", split, split.parent / "tracker")


def test_no_gt_at_all_is_server_only_not_refused(tmp_path: Path) -> None:
    """A test split has no gt files: nothing the rules dropped, so nothing to refuse."""
    folder = tmp_path / "MOT17" / "test" / "MOT17-01-FRCNN"
    folder.mkdir(parents=True)
    (folder / "seqinfo.ini").write_text(SEQINFO.format(name=folder.name, length=5))
    inputs = load_folder_inputs("MOT17", folder.parent, tmp_path)
    assert inputs.sequences == [] and inputs.server_only == ["MOT17-01-FRCNN"]


def test_gt_root_one_level_too_high_names_the_split(cars: Path) -> None:
    tracker = cars.parent / "tracker"
    with pytest.raises(DataError) as info:
        load_folder_inputs("MOT17", cars.parent, tracker)
    message = str(info.value)
    assert message.startswith(f"{cars.parent}: no sequences here")
    assert f"{cars} holds 2 sequences: use --gt-root {cars}" in message
    # Two levels (the data root): the split is found below it.
    with pytest.raises(DataError, match=re.escape(f"use --gt-root {cars}") + "$"):
        load_folder_inputs("MOT17", cars.parent.parent, tracker)
    # A sequence's own folder: its split folder is the one to give.
    with pytest.raises(DataError, match=re.escape(f"one sequence: use --gt-root {cars} ")):
        load_folder_inputs("MOT17", cars / "VEH-01", tracker)


def test_gt_root_too_high_on_the_real_data(shared_data: Path, tmp_path: Path) -> None:
    train = shared_data / "MOT17" / "train"
    for root in (shared_data / "MOT17", shared_data):
        with pytest.raises(DataError) as info:
            load_folder_inputs("MOT17", root, tmp_path)
        assert f"{train} holds 7 sequences: use --gt-root {train}" in str(info.value)
    raw = shared_data / "TRAF" / "raw"
    with pytest.raises(DataError, match=re.escape(f"{raw} holds 6 sequences: use --gt-root {raw}")):
        load_folder_inputs("TRAF", shared_data, tmp_path)
    with pytest.raises(DataError, match="holds TRAF raw gt files"):
        load_folder_inputs("MOT17", raw, tmp_path)


def test_scoring_asks_datasets_for_its_sequences(shared_data: Path, cars: Path) -> None:
    """No adapter module is imported by the scorer: the registry finds and loads sequences."""
    from roadtrack.datasets.registry import open_folder

    tree = ast.parse(Path(score_module.__file__).read_text())
    imported = {node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)}
    assert not imported & {"roadtrack.datasets.mot", "roadtrack.datasets.traf"}, imported
    assert not hasattr(score_module, "_gt_sources") and not hasattr(score_module, "_load_gt")
    found = open_folder("TRAF", shared_data / "TRAF" / "raw")
    assert found.names == ["TRAF29", "TRAF53_1", "TRAF53_2", "TRAF53_5", "TRAF53_6", "TRAF53_7"]
    assert open_folder("MOT17", cars).load("VEH-02").info.length == 5
