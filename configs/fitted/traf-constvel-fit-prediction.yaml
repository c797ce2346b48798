# harness tune fragment: constvel-fit on traf, objective prediction:10 (lower is better)
# command: harness tune --motion constvel-fit --dataset traf --train-sequences TRAF29,TRAF53_1,TRAF53_2 --test-sequences TRAF53_5,TRAF53_6,TRAF53_7 --objective prediction:10 --trials 15 --seed 0 --data-root /work/shared/data --fps 30.0 --out configs/fitted/traf-constvel-fit-prediction.yaml
# date: 2026-12-25T08:31:15
# split: train (tuned on) TRAF29, TRAF53_1, TRAF53_2; test (held out) TRAF53_5, TRAF53_6, TRAF53_7
# best of 15 trials: trial 9, prediction:10 0.033137
# scores (tuned / defaults / constvel):
#   train (tuned on) error k=10: 0.0331 / 0.0420 / 0.1266
#   train (tuned on) ratio to constvel: 0.262 / 0.332 / 1.000
#   test (held out) error k=10: 0.0378 / 0.0397 / 0.1078
#   test (held out) ratio to constvel: 0.351 / 0.368 / 1.000
# use: harness run --config configs/paper.yaml --config THIS_FILE (later files win key by key)
motion:
  constvel-fit:
    window: 22
tuned:
  motion: constvel-fit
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
  trials: 15
  seed: 0
  value: 0.03313704987395431
  command: harness tune --motion constvel-fit --dataset traf --train-sequences TRAF29,TRAF53_1,TRAF53_2
    --test-sequences TRAF53_5,TRAF53_6,TRAF53_7 --objective prediction:10 --trials
    15 --seed 0 --data-root /work/shared/data --fps 30.0 --out configs/fitted/traf-constvel-fit-prediction.yaml
  date: '2026-12-25T08:31:15'
