# harness tune fragment: rvo on synth, objective prediction:10 (lower is better)
# command: harness tune --motion rvo --dataset synth --train-sequences crowd-300-seed1 --test-sequences crowd-300 --objective prediction:10 --trials 40 --seed 0 --out results/tune13/rvo-crowd-prediction.yaml
# date: 2026-12-25T07:57:23
# split: train (tuned on) crowd-300-seed1; test (held out) crowd-300
# best of 40 trials: trial 35, prediction:10 0.0311579
# scores (tuned / defaults / constvel):
#   train (tuned on) error k=10: 0.0312 / 0.0429 / 0.0313
#   train (tuned on) ratio to constvel: 0.994 / 1.369 / 1.000
#   test (held out) error k=10: 0.0327 / 0.0387 / 0.0324
#   test (held out) ratio to constvel: 1.009 / 1.195 / 1.000
# use: harness run --config configs/paper.yaml --config THIS_FILE (later files win key by key)
motion:
  rvo:
    radius_factor: 0.7306040597864044
    neighbor_dist: 1.3665786570717091
    time_horizon: 4.485066129551398
    max_speed_factor: 1.2860039535352377
    max_speed_floor: 0.028360993439913492
    vertical_scale: 2.8061578219028664
tuned:
  motion: rvo
  dataset: synth
  split: train
  objective: prediction:10
  train_sequences:
  - crowd-300-seed1
  test_sequences:
  - crowd-300
  trials: 40
  seed: 0
  value: 0.031157873793628253
  command: harness tune --motion rvo --dataset synth --train-sequences crowd-300-seed1
    --test-sequences crowd-300 --objective prediction:10 --trials 40 --seed 0 --out
    results/tune13/rvo-crowd-prediction.yaml
  date: '2026-12-25T07:57:23'
