"""RoadTrack tracker core and motion models (arrays in, arrays out; never imports datasets or harness)."""
