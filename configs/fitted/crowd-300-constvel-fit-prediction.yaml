# harness tune fragment: constvel-fit on synth, objective prediction:10 (lower is better)
# command: harness tune --motion constvel-fit --dataset synth --train-sequences crowd-300-seed1 --test-sequences crowd-300 --objective prediction:10 --trials 12 --seed 0 --out configs/fitted/crowd-300-constvel-fit-prediction.yaml
# date: 2026-12-25T08:31:41
# split: train (tuned on) crowd-300-seed1; test (held out) crowd-300
# best of 12 trials: trial 10, prediction:10 0.0313481
# scores (tuned / defaults / constvel):
#   train (tuned on) error k=10: 0.0313 / 0.0395 / 0.0313
#   train (tuned on) ratio to constvel: 1.000 / 1.260 / 1.000
#   test (held out) error k=10: 0.0324 / 0.0417 / 0.0324
#   test (held out) ratio to constvel: 1.000 / 1.285 / 1.000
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
  - crowd-300-seed1
  test_sequences:
  - crowd-300
  trials: 12
  seed: 0
  value: 0.03134807640052491
  command: harness tune --motion constvel-fit --dataset synth --train-sequences crowd-300-seed1
    --test-sequences crowd-300 --objective prediction:10 --trials 12 --seed 0 --out
    configs/fitted/crowd-300-constvel-fit-prediction.yaml
  date: '2026-12-25T08:31:41'
