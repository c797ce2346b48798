"""RoadTrack tracker core and motion models.

Arrays in, arrays out: this package never imports `datasets` or `harness`.
"""
