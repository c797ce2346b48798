"""Training the `learned` motion model (trackers/motion/learned.py): samples from gt
(`data`), the torch twin of its numpy forward (`network`), the seeded training loop and the
`harness train-motion` run (`train`). docs/learned.md.

Torch is imported by `network` and `train` only; tracking with a trained model needs none.
"""

from __future__ import annotations

from roadtrack.harness.learn.data import Samples, concat, samples

__all__ = ["Samples", "concat", "samples"]
