"""One module per metric family (TrackEval style), each behind the small Metric base class."""
