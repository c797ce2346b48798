"""The harness: CLI, scoring, runs, tables and benchmarks."""
