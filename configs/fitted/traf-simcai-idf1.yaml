# harness tune fragment: simcai on traf, objective IDF1 (higher is better)
# command: harness tune --motion simcai --dataset traf --train-sequences TRAF29,TRAF53_1,TRAF53_2 --test-sequences TRAF53_5,TRAF53_6,TRAF53_7 --objective IDF1 --trials 40 --seed 0 --data-root /work/shared/data --detections gt-noise:paper-traf --seeds 2 --fps 30.0 --out results/tune13/simcai-traf-idf1.yaml
# date: 2026-12-25T08:03:11
# split: train (tuned on) TRAF29, TRAF53_1, TRAF53_2; test (held out) TRAF53_5, TRAF53_6, TRAF53_7
# best of 40 trials: trial 23, IDF1 63.4435
# scores (tuned / defaults / constvel):
#   train (tuned on) MOTA: 64.04 / 63.89 / 64.00
#   train (tuned on) IDF1: 63.44 / 56.11 / 61.28
#   train (tuned on) HOTA: 38.70 / 35.79 / 37.96
#   test (held out) MOTA: 78.56 / 78.31 / 78.49
#   test (held out) IDF1: 80.06 / 72.10 / 79.16
#   test (held out) HOTA: 48.88 / 45.83 / 48.63
# use: harness run --config configs/paper.yaml --config THIS_FILE (later files win key by key)
motion:
  simcai:
    d_pub: 4.068447522057574
    d_soc: 1.1111484358686359
    tau: 39.71901495023546
    phi: 1.4226087269425847
    rho: 0.3983927099301154
    radius_factor: 0.17562682930308626
    max_speed_factor: 1.2838206544441666
    max_speed_floor: 0.03837538892138817
    neighbor_dist: 4.834473807616799
    time_horizon: 13.008744078607416
    eps: 0.44635700282132834
    steer: 0.6960485488719073
    vertical_scale: 2.4406063739549344
tracker:
  n_init: 1
  max_age: 176
  gate: 2.500664500047536
  max_cost: 0.5955826635627846
  low_max_cost: 0.35619768154404735
  iou_buffer: 0.42964508468187684
  motion_max_misses: 10
tuned:
  motion: simcai
  dataset: traf
  split: train
  objective: IDF1
  train_sequences:
  - TRAF29
  - TRAF53_1
  - TRAF53_2
  test_sequences:
  - TRAF53_5
  - TRAF53_6
  - TRAF53_7
  trials: 40
  seed: 0
  value: 63.44351981786568
  command: harness tune --motion simcai --dataset traf --train-sequences TRAF29,TRAF53_1,TRAF53_2
    --test-sequences TRAF53_5,TRAF53_6,TRAF53_7 --objective IDF1 --trials 40 --seed
    0 --data-root /work/shared/data --detections gt-noise:paper-traf --seeds 2 --fps
    30.0 --out results/tune13/simcai-traf-idf1.yaml
  date: '2026-12-25T08:03:11'
