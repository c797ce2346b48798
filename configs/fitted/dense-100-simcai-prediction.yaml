# harness tune fragment: simcai on synth, objective prediction:10 (lower is better)
# command: harness tune --motion simcai --dataset synth --train-sequences dense-100-seed1 --test-sequences dense-100 --objective prediction:10 --trials 40 --seed 0 --out results/tune13/simcai-dense-prediction.yaml
# date: 2026-12-25T07:56:51
# split: train (tuned on) dense-100-seed1; test (held out) dense-100
# best of 40 trials: trial 24, prediction:10 0.0113396
# scores (tuned / defaults / constvel):
#   train (tuned on) error k=10: 0.0113 / 0.0780 / 0.0113
#   train (tuned on) ratio to constvel: 1.000 / 6.882 / 1.000
#   test (held out) error k=10: 0.0116 / 0.0787 / 0.0115
#   test (held out) ratio to constvel: 1.009 / 6.845 / 1.000
# use: harness run --config configs/paper.yaml --config THIS_FILE (later files win key by key)
motion:
  simcai:
    d_pub: 4.618210763264891
    d_soc: 0.2800515436705919
    tau: 13.350026235476262
    phi: 59.78158951921253
    rho: 0.2230034556255542
    radius_factor: 0.26801651583010777
    max_speed_factor: 1.3834465559865037
    max_speed_floor: 0.04837411828587203
    neighbor_dist: 5.561811726853157
    time_horizon: 20.052202088894916
    eps: 0.4210068901613153
    steer: 0.47032154829717104
    vertical_scale: 3.0577774501005495
tuned:
  motion: simcai
  dataset: synth
  split: train
  objective: prediction:10
  train_sequences:
  - dense-100-seed1
  test_sequences:
  - dense-100
  trials: 40
  seed: 0
  value: 0.011339640355098763
  command: harness tune --motion simcai --dataset synth --train-sequences dense-100-seed1
    --test-sequences dense-100 --objective prediction:10 --trials 40 --seed 0 --out
    results/tune13/simcai-dense-prediction.yaml
  date: '2026-12-25T07:56:51'
