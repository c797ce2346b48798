"""Dataset registry, data-root precedence and the package's public API."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest

import roadtrack.datasets as api
from roadtrack.datasets.registry import (
    DATASETS,
    Dataset,
    dataset_names,
    get_dataset,
    resolve_data_root,
)
from roadtrack.datasets.textio import DataError


def test_public_api() -> None:
    for name in (
        "DataError",
        "Boxes",
        "SeqInfo",
        "Sequence",
        "EvalRules",
        "rules_for",
        "get_dataset",
        "resolve_data_root",
        "read_gt",
        "read_detections",
        "read_results",
        "write_results",
        "verify",
    ):
        assert name in api.__all__ and hasattr(api, name), name
    assert api.__doc__.startswith("Dataset adapters")


def test_registry_names_case_insensitive() -> None:
    assert dataset_names() == ["detrac", "kitti", "mot15", "mot16", "mot17", "mot20", "synth",
                               "traf"]
    assert get_dataset("MOT17").name == "mot17" and get_dataset("Traf").name == "traf"
    assert sorted(DATASETS) == dataset_names() and DATASETS["mot20"].benchmark == "MOT20"
    for name in dataset_names():
        line = get_dataset(name).describe()
        assert "\n" not in line and line


def test_unknown_dataset_lists_known() -> None:
    with pytest.raises(ValueError, match="unknown dataset 'bdd'; known: detrac, kitti, mot15"):
        get_dataset("bdd")


def test_subclass_registers_and_duplicates_are_refused() -> None:
    class Toy(Dataset):
        name = "toy-test"

    try:
        assert isinstance(get_dataset("TOY-TEST"), Toy)
        with pytest.raises(TypeError, match="registered twice"):
            type("Toy2", (Dataset,), {"name": "toy-test"})
    finally:
        Dataset._registry.pop("toy-test")


def test_data_root_precedence(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    cli, env, config = (tmp_path / n for n in ("cli", "env", "config"))
    for p in (cli, env, config):
        p.mkdir()
    monkeypatch.setenv("ROADTRACK_DATA", str(env))
    assert resolve_data_root(cli, config) == cli
    assert resolve_data_root(None, config) == env
    monkeypatch.delenv("ROADTRACK_DATA")
    assert resolve_data_root(None, config) == config
    monkeypatch.chdir(tmp_path)
    (tmp_path / "data").mkdir()
    assert resolve_data_root() == Path("data")


def test_missing_data_root_says_where_and_how(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("ROADTRACK_DATA", str(tmp_path / "nope"))
    with pytest.raises(DataError) as info:
        resolve_data_root(None, tmp_path)  # env wins over the config, and is missing
    message = str(info.value)
    assert str(tmp_path / "nope") in message and "$ROADTRACK_DATA" in message
    assert "--data-root" in message and "config" in message
    assert resolve_data_root(None, must_exist=False) == tmp_path / "nope"
    monkeypatch.delenv("ROADTRACK_DATA")
    monkeypatch.chdir(tmp_path)
    with pytest.raises(DataError, match="default ./data"):
        resolve_data_root()


def test_available_on_empty_root(tmp_path: Path) -> None:
    """Only the generated dataset is there without any data, and only it says so."""
    available = {n for n in dataset_names() if get_dataset(n).available(tmp_path)}
    assert available == {"synth"}
    assert [n for n in dataset_names() if not get_dataset(n).needs_data_root] == ["synth"]


def test_traf_without_test_split(tmp_path: Path) -> None:
    with pytest.raises(DataError, match="no such folder"):
        get_dataset("traf").sequences(tmp_path, split="test")


def test_registry_on_real_data(shared_data: Path) -> None:
    available = {n for n in dataset_names() if get_dataset(n).available(shared_data)}
    assert available == {"mot15", "mot17", "traf", "synth"}
    mot15 = get_dataset("mot15")
    assert "TUD-Campus" in mot15.sequences(shared_data)
    seq = mot15.load(shared_data, "TUD-Campus")
    assert (seq.info.length, seq.split, seq.benchmark) == (71, "train", "MOT15")
    with pytest.raises(DataError, match="KITTI-16 is a MOT15 test sequence"):
        mot15.load(shared_data, "KITTI-16")
    traf = get_dataset("traf")
    assert len(traf.sequences(shared_data)) == 6
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        seq = traf.load(shared_data, "TRAF53_5", fps=10)
    assert seq.info.fps == 10 and seq.path.name == "TRAF53_5_gt.txt"
