"""The tests' data root: $ROADTRACK_DATA wins, a missing data set skips (fails on CI) and says
which variable to set."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests import conftest


def make_root(folder: Path, *names: str) -> Path:
    for name in names:
        (folder / name).mkdir(parents=True)
    return folder


@pytest.fixture
def no_ci(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("CI", raising=False)


def test_roadtrack_data_is_honoured(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                    no_ci) -> None:
    root = make_root(tmp_path / "elsewhere", *conftest.DATA_SETS)
    monkeypatch.setenv("ROADTRACK_DATA", str(root))
    assert conftest.data_root() == root
    assert conftest.find_shared_data() == root


def test_a_relative_roadtrack_data_is_made_absolute(tmp_path: Path,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("ROADTRACK_DATA", "rel/data")
    assert conftest.data_root() == tmp_path / "rel" / "data"  # tests that chdir still find it


@pytest.mark.parametrize("value", [None, ""])
def test_unset_or_empty_means_shared_data_beside_the_repo(monkeypatch: pytest.MonkeyPatch,
                                                           value: str | None) -> None:
    if value is None:
        monkeypatch.delenv("ROADTRACK_DATA", raising=False)
    else:
        monkeypatch.setenv("ROADTRACK_DATA", value)
    repo = Path(__file__).resolve().parents[1]
    assert conftest.data_root() == repo.parent / "shared" / "data"


def test_missing_root_skips_naming_the_path_and_the_variable(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, no_ci
) -> None:
    monkeypatch.setenv("ROADTRACK_DATA", str(tmp_path / "nope"))
    with pytest.raises(pytest.skip.Exception) as info:
        conftest.find_shared_data()
    message = str(info.value)
    assert f"real data not found at {tmp_path / 'nope'}" in message
    assert "set ROADTRACK_DATA to the folder holding MOT15/, MOT17/, TRAF/" in message
    assert "shared/data/README.md" in message


def test_missing_root_fails_on_ci(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("ROADTRACK_DATA", str(tmp_path / "nope"))
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="set ROADTRACK_DATA"):
        conftest.find_shared_data()


def test_a_root_lacking_a_data_set_names_it(tmp_path: Path,
                                            monkeypatch: pytest.MonkeyPatch) -> None:
    root = make_root(tmp_path / "partial", "MOT17")
    monkeypatch.setenv("ROADTRACK_DATA", str(root))
    monkeypatch.delenv("CI", raising=False)
    with pytest.raises(pytest.skip.Exception, match=f"at {root} lacks MOT15, TRAF"):
        conftest.find_shared_data()
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="set ROADTRACK_DATA"):
        conftest.find_shared_data()
