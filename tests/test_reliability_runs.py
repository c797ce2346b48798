"""Runs never reuse what their inputs no longer support (issue 11, items 1, 8 and 15)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest

from roadtrack.harness.cli import main
from roadtrack.harness.runs import track
from roadtrack.harness.runs.track import make_tracker, time_passes
from roadtrack.harness.runs.units import GROUP_LIMIT, groups_of

SEQ = "MOT17-09-FRCNN"


def _copy_sequence(shared_data: Path, root: Path) -> Path:
    """gt, det and seqinfo of one MOT17 sequence in a data root of the test's own."""
    source, target = shared_data / "MOT17/train" / SEQ, root / "MOT17/train" / SEQ
    for part in ("gt", "det"):
        shutil.copytree(source / part, target / part)
    shutil.copy(source / "seqinfo.ini", target / "seqinfo.ini")
    return target


def _run(config: Path, out: Path, capsys, *extra: str) -> tuple[pd.DataFrame, str]:
    assert main(["run", "--config", str(config), "--out", str(out), "--executor", "serial",
                 "--no-progress", "--no-cache", *extra]) == 0
    captured = capsys.readouterr()
    (folder,) = out.iterdir()
    return pd.read_csv(folder / "metrics.csv"), captured.out + captured.err


@pytest.fixture()
def one_sequence(shared_data: Path, tmp_path: Path) -> tuple[Path, Path]:
    root = tmp_path / "data"
    folder = _copy_sequence(shared_data, root)
    config = tmp_path / "c.yaml"
    config.write_text(f"data_root: {root}\nexperiments:\n  e: {{dataset: mot17, "
                      f"sequences: [{SEQ}], motion: constvel}}\n")
    return config, folder


def test_data_changed_in_place_reruns_the_unit(one_sequence, tmp_path: Path, capsys) -> None:
    """Item 1: the run id hashes config and code; a det file cut in half in place used to be
    reused ("0 of 1 units run now", the old MOTA). The unit's input fingerprint catches it."""
    config, folder = one_sequence
    before, _ = _run(config, tmp_path / "runs", capsys)
    det = folder / "det/det.txt"
    lines = det.read_text().splitlines(keepends=True)
    det.write_text("".join(lines[: len(lines) // 2]))
    after, text = _run(config, tmp_path / "runs", capsys)
    assert "(1 of 1 units run now)" in text
    fresh, _ = _run(config, tmp_path / "fresh", capsys, "--fresh")
    assert after.MOTA.iloc[-1] == fresh.MOTA.iloc[-1] != before.MOTA.iloc[-1]
    _, again = _run(config, tmp_path / "runs", capsys)  # unchanged since: reused
    assert "(0 of 1 units run now)" in again


@pytest.mark.parametrize("damage", ["[]", "null", "drop frames"])
def test_a_damaged_record_is_incomplete_not_a_crash(one_sequence, tmp_path: Path, capsys,
                                                    damage: str) -> None:
    """Item 8: a record holding [] (AttributeError) or missing `frames` with the output hash
    intact (KeyError) crashed the next run; it is an incomplete unit, run again."""
    config, _ = one_sequence
    before, _ = _run(config, tmp_path / "runs", capsys)
    (record,) = (next((tmp_path / "runs").iterdir()) / "units").glob("*.json")
    if damage == "drop frames":
        data = json.loads(record.read_text())
        del data["frames"]
        record.write_text(json.dumps(data))
    else:
        record.write_text(damage)
    after, text = _run(config, tmp_path / "runs", capsys)
    assert "(1 of 1 units run now)" in text
    pd.testing.assert_frame_equal(before.drop(columns=["FPS", "FPS_floor"]),
                                  after.drop(columns=["FPS", "FPS_floor"]))


def test_a_large_grid_is_announced_and_refused_before_anything_is_written(
        tmp_path: Path, capsys) -> None:
    """Item 15: a 1000-variant grid ran without a word; now the count is said before running
    and a count above --max-units (default 500) is refused until confirmed."""
    config = tmp_path / "g.yaml"
    config.write_text("experiments:\n  e: {dataset: synth, sequences: [sparse-10], "
                      "motion: constvel, tracker: {max_age: [" + ", ".join(
                          str(a) for a in range(10, 511)) + "]}}\n")
    out = tmp_path / "runs"
    assert main(["run", "--config", str(config), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "501 units to run (501 planned) is more than 500" in err
    assert "--max-units 501" in err and not out.exists()
    small = tmp_path / "s.yaml"
    small.write_text("experiments:\n  e: {dataset: synth, sequences: [sparse-10], "
                     "motion: constvel, tracker: {max_age: [10, 20, 30]}}\n")
    base = ["run", "--config", str(small), "--out", str(out), "--no-progress", "--executor",
            "serial"]
    assert main([*base, "--max-units", "2"]) == 2
    assert main([*base, "--max-units", "3"]) == 0
    assert "3 units planned, 3 to run, 0 complete" in capsys.readouterr().err


def test_groups_are_bounded_and_units_saved_as_they_complete(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """Item 15: all variants of a sequence ran as one group and saved nothing until it ended.
    Groups hold GROUP_LIMIT variants at most, and each unit is handed over for saving as soon
    as its last pass is done, before the next tracker's last pass."""
    from tests.test_timing import _detections

    class Fake:
        def __init__(self, experiment: str, sequence: str, k: int) -> None:
            self.experiment, self.sequence, self.k = experiment, sequence, k
            self.seed = 0  # a group is one experiment, seed and sequence

    units = [Fake("e", "A", k) for k in range(2 * GROUP_LIMIT + 3)] + [Fake("e", "B", 0)]
    assert [len(g) for g in groups_of(units)] == [GROUP_LIMIT, GROUP_LIMIT, 3, 1]
    assert [u.k for g in groups_of(units) for u in g][:GROUP_LIMIT + 1] == list(
        range(GROUP_LIMIT + 1))

    events: list[str] = []
    real = track.track_sequence

    def recording(tracker, *args, **kwargs):
        events.append(f"pass {trackers.index(tracker)}")
        return real(tracker, *args, **kwargs)

    monkeypatch.setattr(track, "track_sequence", recording)
    trackers = [make_tracker("constvel"), make_tracker("rvo")]
    time_passes(trackers, "S", _detections(), 6, repeats=2,
                on_done=lambda i, timing: events.append(f"done {i}"))
    assert events == ["pass 0", "pass 1", "pass 0", "pass 1", "pass 0", "done 0", "pass 1",
                      "done 1"]
