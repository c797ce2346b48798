"""Content-addressed cache of the detection and embedding stages.

An entry is addressed by the hash of its key: dataset, sequence, a fingerprint of the input
(the det file's or the frames' bytes), the source's name, its weights file hash and every
parameter. Same key: the stored result is read; any change: a new key, so a recomputation.

Each entry is two files under `<root>/<kind>/`: `<hash>.npz` (the arrays) and `<hash>.json`
(the key, the creation time and the sha256 of the npz). Both are written to a temporary name
and renamed, data first and metadata last, so an interrupted run leaves no entry that looks
complete. Detections and features are separate kinds: changing the embedder never re-runs
detection.

The folder is the user's, so nothing in it is trusted (rules in `cache_entries`): a malformed
entry (meta not a JSON object, a field missing or ill-typed, the npz unreadable or not a
regular file, a checksum mismatch) is corrupt: `get_or_compute` warns (CorruptEntryWarning),
removes it and recomputes, `entries()` lists it with the reason, `clear()` removes it. `clear`
deletes only files named and placed as entries, never through a symbolic link; a kind folder
that is a link is not used at all (CacheLayoutWarning). `clear(older_than_s)` ages a good entry
by its `created`, a corrupt one (whose `created` cannot be trusted, or is missing) by its meta
file's modification time, and leftovers of interrupted writes by theirs.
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
from roadtrack.harness.detection.cache_entries import (
    CorruptEntry,
    check_data,
    entry_name,
    folder_problem,
    is_temporary,
    kind_of_file,
    lstat,
    read_arrays,
    read_meta,
    remove,
)

KINDS = ("detections", "features")
CACHE_ENV = "ROADTRACK_CACHE"
DEFAULT_CACHE = Path("results") / "cache"


class CorruptEntryWarning(UserWarning):
    """A cache entry is malformed (checksum, fields, files); it is recomputed or cleared."""


class CacheLayoutWarning(UserWarning):
    """A kind folder is a symbolic link (or a file): the cache does not use it."""


def resolve_cache_dir(cli_value: str | Path | None = None,
                      config_value: str | Path | None = None) -> Path:
    """--cache-dir, else $ROADTRACK_CACHE, else the config's cache_dir, else results/cache."""
    return Path(cli_value or os.environ.get(CACHE_ENV) or config_value or DEFAULT_CACHE)


