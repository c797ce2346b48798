# harness tune fragment: rvo on traf, objective IDF1 (higher is better)
# command: harness tune --motion rvo --dataset traf --train-sequences TRAF29,TRAF53_1,TRAF53_2 --test-sequences TRAF53_5,TRAF53_6,TRAF53_7 --objective IDF1 --trials 40 --seed 0 --data-root /work/shared/data --detections gt-noise:paper-traf --seeds 2 --fps 30.0 --out results/tune13/rvo-traf-idf1.yaml
# date: 2026-12-25T08:08:15
# split: train (tuned on) TRAF29, TRAF53_1, TRAF53_2; test (held out) TRAF53_5, TRAF53_6, TRAF53_7
# best of 40 trials: trial 33, IDF1 61.7042
# scores (tuned / defaults / constvel):
#   train (tuned on) MOTA: 63.38 / 64.04 / 64.00
#   train (tuned on) IDF1: 61.70 / 58.59 / 61.28
#   train (tuned on) HOTA: 37.57 / 36.90 / 37.96
#   test (held out) MOTA: 77.50 / 78.55 / 78.49
#   test (held out) IDF1: 78.41 / 77.14 / 79.16
#   test (held out) HOTA: 47.43 / 47.83 / 48.63
# use: harness run --config configs/paper.yaml --config THIS_FILE (later files win key by key)
motion:
  rvo:
    radius_factor: 0.89369656908493
    neighbor_dist: 4.252741928877713
    time_horizon: 24.73583269382696
    max_speed_factor: 0.9804489239808367
    max_speed_floor: 0.01712189159527563
    vertical_scale: 2.838747181032972
tracker:
  n_init: 4
  max_age: 147
  gate: 5.8501356303021455
  max_cost: 0.8139089421469812
  low_max_cost: 0.640815529383136
  iou_buffer: 0.042583472595563325
  motion_max_misses: 50
tuned:
  motion: rvo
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
  value: 61.704158239535076
  command: harness tune --motion rvo --dataset traf --train-sequences TRAF29,TRAF53_1,TRAF53_2
    --test-sequences TRAF53_5,TRAF53_6,TRAF53_7 --objective IDF1 --trials 40 --seed
    0 --data-root /work/shared/data --detections gt-noise:paper-traf --seeds 2 --fps
    30.0 --out results/tune13/rvo-traf-idf1.yaml
  date: '2026-12-25T08:08:15'
