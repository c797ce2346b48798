# The embedded default (`make demo`, `harness demo`): the four motion models on the same
# detections of a dense synthetic scene, generated here (datasets/synth), so a fresh clone runs
# without any download. Schema: docs/experiments.md.
experiments:
  demo:
    dataset: synth
    label: synthetic dense traffic
    sequences: [dense-100]
    detections: gt-noise:maskrcnn-like
    motion: [constvel, socialforce, rvo, simcai]
