"""The scorer against external numbers: the official devkit and TrackEval 1.3.0.

Every number must be identical (==, not approximately): same matches, same ties, same
floating-point sums. TrackEval is the test-only extra installed by `make install`.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from roadtrack.datasets.rules import rules_for
from roadtrack.harness.scoring.score import load_folder_inputs, score
from tests.tie_sequences import synthetic_sequence

# Official MOTChallenge devkit results for the CEM tracker (motmetrics' test data).
DEVKIT_CEM = {
    "TUD-Campus": dict(MOTA=52.6, IDF1=55.8, FP=13, FN=150, IDSW=7, Frag=7, MT=1, PT=6, ML=1),
    "TUD-Stadtmitte": dict(MOTA=56.4, IDF1=64.5, FP=45, FN=452, IDSW=7, Frag=6, MT=5, PT=4, ML=1),
}
LIF_T_SEQUENCES = [f"MOT17-{n}-FRCNN" for n in ("02", "04", "05", "09", "10", "11", "13")]


@pytest.fixture(scope="module")
def reference():
    if os.environ.get("CI", "").lower() == "true":
        import trackeval  # noqa: F401 - on CI the test extra must be there
    pytest.importorskip("trackeval")
    from roadtrack.harness.scoring import reference

    return reference


def _cem(shared_data: Path):
    return load_folder_inputs(
        "MOT15", shared_data / "MOT15/train", shared_data / "reference/CEM", list(DEVKIT_CEM)
    ).sequences


def test_cem_matches_official_devkit(shared_data: Path) -> None:
    scores = score(_cem(shared_data), rules_for("MOT15"))
    for seq, expected in DEVKIT_CEM.items():
        got = scores.sequences[seq]
        assert round(got["MOTA"], 1) == expected["MOTA"], seq
        assert round(got["IDF1"], 1) == expected["IDF1"], seq
        for key in ("FP", "FN", "IDSW", "Frag", "MT", "PT", "ML"):
            assert got[key] == expected[key], (seq, key)
        # The paper's MOTA leaves FP out: 100 - FN% - IDSW%.
        gt = got["GT_Dets"]
        assert got["MOTA_noFP"] == pytest.approx(100 * (1 - (got["FN"] + got["IDSW"]) / gt))


def _assert_identical(ours: dict, theirs: dict, where: str) -> None:
    mismatched = {k: (ours[k], v) for k, v in theirs.items() if ours[k] != v}
    assert not mismatched, f"{where}: differs from TrackEval: {mismatched}"


def _assert_folder_identical(reference, benchmark: str, gt_root: Path, tracker_dir: Path,
                             names: list[str] | None = None):
    """Score the files with both scorers; every sequence and the combination must be equal."""
    inputs = load_folder_inputs(benchmark, gt_root, tracker_dir, names).sequences
    ours = score(inputs, rules_for(benchmark))
    theirs = reference.trackeval_folder(
        rules_for(benchmark), gt_root, tracker_dir, {s.name: s.length for s in inputs}
    )
    for seq in inputs:
        expected = reference.summarize_trackeval(theirs[seq.name])
        _assert_identical(ours.sequences[seq.name], expected, seq.name)
    combined = reference.summarize_trackeval(theirs["COMBINED_SEQ"])
    _assert_identical(ours.combined, combined, "combined")
    return ours


def test_cem_identical_to_trackeval(shared_data: Path, reference) -> None:
    _assert_folder_identical(reference, "MOT15", shared_data / "MOT15/train",
                             shared_data / "reference/CEM", list(DEVKIT_CEM))


@pytest.mark.slow
def test_lif_t_mot17_identical_to_trackeval(shared_data: Path, reference) -> None:
    """Seven MOT17 sequences with distractor preprocessing, every metric, and the combination."""
    ours = _assert_folder_identical(reference, "MOT17", shared_data / "MOT17/train",
                                    shared_data / "reference/Lif_T")
    assert sorted(ours.sequences) == LIF_T_SEQUENCES
    # Published Lif_T MOT17 train figures are around MOTA 66, IDF1 72: a sanity anchor.
    assert round(ours.combined["MOTA"], 1) == 66.1 and round(ours.combined["IDF1"], 1) == 72.1


@pytest.mark.parametrize("benchmark", ["MOT15", "MOT17", "MOT20"])
def test_synthetic_hard_cases_identical_to_trackeval(benchmark: str, reference) -> None:
    """Ties (integer boxes, exact duplicates), switches, empty frames, ignore and distractor gt."""
    rules = rules_for(benchmark)
    inputs = [
        synthetic_sequence(seed, with_classes=rules.uses_classes, name=f"SYN-{seed:02d}")
        for seed in range(12)
    ]
    ours = score(inputs, rules)
    theirs = reference.trackeval_inputs(inputs, rules)
    for seq in inputs:
        _assert_identical(ours.sequences[seq.name], reference.summarize_trackeval(theirs[seq.name]),
                          seq.name)
    combined = reference.summarize_trackeval(theirs["COMBINED_SEQ"])
    _assert_identical(ours.combined, combined, "combined")
    # The cases must really be hard: switches and conflicts happen.
    assert ours.combined["IDSW"] > 0 and ours.combined["Frag"] > 0 and ours.combined["FP"] > 0


@pytest.mark.parametrize("motion", ["constvel", "simcai"])
def test_own_tracker_outputs_identical_to_trackeval(shared_data: Path, reference,
                                                    motion: str) -> None:
    """What the project's own tracker writes is scored exactly as TrackEval scores it."""
    from roadtrack.datasets import get_dataset
    from roadtrack.harness.runs.track import make_tracker, track_sequence
    from roadtrack.harness.scoring.score import SequenceInput

    inputs = []
    for name in ("MOT17-09-FRCNN", "MOT17-11-FRCNN"):
        seq = load_folder_inputs("MOT17", shared_data / "MOT17/train",
                                 shared_data / "reference/Lif_T", [name]).sequences[0]
        dets = get_dataset("mot17").load(shared_data, name).detections()
        dets = dets.select(dets.conf > 0.1)
        run = track_sequence(make_tracker(motion), name, dets, seq.length)
        inputs.append(SequenceInput(name, seq.gt, run.outputs, seq.length))
    rules = rules_for("MOT17")
    ours = score(inputs, rules)
    theirs = reference.trackeval_inputs(inputs, rules)
    for seq in inputs:
        _assert_identical(ours.sequences[seq.name], reference.summarize_trackeval(theirs[seq.name]),
                          seq.name)
    _assert_identical(ours.combined, reference.summarize_trackeval(theirs["COMBINED_SEQ"]),
                      "combined")
