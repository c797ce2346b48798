"""The stage cache survives damaged entries, clears only its own files, and TorchScript re-ID
models load only from a path given explicitly (fault-injection report, items 1 to 3)."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from roadtrack.datasets.boxes import Boxes
from roadtrack.harness.cli import main
from roadtrack.harness.detection import cache as cache_module
from roadtrack.harness.detection.base import Detector, get_embedder
from roadtrack.harness.detection.cache import CorruptEntryWarning, StageCache, key_hash
from roadtrack.harness.detection.stage import detect
from tests.test_detection_cache import FakeSeq

DAY = 86400.0


class TwoBoxes(Detector):
    """A frame-free source that counts its calls (so a recomputation shows)."""

    name = "test-reliability-two-boxes"
    needs_images = False
    calls = 0

    def input_fingerprint(self, seq) -> str:
        return seq.content

    def detect_sequence(self, seq) -> Boxes:
        type(self).calls += 1
        return Boxes.sorted_by_frame(
            frame=np.array([1, 2]), id=np.array([-1, -1]),
            xywh=np.array([[1.0, 2, 3, 4], [5, 6, 7, 8]]), conf=np.array([0.9, 0.8]),
            cls=np.array([1, 3]))


@pytest.fixture
def cache(tmp_path: Path) -> StageCache:
    TwoBoxes.calls = 0
    return StageCache(tmp_path / "cache")


def _fill(cache: StageCache, content: str = "v1") -> tuple[Path, Path]:
    """One detections entry; its (meta, data) paths."""
    result = detect(FakeSeq(content), TwoBoxes(), cache)
    folder = cache.root / "detections"
    digest = key_hash(result.key)
    return folder / f"{digest}.json", folder / f"{digest}.npz"


def _edit(**fields: object) -> Callable[[Path, Path], None]:
    """Rewrite fields of the meta (None: drop the field)."""
    def corrupt(meta: Path, data: Path) -> None:
        record = json.loads(meta.read_text())
        for name, value in fields.items():
            record.pop(name) if value is None else record.__setitem__(name, value)
        meta.write_text(json.dumps(record))
    return corrupt


def _text(text: str) -> Callable[[Path, Path], None]:
    return lambda meta, data: meta.write_text(text)


def _folder_for_npz(meta: Path, data: Path) -> None:
    data.unlink()
    data.mkdir()


def _flip_byte(meta: Path, data: Path) -> None:
    blob = bytearray(data.read_bytes())
    blob[len(blob) // 2] ^= 0xFF
    data.write_bytes(bytes(blob))


def _garbage_with_its_checksum(meta: Path, data: Path) -> None:
    data.write_bytes(b"not an npz archive")
    _edit(sha256=hashlib.sha256(b"not an npz archive").hexdigest(), bytes=18)(meta, data)


CORRUPTIONS = {
    "meta []": _text("[]"),
    "meta null": _text("null"),
    "meta a string": _text('"entry"'),
    "meta not JSON": _text("{"),
    "no key": _edit(key=None),
    "key a list": _edit(key=[]),
    "created a string": _edit(created="yesterday"),
    "sha256 a number": _edit(sha256=5),
    "bytes a bool": _edit(bytes=True),
    "npz a folder": _folder_for_npz,
    "npz missing": lambda meta, data: data.unlink(),
    "checksum mismatch": _flip_byte,
    "npz unreadable, checksum matching": _garbage_with_its_checksum,
}


@pytest.mark.parametrize("corrupt", CORRUPTIONS.values(), ids=CORRUPTIONS.keys())
def test_item1_malformed_entries_are_corrupt_not_crashes(cache: StageCache, corrupt, capsys
                                                         ) -> None:
    """Item 1: every malformed entry (meta not an object, fields missing or ill-typed, npz
    unreadable or not a file, checksum mismatch) is listed as corrupt, `cache ls` exits 0,
    a run warns and recomputes (then reuses the fresh entry), and `clear` removes it."""
    meta, data = _fill(cache)
    corrupt(meta, data)
    with pytest.warns(CorruptEntryWarning, match="corrupt"):
        (entry,) = cache.entries()
    assert entry.corrupt and entry.kind == "detections" and entry.hash == meta.stem
    listing = cache.root.parent / "ls.json"
    assert main(["cache", "ls", "--json", str(listing), "--cache-dir", str(cache.root)]) == 0
    assert "1 entries in" in capsys.readouterr().out
    assert json.loads(listing.read_text())[0]["corrupt"] == entry.corrupt

    with pytest.warns(CorruptEntryWarning, match="corrupt"):
        again = detect(FakeSeq(), TwoBoxes(), cache)
    assert not again.reused and TwoBoxes.calls == 2
    assert np.array_equal(again.detections.xywh, [[1.0, 2, 3, 4], [5, 6, 7, 8]])
    assert detect(FakeSeq(), TwoBoxes(), cache).reused  # stored afresh

    corrupt(meta, data)
    assert main(["cache", "clear", "--cache-dir", str(cache.root)]) == 0
    assert "removed 1 entries" in capsys.readouterr().out
    assert list((cache.root / "detections").iterdir()) == []


def test_item1_an_npz_name_holding_a_full_folder_is_computed_uncached(cache: StageCache
                                                                      ) -> None:
    """Item 1: a folder with contents where the npz belongs cannot be replaced: the run warns
    and returns the computed result instead of failing (IsADirectoryError); nothing in that
    folder is deleted."""
    meta, data = _fill(cache)
    data.unlink()
    (data / "keep").mkdir(parents=True)
    with pytest.warns(CorruptEntryWarning) as record:
        again = detect(FakeSeq(), TwoBoxes(), cache)
    messages = " | ".join(str(w.message) for w in record)
    assert "is a folder" in messages and "left in place" in messages and "not cached" in messages
    assert not again.reused and len(again.detections) == 2
    assert (data / "keep").is_dir()
    with pytest.warns(CorruptEntryWarning, match="left in place"):
        cache.clear()
    assert (data / "keep").is_dir()


@pytest.mark.slow
def test_item1_run_recomputes_a_meta_holding_an_empty_list(shared_data: Path, tmp_path: Path,
                                                           capsys) -> None:
    """Item 1, through the CLI: `harness run` with a cache meta of `[]` exits 0 (it raised
    TypeError), says the entry was corrupt, and leaves one good entry."""
    root = tmp_path / "cache"
    common = ["--dataset", "traf", "--sequences", "TRAF53_5", "--data-root", str(shared_data),
              "--detections", "gt-noise:clean", "--cache-dir", str(root)]
    assert main(["detect", *common]) == 0
    (meta,) = (root / "detections").glob("*.json")
    meta.write_text("[]")
    assert main(["run", "--motion", "constvel", *common, "--out", str(tmp_path / "o"),
                 "--executor", "serial", "--no-progress", "--repeats", "1"]) == 0
    assert "corrupt" in capsys.readouterr().err
    assert [e.corrupt for e in StageCache(root).entries()] == [None]


def _entry_copy(meta: Path, data: Path, folder: Path, digest: str = "ab" * 12) -> None:
    """A good entry's two files copied into `folder` under another hash."""
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(meta, folder / f"{digest}.json")
    shutil.copy(data, folder / f"{digest}.npz")


