"""Detection and appearance stage: detector and embedder registries, content-addressed cache."""
