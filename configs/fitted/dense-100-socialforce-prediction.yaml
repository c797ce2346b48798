# harness tune fragment: socialforce on synth, objective prediction:10 (lower is better)
# command: harness tune --motion socialforce --dataset synth --train-sequences dense-100-seed1 --test-sequences dense-100 --objective prediction:10 --trials 40 --seed 0 --out results/tune13/socialforce-dense-prediction.yaml
# date: 2026-12-25T08:09:56
# split: train (tuned on) dense-100-seed1; test (held out) dense-100
# best of 40 trials: trial 35, prediction:10 0.0113162
# scores (tuned / defaults / constvel):
#   train (tuned on) error k=10: 0.0113 / 0.0210 / 0.0113
#   train (tuned on) ratio to constvel: 0.998 / 1.851 / 1.000
#   test (held out) error k=10: 0.0115 / 0.0213 / 0.0115
#   test (held out) ratio to constvel: 0.998 / 1.853 / 1.000
# use: harness run --config configs/paper.yaml --config THIS_FILE (later files win key by key)
motion:
  socialforce:
    v0: 0.00031479624864757725
    sigma: 0.07080454200527794
    step_time: 8.958869191641543
    fov_half_angle_deg: 74.06939606457709
    fov_weight: 0.14229000028728894
    neighbor_dist: 3.7087627400243206
    max_speed_factor: 1.197771772397561
    vertical_scale: 1.27522387230804
tuned:
  motion: socialforce
  dataset: synth
  split: train
  objective: prediction:10
  train_sequences:
  - dense-100-seed1
  test_sequences:
  - dense-100
  trials: 40
  seed: 0
  value: 0.011316208309794592
  command: harness tune --motion socialforce --dataset synth --train-sequences dense-100-seed1
    --test-sequences dense-100 --objective prediction:10 --trials 40 --seed 0 --out
    results/tune13/socialforce-dense-prediction.yaml
  date: '2026-12-25T08:09:56'
