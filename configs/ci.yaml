# What CI regresses (`harness regress --baseline results/baselines/ci.json`): small, real data,
# every motion model, five timed passes a unit. The data root is CI's ../shared/data.
data_root: ../../shared/data
cache_dir: ../results/cache
datasets:
  traf: {fps: 30}
experiments:
  traf:
    dataset: traf
    label: TRAF gt
    sequences: [TRAF53_5, TRAF53_6]
    detections: gt-noise:maskrcnn-like
    motion: [constvel, socialforce, rvo, simcai]
    repeats: 5
  mot17:
    dataset: mot17
    label: MOT17 train
    sequences: [MOT17-09-FRCNN]
    motion: [constvel, simcai]
    repeats: 5
tables:
  4: {experiments: [traf]}
