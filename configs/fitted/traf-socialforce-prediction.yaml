# harness tune fragment: socialforce on traf, objective prediction:10 (lower is better)
# command: harness tune --motion socialforce --dataset traf --train-sequences TRAF29,TRAF53_1,TRAF53_2 --test-sequences TRAF53_5,TRAF53_6,TRAF53_7 --objective prediction:10 --trials 40 --seed 0 --data-root /work/shared/data --fps 30.0 --out results/tune13/socialforce-traf-prediction.yaml
# date: 2026-12-25T08:09:39
# split: train (tuned on) TRAF29, TRAF53_1, TRAF53_2; test (held out) TRAF53_5, TRAF53_6, TRAF53_7
# best of 40 trials: trial 29, prediction:10 0.117734
# scores (tuned / defaults / constvel):
#   train (tuned on) error k=10: 0.1177 / 0.1343 / 0.1266
#   train (tuned on) ratio to constvel: 0.930 / 1.061 / 1.000
#   test (held out) error k=10: 0.1137 / 0.1121 / 0.1078
#   test (held out) ratio to constvel: 1.055 / 1.040 / 1.000
# use: harness run --config configs/paper.yaml --config THIS_FILE (later files win key by key)
motion:
  socialforce:
    v0: 1.558912420407169e-05
    sigma: 0.5033744022093121
    step_time: 35.88173376387287
    fov_half_angle_deg: 47.29945492289314
    fov_weight: 0.1662267599051711
    neighbor_dist: 5.152815420178386
    max_speed_factor: 0.8017913267276227
    vertical_scale: 2.02329915992327
tuned:
  motion: socialforce
  dataset: traf
  split: train
  objective: prediction:10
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
  value: 0.11773432719287807
  command: harness tune --motion socialforce --dataset traf --train-sequences TRAF29,TRAF53_1,TRAF53_2
    --test-sequences TRAF53_5,TRAF53_6,TRAF53_7 --objective prediction:10 --trials
    40 --seed 0 --data-root /work/shared/data --fps 30.0 --out results/tune13/socialforce-traf-prediction.yaml
  date: '2026-12-25T08:09:39'
