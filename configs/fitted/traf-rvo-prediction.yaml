# harness tune fragment: rvo on traf, objective prediction:10 (lower is better)
# command: harness tune --motion rvo --dataset traf --train-sequences TRAF29,TRAF53_1,TRAF53_2 --test-sequences TRAF53_5,TRAF53_6,TRAF53_7 --objective prediction:10 --trials 60 --seed 0 --data-root /work/shared/data --fps 30.0 --out results/tune13/rvo-traf-prediction.yaml
# date: 2026-12-25T07:54:39
# split: train (tuned on) TRAF29, TRAF53_1, TRAF53_2; test (held out) TRAF53_5, TRAF53_6, TRAF53_7
# best of 60 trials: trial 53, prediction:10 0.107249
# scores (tuned / defaults / constvel):
#   train (tuned on) error k=10: 0.1072 / 0.1499 / 0.1266
#   train (tuned on) ratio to constvel: 0.847 / 1.184 / 1.000
#   test (held out) error k=10: 0.1182 / 0.1181 / 0.1078
#   test (held out) ratio to constvel: 1.097 / 1.096 / 1.000
# use: harness run --config configs/paper.yaml --config THIS_FILE (later files win key by key)
motion:
  rvo:
    radius_factor: 0.16466619524967024
    neighbor_dist: 2.5695617276556453
    time_horizon: 1.2353691630581056
    max_speed_factor: 0.9197627253696176
    max_speed_floor: 0.003184949165465695
    vertical_scale: 1.6124780069269664
tuned:
  motion: rvo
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
  trials: 60
  seed: 0
  value: 0.10724919952049718
  command: harness tune --motion rvo --dataset traf --train-sequences TRAF29,TRAF53_1,TRAF53_2
    --test-sequences TRAF53_5,TRAF53_6,TRAF53_7 --objective prediction:10 --trials
    60 --seed 0 --data-root /work/shared/data --fps 30.0 --out results/tune13/rvo-traf-prediction.yaml
  date: '2026-12-25T07:54:39'