def test_item2_clear_deletes_only_entries_and_never_through_links(cache: StageCache,
                                                                  tmp_path: Path,
                                                                  capsys) -> None:
    """Item 2: `cache clear` removes the cache's entries and leftovers only: a stray JSON (even
    an entry-shaped one with `created` 0), other temporary files, an entry-like pair in a
    folder that `features` links to, and the target of an entry file that is a link all stay;
    a meta without `created` is aged by its file time, not taken as infinitely old."""
    meta, data = _fill(cache)
    folder = cache.root / "detections"
    stray = {"key": {}, "created": 0, "sha256": "0" * 64, "bytes": 0}
    (folder / "notes.json").write_text(json.dumps(stray))
    (folder / "notes.npz").write_bytes(b"mine")
    (folder / ".notes.tmp").write_text("mine")
    leftover = folder / f".{'cd' * 12}.npz.123.tmp"
    leftover.write_bytes(b"interrupted")
    elsewhere = tmp_path / "elsewhere"
    _entry_copy(meta, data, elsewhere)
    (cache.root / "features").symlink_to(elsewhere, target_is_directory=True)
    outside = tmp_path / "outside.npz"  # an entry whose data file is a link out of the cache
    shutil.copy(data, outside)
    blob = data.read_bytes()
    linked = folder / f"{'ef' * 12}"
    shutil.copy(meta, linked.with_suffix(".json"))
    linked.with_suffix(".npz").symlink_to(outside)
    undated = folder / f"{'12' * 12}"  # a whole entry but for `created`
    _entry_copy(meta, data, folder, undated.name)
    _edit(created=None)(undated.with_suffix(".json"), undated.with_suffix(".npz"))

    assert main(["cache", "clear", "--older-than", "1d", "--cache-dir", str(cache.root)]) == 0
    out, err = capsys.readouterr()
    assert "removed 0 entries" in out and "features is a symbolic link" in err
    assert undated.with_suffix(".json").exists()  # fresh by its file time
    old = time.time() - 3 * DAY
    os.utime(undated.with_suffix(".json"), (old, old))
    with pytest.warns(cache_module.CacheLayoutWarning):
        assert cache.clear(older_than_s=DAY) == 1
    assert not undated.with_suffix(".json").exists()

    assert main(["cache", "clear", "--cache-dir", str(cache.root)]) == 0
    assert "removed 2 entries" in capsys.readouterr().out  # the good one, the linked one
    assert sorted(p.name for p in folder.iterdir()) == [".notes.tmp", "notes.json", "notes.npz"]
    assert json.loads((folder / "notes.json").read_text()) == stray
    assert sorted(p.name for p in elsewhere.iterdir()) == [f"{'ab' * 12}.json",
                                                           f"{'ab' * 12}.npz"]
    assert outside.read_bytes() == blob
    assert (cache.root / "features").is_symlink()