def key_hash(key: dict[str, Any]) -> str:
    text = json.dumps(key, sort_keys=True, default=str, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def _write_atomic(path: Path, data: bytes) -> None:
    write_bytes_atomic(path, data)


def _mtime(path: Path) -> float:
    """A file's modification time; now when it has gone (so never "old")."""
    status = lstat(path)
    return time.time() if status is None else status.st_mtime


@dataclass(frozen=True)
class Entry:
    kind: str
    hash: str
    key: dict[str, Any]
    created: float  # a corrupt entry: its meta file's modification time
    bytes: int
    corrupt: str | None = None  # why the entry cannot be used; None for a good one


class StageCache:
    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)

    def _paths(self, kind: str, digest: str) -> tuple[Path, Path]:
        if kind not in KINDS:
            raise ValueError(f"unknown cache kind {kind!r}; known: {', '.join(KINDS)}")
        folder = self.root / kind
        return folder / f"{digest}.npz", folder / f"{digest}.json"

    def _layout_problem(self, kind: str) -> str | None:
        problem = folder_problem(self.root / kind)
        if problem is None:
            return None
        return f"{problem}: the cache neither reads, writes nor deletes through it"

    def _discard(self, data_path: Path, meta_path: Path) -> bool:
        """Remove an entry's files, metadata first: never a half-deleted entry that looks whole."""
        gone = remove(meta_path)
        gone = remove(data_path) and gone
        if not gone:
            warnings.warn(CorruptEntryWarning(
                f"cache entry {meta_path.with_suffix('')} holds a folder with contents; "
                "left in place"), stacklevel=3)
        return gone

    def load(self, kind: str, key: dict[str, Any]) -> dict[str, np.ndarray] | None:
        """The stored arrays, or None (absent, incomplete, or corrupt: then also removed)."""
        data_path, meta_path = self._paths(kind, key_hash(key))
        if self._layout_problem(kind) is not None:
            return None
        if lstat(meta_path) is None and kind_of_file(lstat(data_path)) in ("absent", "file"):
            return None  # absent, or an interrupted write (data, no meta): store overwrites it
        try:
            return read_arrays(check_data(read_meta(meta_path), data_path, verify=True))
        except CorruptEntry as exc:
            warnings.warn(CorruptEntryWarning(
                f"cache entry {meta_path} is corrupt ({exc}); recomputing"), stacklevel=2)
            self._discard(data_path, meta_path)
            return None

    def store(self, kind: str, key: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
        digest = key_hash(key)
        data_path, meta_path = self._paths(kind, digest)
        problem = self._layout_problem(kind)
        if problem is not None:
            raise ValueError(problem)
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
        """(arrays, reused): the stored result for `key`, else computed now and stored.

        A corrupt entry warns and is recomputed; where its files cannot be replaced (a folder
        with contents under its name) or the kind folder is a link, the result is computed and
        returned uncached, with a warning, rather than the run failing.
        """
        problem = self._layout_problem(kind)
        if problem is not None:
            warnings.warn(CacheLayoutWarning(f"{problem}; computing uncached"), stacklevel=2)
            return compute(), False
        found = self.load(kind, key)
        if found is not None:
            return found, True
        arrays = compute()
        stuck = [p for p in self._paths(kind, key_hash(key))
                 if kind_of_file(lstat(p)) not in ("absent", "file", "a symbolic link")]
        if stuck:
            warnings.warn(CorruptEntryWarning(
                f"cannot replace cache file {stuck[0]} ({kind_of_file(lstat(stuck[0]))}); "
                "result not cached"), stacklevel=2)
        else:
            self.store(kind, key, arrays)
        return arrays, False

    def _entry(self, kind: str, digest: str, verify: bool) -> Entry:
        data_path, meta_path = self._paths(kind, digest)
        meta = None
        try:
            meta = read_meta(meta_path)
            blob = check_data(meta, data_path, verify)
            if blob is not None:
                read_arrays(blob)
        except CorruptEntry as exc:
            status = lstat(data_path)
            size = status.st_size if kind_of_file(status) == "file" else 0
            return Entry(kind, digest, meta["key"] if meta else {}, _mtime(meta_path), size,
                         str(exc))
        return Entry(kind, digest, meta["key"], float(meta["created"]), meta["bytes"])

    def _scan(self, verify: bool) -> tuple[list[Entry], list[Path]]:
        """(entries, leftovers): every meta-named file as an entry (good or corrupt), and data
        without meta or temporary files (interrupted writes). Only files that `cache_entries`
        says are the cache's; a kind folder that is a link is skipped with a warning."""
        entries: list[Entry] = []
        leftovers: list[Path] = []
        for kind in KINDS:
            folder = self.root / kind
            problem = self._layout_problem(kind)
            if problem is not None:
                warnings.warn(CacheLayoutWarning(f"{problem}; skipped"), stacklevel=3)
                continue
            if lstat(folder) is None:
                continue
            metas, datas = set(), set()
            for name in sorted(os.listdir(folder)):
                parsed = entry_name(name)
                if parsed is not None:
                    (metas if parsed[1] == ".json" else datas).add(parsed[0])
                elif is_temporary(name):
                    leftovers.append(folder / name)
            entries += [self._entry(kind, digest, verify) for digest in sorted(metas)]
            leftovers += [folder / f"{digest}.npz" for digest in sorted(datas - metas)]
        return entries, leftovers

    def entries(self, verify: bool = True) -> list[Entry]:
        """Every entry, corrupt ones included (`corrupt` says why, and each warns).

        `verify` also checksums and opens each data file, as a load would (False: sizes
        only)."""
        found, _ = self._scan(verify)
        for entry in found:
            if entry.corrupt is not None:
                warnings.warn(CorruptEntryWarning(
                    f"cache entry {self.root / entry.kind / entry.hash}.json is corrupt "
                    f"({entry.corrupt}); `harness cache clear` removes it"), stacklevel=2)
        return found

    def clear(self, older_than_s: float | None = None) -> int:
        """Delete entries (all, or those older than `older_than_s`: good ones by `created`,
        corrupt ones by their meta file's modification time); returns how many. Leftovers of
        interrupted writes go too (by their modification time, with `older_than_s`)."""
        now, removed = time.time(), 0
        found, leftovers = self._scan(verify=False)
        for entry in found:
            if older_than_s is not None and now - entry.created <= older_than_s:
                continue
            if self._discard(*self._paths(entry.kind, entry.hash)):
                removed += 1
        for path in leftovers:
            if (older_than_s is None or now - _mtime(path) > older_than_s) and not remove(path):
                warnings.warn(CorruptEntryWarning(f"{path} is a folder with contents; left in "
                                                  "place"), stacklevel=2)
        return removed


def parse_age(text: str) -> float:
    """'90s', '30m', '12h', '7d' -> seconds."""
    units = {"s": 1, "m": 60, "h": 3600, "d": 86400}
    text = text.strip().lower()
    try:
        return float(text[:-1]) * units[text[-1]] if text[-1] in units else float(text)
    except (ValueError, IndexError):
        raise ValueError(f"cannot read age {text!r}: use e.g. 90s, 30m, 12h, 7d") from None
