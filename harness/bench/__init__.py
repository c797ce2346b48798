"""Benchmarks: the scorer against TrackEval, tracker cost against density, the detection stage."""
