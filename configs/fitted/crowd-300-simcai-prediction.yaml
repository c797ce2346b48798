# harness tune fragment: simcai on synth, objective prediction:10 (lower is better)
# command: harness tune --motion simcai --dataset synth --train-sequences crowd-300-seed1 --test-sequences crowd-300 --objective prediction:10 --trials 40 --seed 0 --out results/tune13/simcai-crowd-prediction.yaml
# date: 2026-12-25T07:58:06
# split: train (tuned on) crowd-300-seed1; test (held out) crowd-300
# best of 40 trials: trial 31, prediction:10 0.0311962
# scores (tuned / defaults / constvel):
#   train (tuned on) error k=10: 0.0312 / 0.0456 / 0.0313
#   train (tuned on) ratio to constvel: 0.995 / 1.456 / 1.000
#   test (held out) error k=10: 0.0327 / 0.0411 / 0.0324
#   test (held out) ratio to constvel: 1.009 / 1.269 / 1.000
# use: harness run --config configs/paper.yaml --config THIS_FILE (later files win key by key)
motion:
  simcai:
    d_pub: 2.7484573415741944
    d_soc: 1.8515181705924295
    tau: 4.454422396989345
    phi: 11.872550880092113
    rho: 0.06434259086746824
    radius_factor: 0.7838891551089942
    max_speed_factor: 1.4220065788307776
    max_speed_floor: 0.04673128132845531
    neighbor_dist: 4.266787967790752
    time_horizon: 3.5351103713157688
    eps: 0.2232880361052516
    steer: 0.032434465640044194
    vertical_scale: 3.2887930802964243
tuned:
  motion: simcai
  dataset: synth
  split: train
  objective: prediction:10
  train_sequences:
  - crowd-300-seed1
  test_sequences:
  - crowd-300
  trials: 40
  seed: 0
  value: 0.031196186971221233
  command: harness tune --motion simcai --dataset synth --train-sequences crowd-300-seed1
    --test-sequences crowd-300 --objective prediction:10 --trials 40 --seed 0 --out
    results/tune13/simcai-crowd-prediction.yaml
  date: '2026-12-25T07:58:06'
