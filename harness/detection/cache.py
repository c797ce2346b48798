"""Content-addressed cache of the detection and embedding stages.

An entry is addressed by the hash of its key: dataset, sequence, a fingerprint of the input
(the det file's or the frames' bytes), the source's name, its weights file hash and every
parameter. Same key: the stored result is read; any change: a new key, so a recomputation.

Each entry is two files under `<root>/<kind>/`: `<hash>.npz` (the arrays) and `<hash>.json`
(the key, the creation time and the sha256 of the npz). Both are written to a temporary name
and renamed, data first and metadata last, so an interrupted run leaves no entry that looks
complete; an entry whose data does not match its checksum is reported, deleted and recomputed.
Detections and features are separate kinds: changing the embedder never re-runs detection.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from roadtrack.datasets.atomic import write_bytes_atomic

KINDS = ("detections", "features")
CACHE_ENV = "ROADTRACK_CACHE"
DEFAULT_CACHE = Path("results") / "cache"


class CorruptEntryWarning(UserWarning):
    """A cache entry failed its checksum; it is recomputed."""


def resolve_cache_dir(cli_value: str | Path | None = None,
                      config_value: str | Path | None = None) -> Path:
    """--cache-dir, else $ROADTRACK_CACHE, else the config's cache_dir, else results/cache."""
    return Path(cli_value or os.environ.get(CACHE_ENV) or config_value or DEFAULT_CACHE)


def key_hash(key: dict[str, Any]) -> str:
    text = json.dumps(key, sort_keys=True, default=str, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def _write_atomic(path: Path, data: bytes) -> None:
    write_bytes_atomic(path, data)


@dataclass(frozen=True)
class Entry:
    kind: str
    hash: str
    key: dict[str, Any]
    created: float
    bytes: int


class StageCache:
    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)

    def _paths(self, kind: str, digest: str) -> tuple[Path, Path]:
        if kind not in KINDS:
            raise ValueError(f"unknown cache kind {kind!r}; known: {', '.join(KINDS)}")
        folder = self.root / kind
        return folder / f"{digest}.npz", folder / f"{digest}.json"

    def load(self, kind: str, key: dict[str, Any]) -> dict[str, np.ndarray] | None:
        """The stored arrays, or None (absent, incomplete, or corrupt: then also removed)."""
        data_path, meta_path = self._paths(kind, key_hash(key))
        if not meta_path.is_file() or not data_path.is_file():
            return None
        try:
            meta = json.loads(meta_path.read_text())
            blob = data_path.read_bytes()
            if hashlib.sha256(blob).hexdigest() != meta["sha256"]:
                raise ValueError("checksum mismatch")
            with np.load(io.BytesIO(blob), allow_pickle=False) as npz:
                return {name: npz[name] for name in npz.files}
        except (ValueError, KeyError, OSError, json.JSONDecodeError) as exc:
            warnings.warn(CorruptEntryWarning(
                f"cache entry {data_path} is corrupt ({exc}); recomputing"), stacklevel=2)
            data_path.unlink(missing_ok=True)
            meta_path.unlink(missing_ok=True)
            return None

    def store(self, kind: str, key: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
        digest = key_hash(key)
        data_path, meta_path = self._paths(kind, digest)
        data_path.parent.mkdir(parents=True, exist_ok=True)
        buffer = io.BytesIO()
        np.savez(buffer, **arrays)
        blob = buffer.getvalue()
        _write_atomic(data_path, blob)
        meta = {"key": key, "created": time.time(), "sha256": hashlib.sha256(blob).hexdigest(),
                "bytes": len(blob)}
        _write_atomic(meta_path, (json.dumps(meta, indent=1, default=str) + "\n").encode())

    def get_or_compute(self, kind: str, key: dict[str, Any],
                       compute: Callable[[], dict[str, np.ndarray]]
                       ) -> tuple[dict[str, np.ndarray], bool]:
        """(arrays, reused): the stored result for `key`, else computed now and stored."""
        found = self.load(kind, key)
        if found is not None:
            return found, True
        arrays = compute()
        self.store(kind, key, arrays)
        return arrays, False

    def entries(self) -> list[Entry]:
        out = []
        for kind in KINDS:
            for meta_path in sorted((self.root / kind).glob("*.json")):
                try:
                    meta = json.loads(meta_path.read_text())
                except (OSError, json.JSONDecodeError):
                    continue
                out.append(Entry(kind, meta_path.stem, meta.get("key", {}),
                                 float(meta.get("created", 0)), int(meta.get("bytes", 0))))
        return out

    def clear(self, older_than_s: float | None = None) -> int:
        """Delete entries (all, or those created more than `older_than_s` ago); returns count."""
        now, removed = time.time(), 0
        for entry in self.entries():
            if older_than_s is not None and now - entry.created <= older_than_s:
                continue
            data_path, meta_path = self._paths(entry.kind, entry.hash)
            meta_path.unlink(missing_ok=True)  # metadata first: never a half-deleted "entry"
            data_path.unlink(missing_ok=True)
            removed += 1
        for kind in KINDS:  # leftovers of interrupted writes
            for tmp in (self.root / kind).glob(".*.tmp"):
                tmp.unlink(missing_ok=True)
        return removed


def parse_age(text: str) -> float:
    """'90s', '30m', '12h', '7d' -> seconds."""
    units = {"s": 1, "m": 60, "h": 3600, "d": 86400}
    text = text.strip().lower()
    try:
        return float(text[:-1]) * units[text[-1]] if text[-1] in units else float(text)
    except (ValueError, IndexError):
        raise ValueError(f"cannot read age {text!r}: use e.g. 90s, 30m, 12h, 7d") from None
