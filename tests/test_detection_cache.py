"""The stage cache: hit, miss, invalidation, corruption, interruption, listing, clearing."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest

from roadtrack.datasets.boxes import Boxes
from roadtrack.harness.detection.base import Detector
from roadtrack.harness.detection.cache import CorruptEntryWarning, StageCache, parse_age
from roadtrack.harness.detection.stage import detect


class CountingSource(Detector):
    """A frame-free source whose output depends on its parameter and its input."""

    name = "test-counting"
    needs_images = False
    calls = 0

    def __init__(self, shift: float = 0.0) -> None:
        self.shift = shift

    def input_fingerprint(self, seq) -> str:
        return seq.content

    def detect_sequence(self, seq) -> Boxes:
        type(self).calls += 1
        return Boxes.sorted_by_frame(
            frame=np.array([2, 1]), id=np.array([-1, -1]),
            xywh=np.array([[1.0, 2, 3, 4], [5, 6, 7, 8]]) + self.shift, conf=np.array([0.9, 0.8]),
            cls=np.array([1, 3]))


class FakeSeq:
    benchmark, name, split = "MOT17", "SEQ-01", "train"

    def __init__(self, content: str = "v1") -> None:
        self.content = content


@pytest.fixture
def cache(tmp_path: Path) -> StageCache:
    CountingSource.calls = 0
    return StageCache(tmp_path / "cache")


def test_hit_after_miss_returns_identical_boxes(cache: StageCache) -> None:
    first = detect(FakeSeq(), CountingSource(), cache)
    second = detect(FakeSeq(), CountingSource(), cache)
    assert (first.reused, second.reused, CountingSource.calls) == (False, True, 1)
    for name in ("frame", "xywh", "conf", "cls"):
        assert np.array_equal(getattr(first.detections, name), getattr(second.detections, name))
    assert second.seconds == 0.0


def test_any_change_of_parameter_or_input_recomputes(cache: StageCache) -> None:
    detect(FakeSeq("v1"), CountingSource(0.0), cache)
    detect(FakeSeq("v1"), CountingSource(1.0), cache)  # a parameter changed
    detect(FakeSeq("v2"), CountingSource(0.0), cache)  # the input changed
    assert CountingSource.calls == 3
    assert len(cache.entries()) == 3


def test_corrupt_entry_is_reported_and_recomputed(cache: StageCache) -> None:
    detect(FakeSeq(), CountingSource(), cache)
    (data,) = (cache.root / "detections").glob("*.npz")
    blob = bytearray(data.read_bytes())
    blob[len(blob) // 2] ^= 0xFF
    data.write_bytes(bytes(blob))
    with pytest.warns(CorruptEntryWarning, match="corrupt"):
        again = detect(FakeSeq(), CountingSource(), cache)
    assert not again.reused and CountingSource.calls == 2
    assert detect(FakeSeq(), CountingSource(), cache).reused  # stored afresh


def test_interrupted_write_leaves_no_entry(cache: StageCache, monkeypatch) -> None:
    """A crash between the data and the metadata: the next run recomputes."""
    import roadtrack.harness.detection.cache as module

    real = module._write_atomic

    def crash_on_metadata(path, data):
        if path.suffix == ".json":
            raise KeyboardInterrupt
        real(path, data)

    monkeypatch.setattr(module, "_write_atomic", crash_on_metadata)
    with pytest.raises(KeyboardInterrupt):
        detect(FakeSeq(), CountingSource(), cache)
    monkeypatch.setattr(module, "_write_atomic", real)
    assert cache.entries() == []
    assert not detect(FakeSeq(), CountingSource(), cache).reused
    assert CountingSource.calls == 2


def test_list_and_clear_by_age(cache: StageCache) -> None:
    detect(FakeSeq("a"), CountingSource(), cache)
    detect(FakeSeq("b"), CountingSource(), cache)
    (meta,) = [m for m in (cache.root / "detections").glob("*.json")
               if json.loads(m.read_text())["key"]["input"] == "a"]
    record = json.loads(meta.read_text())
    record["created"] = time.time() - 3 * 86400
    meta.write_text(json.dumps(record))
    assert {e.key["input"] for e in cache.entries()} == {"a", "b"}
    assert cache.clear(older_than_s=parse_age("2d")) == 1
    assert [e.key["input"] for e in cache.entries()] == ["b"]
    assert cache.clear() == 1 and cache.entries() == []
    with pytest.raises(ValueError, match="cannot read age"):
        parse_age("soon")
