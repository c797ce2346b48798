"""TRAF: the authors' gt format scored end to end, identical to TrackEval on the same boxes."""

from __future__ import annotations

import json
import os
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from roadtrack.datasets.boxes import Boxes
from roadtrack.datasets.motfiles import write_results
from roadtrack.datasets.rules import rules_for
from roadtrack.datasets.traf import load_raw
from roadtrack.harness.cli import main
from roadtrack.harness.scoring.score import SequenceInput, load_folder_inputs, score


def _noisy(gt: Boxes, seed: int) -> Boxes:
    """A plausible tracker: misses, jitter, an id switch every so often, some false positives."""
    rng = np.random.default_rng(seed)
    keep = rng.random(len(gt)) > 0.1
    xywh = gt.xywh[keep] + rng.normal(0, 2.0, (keep.sum(), 4)) * [1, 1, 0.5, 0.5]
    ids = gt.id[keep].copy()
    ids[gt.frame[keep] > 700] += 1000  # every track switches id once mid-sequence
    fp = rng.choice(len(gt), len(gt) // 20)
    frames = np.concatenate([gt.frame[keep], gt.frame[fp]])
    return Boxes.sorted_by_frame(
        frame=frames, id=np.concatenate([ids, 5000 + np.arange(len(fp))]),
        xywh=np.vstack([xywh, gt.xywh[fp] + [40.0, 25.0, 0, 0]]), conf=np.ones(len(frames)),
    )


@pytest.fixture(scope="module")
def traf_inputs(shared_data: Path) -> list[SequenceInput]:
    out = []
    for name in ("TRAF53_1", "TRAF53_7"):  # the two with repeated (frame, id) pairs
        with pytest.warns(UserWarning):
            seq, _report = load_raw(shared_data / "TRAF/raw" / f"{name}_gt.txt")
        out.append(SequenceInput(name, seq.gt, _noisy(seq.gt, 0), seq.info.length))
    return out


@pytest.mark.slow
def test_traf_identical_to_trackeval(traf_inputs: list[SequenceInput]) -> None:
    if os.environ.get("CI", "").lower() == "true":
        import trackeval  # noqa: F401
    pytest.importorskip("trackeval")
    from roadtrack.harness.scoring.reference import summarize_trackeval, trackeval_inputs

    rules = rules_for("TRAF")
    ours = score(traf_inputs, rules)
    theirs = trackeval_inputs(traf_inputs, rules)
    for seq in traf_inputs:
        expected = summarize_trackeval(theirs[seq.name])
        assert {k: ours.sequences[seq.name][k] for k in expected} == expected, seq.name
    assert ours.combined["IDSW"] > 0 and 0 < ours.combined["MOTA"] < 100


def test_score_traf_raw_gt_folder_from_cli(shared_data: Path, tmp_path: Path,
                                           traf_inputs: list[SequenceInput]) -> None:
    """`--gt-root` may be the authors' raw folder; the duplicate rule applies there too."""
    for seq in traf_inputs:
        write_results(tmp_path / f"{seq.name}.txt", replace(seq.tracker))
    rc = main(["score", "--benchmark", "TRAF", "--gt-root", str(shared_data / "TRAF/raw"),
               "--tracker-dir", str(tmp_path), "--sequences", "TRAF53_1,TRAF53_7",
               "--json", str(tmp_path / "s.json"), "--quiet"])
    assert rc == 0
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        inputs = load_folder_inputs("TRAF", shared_data / "TRAF/raw", tmp_path, ["TRAF53_7"])
    assert any("relabelled 259" in str(w.message) for w in caught)
    (seq,) = inputs.sequences
    # 259 relabelled boxes stay gt (a distinct agent), so GT_Dets counts every line's boxes
    raw_boxes = sum(int(line.split(",")[1]) for line in
                    (shared_data / "TRAF/raw/TRAF53_7_gt.txt").read_text().splitlines())
    assert len(seq.gt) == raw_boxes
    scored = json.loads((tmp_path / "s.json").read_text())["sequences"]
    assert sorted(scored) == ["TRAF53_1", "TRAF53_7"]
    assert scored["TRAF53_7"]["GT_Dets"] == raw_boxes  # the CLI scored the relabelled gt too
