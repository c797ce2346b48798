# harness tune fragment: rvo on synth, objective prediction:10 (lower is better)
# command: harness tune --motion rvo --dataset synth --train-sequences dense-100-seed1 --test-sequences dense-100 --objective prediction:10 --trials 40 --seed 0 --out results/tune13/rvo-dense-prediction.yaml
# date: 2026-12-25T07:56:42
# split: train (tuned on) dense-100-seed1; test (held out) dense-100
# best of 40 trials: trial 21, prediction:10 0.0113397
# scores (tuned / defaults / constvel):
#   train (tuned on) error k=10: 0.0113 / 0.0122 / 0.0113
#   train (tuned on) ratio to constvel: 1.000 / 1.073 / 1.000
#   test (held out) error k=10: 0.0115 / 0.0133 / 0.0115
#   test (held out) ratio to constvel: 1.000 / 1.158 / 1.000
# use: harness run --config configs/paper.yaml --config THIS_FILE (later files win key by key)
motion:
  rvo:
    radius_factor: 0.054106721162637414
    neighbor_dist: 3.974172892236998
    time_horizon: 28.18885742064616
    max_speed_factor: 1.383305105139188
    max_speed_floor: 0.04465618807267538
    vertical_scale: 1.0731312102941863
tuned:
  motion: rvo
  dataset: synth
  split: train
  objective: prediction:10
  train_sequences:
  - dense-100-seed1
  test_sequences:
  - dense-100
  trials: 40
  seed: 0
  value: 0.011339720750861235
  command: harness tune --motion rvo --dataset synth --train-sequences dense-100-seed1
    --test-sequences dense-100 --objective prediction:10 --trials 40 --seed 0 --out
    results/tune13/rvo-dense-prediction.yaml
  date: '2026-12-25T07:56:42'
