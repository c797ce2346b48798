"""Loading a TorchScript re-ID model (`cnn` embedder, `model=PATH`): only a file the user named.

Why this is strict: `torch.jit.load` runs the archive's code. A TorchScript file holds a
program (its `forward` and whatever operators that calls), and `weights_only=True`, which makes
the state-dict files of `weights.py` safe to read (`torch.load` then refuses a TorchScript
archive outright), does not apply to it. Loading a TorchScript model is running a program, so
only load one you would run. Hence:

- no default model, no search path, no environment variable, no torch-hub folder: the only
  source is the path passed as `model=PATH`, used as given (no `~` or `$VAR` expansion);
- it must exist and be a regular file (a symbolic link the user names is followed to one);
- its bytes are read once, checked against the sha256 taken when the embedder was made (the
  one in the cache key), and loaded from memory, so the code that runs is the file that was
  fingerprinted, not one swapped in between.
"""

from __future__ import annotations

import hashlib
import io
import os
import stat
from pathlib import Path
from typing import Any


def torchscript_file(kind: str, path: str | os.PathLike | None) -> Path:
    """The TorchScript file the user named, checked; ValueError for anything else."""
    if path is None or not isinstance(path, (str, os.PathLike)) or not os.fspath(path):
        raise ValueError(f"{kind}: a TorchScript model is loaded only from a path given "
                         "explicitly (model=PATH): loading one runs its code, so there is no "
                         f"default and no search path (got {path!r})")
    explicit = Path(path)
    try:
        status = explicit.stat()
    except OSError:
        raise ValueError(f"{kind}: TorchScript model {str(path)!r} does not exist") from None
    if not stat.S_ISREG(status.st_mode):
        raise ValueError(f"{kind}: TorchScript model {str(path)!r} is not a regular file")
    return explicit


def load_torchscript(kind: str, path: str | os.PathLike, sha256: str, map_location: Any) -> Any:
    """The model in `path` (checked again), if its bytes still have `sha256`."""
    import torch

    blob = torchscript_file(kind, path).read_bytes()
    if hashlib.sha256(blob).hexdigest() != sha256:
        raise ValueError(f"{kind}: TorchScript model {path} changed since the embedder was made "
                         "(its sha256 is in the cache key); not loading it")
    try:
        return torch.jit.load(io.BytesIO(blob), map_location=map_location)
    except Exception as exc:  # any unreadable file: one clear message
        raise ValueError(f"{kind}: cannot load TorchScript model {path}: {exc}") from exc
