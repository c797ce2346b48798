# harness tune fragment: constvel-fit on synth, objective prediction:10 (lower is better)
# command: harness tune --motion constvel-fit --dataset synth --train-sequences dense-100-seed1 --test-sequences dense-100 --objective prediction:10 --trials 12 --seed 0 --out configs/fitted/dense-100-constvel-fit-prediction.yaml
# date: 2026-12-25T08:31:31
# split: train (tuned on) dense-100-seed1; test (held out) dense-100
# best of 12 trials: trial 10, prediction:10 0.0113403
# scores (tuned / defaults / constvel):
#   train (tuned on) error k=10: 0.0113 / 0.0143 / 0.0113
#   train (tuned on) ratio to constvel: 1.000 / 1.264 / 1.000
#   test (held out) error k=10: 0.0115 / 0.0146 / 0.0115
#   test (held out) ratio to constvel: 1.000 / 1.273 / 1.000
# use: harness run --config configs/paper.yaml --config THIS_FILE (later files win key by key)
motion:
  constvel-fit:
    window: 2
tuned:
  motion: constvel-fit
  dataset: synth
  split: train
  objective: prediction:10
  train_sequences:
  - dense-100-seed1
  test_sequences:
  - dense-100
  trials: 12
  seed: 0
  value: 0.01134026761242743
  command: harness tune --motion constvel-fit --dataset synth --train-sequences dense-100-seed1
    --test-sequences dense-100 --objective prediction:10 --trials 12 --seed 0 --out
    configs/fitted/dense-100-constvel-fit-prediction.yaml
  date: '2026-12-25T08:31:31'
