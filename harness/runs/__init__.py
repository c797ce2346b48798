"""From a config to a run folder: schema, experiments and variants, units, executors, tracking."""
