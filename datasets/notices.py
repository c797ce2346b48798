"""Warnings for data that was readable but needed a guess or a repair: loud, never silent.

Every adapter warns at most once per sequence and per kind, so that `verify` can collect the
messages as that sequence's problems and a batch run can turn them into errors
(`warnings.simplefilter("error", DataWarning)`).
"""

from __future__ import annotations

import numpy as np


class DataWarning(UserWarning):
    """Base of every data warning this package emits."""


class InferredInfoWarning(DataWarning):
    """Sequence meta data (length, size, frame rate) was inferred, not read from seqinfo.ini."""


class DuplicateIdWarning(DataWarning):
    """Ground truth repeated a (frame, id) pair; the repair applied is in the message."""


class MissingFramesWarning(DataWarning):
    """A one-line-a-frame file has no line for some frames (treated as frames without gt)."""


class MissingImagesWarning(DataWarning):
    """A sequence has images for only some frames: detectors and embedders saw only those."""


def frame_ranges(frames: np.ndarray | list[int], limit: int = 6) -> str:
    """'32-290, 301, 305-307' for a set of frames; long lists are cut, with a count."""
    frames = np.unique(np.asarray(frames, dtype=np.int64))
    if len(frames) == 0:
        return "none"
    breaks = np.flatnonzero(np.diff(frames) != 1)
    starts = np.r_[frames[0], frames[breaks + 1]]
    ends = np.r_[frames[breaks], frames[-1]]
    pairs = zip(starts[:limit], ends[:limit], strict=True)
    text = [f"{a}-{b}" if a != b else f"{a}" for a, b in pairs]
    if len(starts) > limit:
        text.append(f"... ({len(starts) - limit} more runs)")
    return ", ".join(text)
