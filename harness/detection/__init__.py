"""Detection and appearance stage: detector and embedder registries, content-addressed cache."""

from roadtrack.harness.detection import embedders, gtnoise, hog, maskrcnn, public  # noqa: F401 (registers)
