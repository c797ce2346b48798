"""What counts as a stage-cache entry on disk, checked before anything is read or deleted.

Why a module of its own: the cache folder is an ordinary, user-writable folder. A damaged file
(a meta that is `[]`, a data file replaced by a folder, a truncated npz) must read as a corrupt
entry, to recompute or clear, never as a crash; and `clear` deletes, so it must delete only
what this cache could have written and nothing a symbolic link points at.

The rules:
- A file belongs to the cache only if it sits directly in `<root>/<kind>/`, that folder is a
  real folder (not a symbolic link; the root itself may be one), and its name is
  `<24 hex>.json` (meta), `<24 hex>.npz` (data) or `.<24 hex>.<json|npz>.<pid>.tmp` (a write in
  progress). Any other name is never read, listed or deleted.
- Cache files are regular files. A symbolic link, folder or other special file under an entry
  name makes that entry corrupt; removing it unlinks the link (never its target) and removes
  a folder only if it is empty.
- A meta is valid when it is a JSON object with `key` (an object), `created` (a finite
  number), `sha256` (64 hex digits) and `bytes` (an integer >= 0, the data file's size); the
  data file must be a readable npz whose sha256 is the meta's. Anything else: corrupt.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import os
import re
import stat
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

DIGEST = re.compile(r"[0-9a-f]{24}")
SHA256 = re.compile(r"[0-9a-f]{64}")
SUFFIXES = (".json", ".npz")
TEMPORARY = re.compile(r"\.[0-9a-f]{24}\.(?:json|npz)\.\d+\.tmp")


class CorruptEntry(ValueError):
    """Why an entry cannot be used (the message goes into the warning)."""


def entry_name(name: str) -> tuple[str, str] | None:
    """(digest, suffix) for an entry file's name, else None (not the cache's)."""
    stem, suffix = os.path.splitext(name)
    return (stem, suffix) if suffix in SUFFIXES and DIGEST.fullmatch(stem) else None


def is_temporary(name: str) -> bool:
    return TEMPORARY.fullmatch(name) is not None


def lstat(path: Path) -> os.stat_result | None:
    """The path's own status (links not followed), None when nothing is there."""
    try:
        return path.lstat()
    except FileNotFoundError:
        return None


def kind_of_file(status: os.stat_result | None) -> str:
    """'absent', 'file' (regular), or what else is there, for messages."""
    if status is None:
        return "absent"
    if stat.S_ISREG(status.st_mode):
        return "file"
    if stat.S_ISLNK(status.st_mode):
        return "a symbolic link"
    return "a folder" if stat.S_ISDIR(status.st_mode) else "not a regular file"


def folder_problem(folder: Path) -> str | None:
    """Why the cache must not use `<root>/<kind>` (None: usable, or absent and creatable)."""
    what = kind_of_file(lstat(folder))
    if what in ("absent", "a folder"):
        return None
    return f"{folder} is {'a regular file' if what == 'file' else what}, not a folder"


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def check_meta(text: str) -> dict[str, Any]:
    """The meta as a dict, or CorruptEntry saying which field is wrong."""
    try:
        meta = json.loads(text)
    except ValueError as exc:
        raise CorruptEntry(f"metadata is not JSON: {exc}") from None
    if not isinstance(meta, dict):
        raise CorruptEntry(f"metadata is a JSON {type(meta).__name__}, not an object")
    if not isinstance(meta.get("key"), dict):
        raise CorruptEntry("metadata has no 'key' object")
    created = meta.get("created")
    if not (_is_int(created) or isinstance(created, float)) or not math.isfinite(created):
        raise CorruptEntry("metadata has no finite 'created' time")
    if not isinstance(meta.get("sha256"), str) or not SHA256.fullmatch(meta["sha256"]):
        raise CorruptEntry("metadata has no 'sha256' of 64 hex digits")
    if not _is_int(meta.get("bytes")) or meta["bytes"] < 0:
        raise CorruptEntry("metadata has no 'bytes' count")
    return meta


def _regular(path: Path, what: str) -> os.stat_result:
    """The status of a regular file; a link, folder or absent file is CorruptEntry."""
    status = lstat(path)
    found = kind_of_file(status)
    if found != "file":
        raise CorruptEntry(f"{what} {path.name} is {'missing' if found == 'absent' else found}")
    return status


def read_regular(path: Path, what: str) -> bytes:
    """A regular file's bytes (checked first: a link is never followed)."""
    _regular(path, what)
    try:
        return path.read_bytes()
    except OSError as exc:
        raise CorruptEntry(f"{what} {path.name} cannot be read: {exc}") from None


def read_meta(meta_path: Path) -> dict[str, Any]:
    try:
        text = read_regular(meta_path, "metadata").decode("utf-8")
    except UnicodeDecodeError as exc:
        raise CorruptEntry(f"metadata is not UTF-8: {exc}") from None
    return check_meta(text)


def check_data(meta: dict[str, Any], data_path: Path, verify: bool) -> bytes | None:
    """The data file is regular and of the meta's size; with `verify`, its bytes, checksummed
    (listing and clearing skip that read; loading never does)."""
    if not verify:
        size = _regular(data_path, "data file").st_size
        if size != meta["bytes"]:
            raise CorruptEntry(f"data file has {size} bytes, metadata says {meta['bytes']}")
        return None
    blob = read_regular(data_path, "data file")
    if len(blob) != meta["bytes"] or hashlib.sha256(blob).hexdigest() != meta["sha256"]:
        raise CorruptEntry("checksum mismatch")
    return blob


def read_arrays(blob: bytes) -> dict[str, np.ndarray]:
    """The npz's arrays (no pickles); an unreadable archive is CorruptEntry."""
    try:
        with np.load(io.BytesIO(blob), allow_pickle=False) as npz:
            return {name: npz[name] for name in npz.files}
    except (ValueError, OSError, EOFError, KeyError, zipfile.BadZipFile) as exc:
        raise CorruptEntry(f"data file is not a readable npz: {exc}") from None


def remove(path: Path) -> bool:
    """Remove a cache file without following links: unlink a file or link, rmdir an empty
    folder. False when something stays (a folder with contents: not ours to empty)."""
    status = lstat(path)
    if status is None:
        return True
    try:
        if stat.S_ISDIR(status.st_mode):
            path.rmdir()
        else:
            path.unlink()
    except FileNotFoundError:
        return True
    except OSError:
        return False
    return True
