"""Detection and appearance stage: detector and embedder registries, content-addressed cache."""

from . import embedders, maskrcnn  # noqa: F401 (registers)
