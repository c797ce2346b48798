"""Finding a model's weights file, offline: nothing here (or in the models) ever downloads.

Order: an explicit path (`--weights PATH`, which must exist), else the torchvision cache
(`torch.hub.get_dir()/checkpoints/<file name>`, where torchvision itself would have saved it;
`$TORCH_HOME` moves it), else an error that says where to put the file. Models are built with
`weights=None, weights_backbone=None` and load the state dict from the resolved file themselves.
`file_sha256` hashes the file for the cache key (memoised per path, size and mtime).

The fallback is safe only because these files are read as tensors: `load_state_dict` uses
`torch.load(weights_only=True)`, which refuses pickled code and TorchScript archives. A
TorchScript model (`torch.jit.load`, which executes the model's code and which `weights_only`
does not cover) never comes through `resolve_weights`: it has no fallback and is loaded only
from an explicit path (`torchscript.py`).
"""

from __future__ import annotations

import hashlib
import os
from functools import lru_cache
from pathlib import Path
from urllib.parse import urlparse


def torchvision_file_name(url_or_name: str) -> str:
    """The file name torchvision caches a weights URL under (its basename)."""
    return Path(urlparse(url_or_name).path).name or url_or_name


def hub_checkpoints_dir() -> Path:
    import torch

    return Path(torch.hub.get_dir()) / "checkpoints"


def resolve_weights(kind: str, path: str | os.PathLike | None, torchvision_name: str) -> Path:
    """The weights file of model `kind`: `path` if given, else torchvision's cached copy.

    `torchvision_name` is the cached file's name (or the torchvision weights URL, whose basename
    it is). Never returns None: a missing file raises ValueError saying both ways to supply it.
    """
    if path is not None:
        explicit = Path(path).expanduser()
        if not explicit.is_file():
            raise ValueError(f"{kind}: weights file {str(path)!r} does not exist "
                             "(or is not a file)")
        return explicit
    name = torchvision_file_name(torchvision_name)
    cached = hub_checkpoints_dir() / name
    if cached.is_file():
        return cached
    url = torchvision_name if "://" in torchvision_name else None
    where = f" (download it from {url} on a machine with internet access)" if url else ""
    raise ValueError(
        f"{kind}: no weights file. Either pass --weights PATH, or put {name}{where} into the "
        f"torchvision cache as {cached} (torch.hub.get_dir()/checkpoints; $TORCH_HOME moves "
        "it). Nothing is downloaded inside a run."
    )


def file_sha256(path: str | os.PathLike, chunk_size: int = 1 << 20) -> str:
    """Hex sha256 of a file, read in chunks (memoised while its size and mtime stay the same)."""
    resolved = Path(path).resolve()
    stat = resolved.stat()
    return _sha256(str(resolved), stat.st_size, stat.st_mtime_ns, chunk_size)


@lru_cache(maxsize=64)
def _sha256(path: str, size: int, mtime_ns: int, chunk_size: int) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        while chunk := f.read(chunk_size):
            digest.update(chunk)
    return digest.hexdigest()


def load_state_dict(kind: str, path: Path) -> dict:
    """A state dict from a `.pth` file (tensors only: `weights_only=True`), on the CPU."""
    import torch

    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # any unreadable file: one clear message
        raise ValueError(f"{kind}: cannot read weights file {path}: {exc}") from exc
    if isinstance(state, dict) and "state_dict" in state and isinstance(state["state_dict"], dict):
        state = state["state_dict"]
    if not isinstance(state, dict):
        raise ValueError(f"{kind}: {path} holds no state dict")
    return state


def load_into(kind: str, module, path: Path) -> None:
    """Load a weights file into `module` strictly; a mismatch names the file and the keys."""
    try:
        module.load_state_dict(load_state_dict(kind, path), strict=True)
    except RuntimeError as exc:
        first = str(exc).splitlines()[0:3]
        raise ValueError(f"{kind}: {path} does not fit the model: {' '.join(first)}") from exc
