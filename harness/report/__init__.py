"""What a run shows: the paper's tables beside its values, plots, rendered frames, regression."""