def test_item2_runs_read_and_write_nothing_through_links(cache: StageCache,
                                                         tmp_path: Path) -> None:
    """Item 2: a run does not follow links out of the cache either: an entry whose npz links
    elsewhere is recomputed (not read), and a `features` folder that is a link is not used."""
    meta, data = _fill(cache)
    outside = tmp_path / "outside.npz"
    data.rename(outside)
    data.symlink_to(outside)
    with pytest.warns(CorruptEntryWarning, match="symbolic link"):
        assert not detect(FakeSeq(), TwoBoxes(), cache).reused
    assert outside.is_file() and not data.is_symlink()

    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (cache.root / "features").symlink_to(elsewhere, target_is_directory=True)
    with pytest.warns(cache_module.CacheLayoutWarning, match="symbolic link"):
        arrays, reused = cache.get_or_compute("features", {"k": 1},
                                              lambda: {"features": np.ones((2, 3))})
    assert not reused and arrays["features"].shape == (2, 3)
    assert list(elsewhere.iterdir()) == []


@pytest.mark.filterwarnings("ignore:`torch.jit:FutureWarning")
def test_item3_torchscript_only_from_the_explicit_file(tmp_path: Path, monkeypatch) -> None:
    """Item 3: a TorchScript model (torch.jit.load runs its code) loads only from the path the
    user gave, an existing regular file, never from a fallback (torch hub folder, `~`), and
    only with the bytes that were fingerprinted: a file swapped afterwards is refused."""
    torch = pytest.importorskip("torch")
    from roadtrack.harness.detection.torchscript import torchscript_file

    monkeypatch.setenv("TORCH_HOME", str(tmp_path / "torch"))
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    (tmp_path / "home").mkdir()
    (tmp_path / "home" / "model.pt").write_bytes(b"would be run")
    hub = tmp_path / "torch" / "hub" / "checkpoints"
    hub.mkdir(parents=True)
    (hub / "re-ID model").write_bytes(b"would be run")
    loads: list[object] = []
    real_load = torch.jit.load
    monkeypatch.setattr(torch.jit, "load", lambda *a, **k: loads.append(a) or real_load(*a, **k))
    for refused in (None, "", tmp_path, tmp_path / "missing.pt", "~/model.pt", 3):
        with pytest.raises(ValueError, match="TorchScript model"):
            torchscript_file("cnn model", refused)
    with pytest.raises(ValueError, match="regular file"):
        get_embedder("cnn", model=str(hub))
    assert loads == []

    def scripted(path: Path, dim: int) -> None:
        net = torch.nn.Sequential(torch.nn.Conv2d(3, dim, 3), torch.nn.AdaptiveAvgPool2d(1),
                                  torch.nn.Flatten())
        torch.jit.script(net).save(str(path))

    model = tmp_path / "reid.pt"
    scripted(model, 8)
    assert torchscript_file("cnn model", str(model)) == model
    first_sha = hashlib.sha256(model.read_bytes()).hexdigest()
    reid = get_embedder("cnn", model=str(model), device="cpu")
    scripted(model, 5)  # swapped after the embedder (and its cache key) was made
    assert reid.fingerprint()["model"] == f"sha256:{first_sha}"
    with pytest.raises(ValueError, match="changed since"):
        reid.embed(np.zeros((20, 20, 3), np.uint8), np.array([[1.0, 1.0, 5.0, 5.0]]))
    assert loads == []
    assert get_embedder("cnn", model=str(model), device="cpu").dim == 5
    assert len(loads) == 1
