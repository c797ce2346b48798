"""The harness, in the order data flows: detection -> runs (track) -> scoring -> report; the CLI
and the benchmarks drive them."""
