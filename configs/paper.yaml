# The paper's four tables (RoadTrack, Chandra et al. 2019): `make table1` ... `make table4`,
# or `harness run --config configs/paper.yaml` for all of them at once. Schema:
# docs/experiments.md. The data root: $ROADTRACK_DATA or --data-root win over this one.
data_root: ../data
cache_dir: ../results/cache
datasets:
  traf: {fps: 30}   # the TRAF files carry no frame rate; the paper's videos run at 30 fps
experiments:
  # Tables I and IV: TRAF has no detections of its own; the paper ran Mask R-CNN, the harness
  # simulates its errors from the gt with the paper-traf preset (the MOT17 FRCNN fit, set to
  # the paper's reported FN% and MOTP: docs/detections.md), the same for every model, five
  # seeds: tables print mean ± standard error. gt-noise:maskrcnn-like gives the old numbers.
  traf:
    dataset: traf
    label: TRAF gt
    detections: gt-noise:paper-traf
    seeds: 5
    motion: [constvel, socialforce, rvo, simcai]
  # Table IV also shows the models fitted by harness tune (configs/fitted/traf-*-idf1.yaml:
  # motion and tracker parameters, objective IDF1, on TRAF29, TRAF53_1, TRAF53_2 with these
  # detections and seeds 0-1) beside the defaults, so it runs on the other three sequences:
  # every row of it is held out for the fitted variants (docs/prediction.md).
  traf-heldout:
    dataset: traf
    label: TRAF gt, held out (TRAF53_5, TRAF53_6, TRAF53_7)
    sequences: [TRAF53_5, TRAF53_6, TRAF53_7]
    detections: gt-noise:paper-traf
    seeds: 5
    # constvel-fit: the fair baseline (least-squares velocity); learned: the shipped model
    # (trained on synth) by default, and as fitted, the one make train-traf trains on TRAF
    motion: [constvel, constvel-fit, socialforce, rvo, simcai, learned]
    fitted: [fitted/traf-constvel-idf1.yaml, fitted/traf-constvel-fit-prediction.yaml,
             fitted/traf-socialforce-idf1.yaml, fitted/traf-rvo-idf1.yaml,
             fitted/traf-simcai-idf1.yaml, fitted/traf-learned.yaml]
  # Table II: KITTI-16 is a MOT15 test sequence (no public gt): tracked and written as a
  # submission when it is under the data root; the train KITTI sequences are scored as a proxy.
  kitti:
    dataset: mot15
    label: KITTI (MOT15 train)
    sequences: [KITTI-13, KITTI-17]
    motion: [constvel, socialforce, rvo, simcai]
  kitti16:
    dataset: mot15
    label: KITTI-16 (MOT15 test)
    split: test
    sequences: [KITTI-16]
    missing: skip
    motion: simcai
  # Table III: the train sequences with public gt (the paper's numbers are the test sets').
  mot15:
    dataset: mot15
    label: 2D MOT15 (train)
    motion: [constvel, socialforce, rvo, simcai]
  mot16:
    dataset: mot17   # MOT16's videos with refined gt; use `dataset: mot16` if you have MOT16
    label: "MOT16 (proxy: MOT17 train, FRCNN dets)"
    motion: [constvel, socialforce, rvo, simcai]
  # ... and the test sets the paper's numbers come from: tracked and written as submissions for
  # the MOTChallenge server when they are under the data root.
  mot15-test:
    dataset: mot15
    split: test
    missing: skip
    motion: simcai
  mot16-test:
    dataset: mot16
    split: test
    missing: skip
    motion: simcai
tables:
  1: {experiments: [traf]}
  2: {experiments: [kitti, kitti16]}
  3: {experiments: [mot15, mot16, mot15-test, mot16-test]}
  4: {experiments: [traf-heldout]}
