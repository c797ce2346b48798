# harness tune fragment: socialforce on synth, objective prediction:10 (lower is better)
# command: harness tune --motion socialforce --dataset synth --train-sequences crowd-300-seed1 --test-sequences crowd-300 --objective prediction:10 --trials 40 --seed 0 --out results/tune13/socialforce-crowd-prediction.yaml
# date: 2026-12-25T08:10:13
# split: train (tuned on) crowd-300-seed1; test (held out) crowd-300
# best of 40 trials: trial 38, prediction:10 0.0312143
# scores (tuned / defaults / constvel):
#   train (tuned on) error k=10: 0.0312 / 0.0316 / 0.0313
#   train (tuned on) ratio to constvel: 0.996 / 1.008 / 1.000
#   test (held out) error k=10: 0.0323 / 0.0327 / 0.0324
#   test (held out) ratio to constvel: 0.997 / 1.008 / 1.000
# use: harness run --config configs/paper.yaml --config THIS_FILE (later files win key by key)
motion:
  socialforce:
    v0: 0.0070892170148993666
    sigma: 0.18326954172156712
    step_time: 8.661602783713736
    fov_half_angle_deg: 83.58301419242471
    fov_weight: 0.5290778216552527
    neighbor_dist: 5.343921527126057
    max_speed_factor: 1.129054025833389
    vertical_scale: 1.333083580268678
tuned:
  motion: socialforce
  dataset: synth
  split: train
  objective: prediction:10
  train_sequences:
  - crowd-300-seed1
  test_sequences:
  - crowd-300
  trials: 40
  seed: 0
  value: 0.03121430999091734
  command: harness tune --motion socialforce --dataset synth --train-sequences crowd-300-seed1
    --test-sequences crowd-300 --objective prediction:10 --trials 40 --seed 0 --out
    results/tune13/socialforce-crowd-prediction.yaml
  date: '2026-12-25T08:10:13'
