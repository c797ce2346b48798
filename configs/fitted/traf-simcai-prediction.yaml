# harness tune fragment: simcai on traf, objective prediction:10 (lower is better)
# command: harness tune --motion simcai --dataset traf --train-sequences TRAF29,TRAF53_1,TRAF53_2 --test-sequences TRAF53_5,TRAF53_6,TRAF53_7 --objective prediction:10 --trials 60 --seed 0 --data-root /work/shared/data --fps 30.0 --out results/tune13/simcai-traf-prediction.yaml
# date: 2026-12-25T07:55:29
# split: train (tuned on) TRAF29, TRAF53_1, TRAF53_2; test (held out) TRAF53_5, TRAF53_6, TRAF53_7
# best of 60 trials: trial 50, prediction:10 0.108802
# scores (tuned / defaults / constvel):
#   train (tuned on) error k=10: 0.1088 / 0.1421 / 0.1266
#   train (tuned on) ratio to constvel: 0.860 / 1.123 / 1.000
#   test (held out) error k=10: 0.1266 / 0.1629 / 0.1078
#   test (held out) ratio to constvel: 1.174 / 1.512 / 1.000
# use: harness run --config configs/paper.yaml --config THIS_FILE (later files win key by key)
motion:
  simcai:
    d_pub: 3.519956039887386
    d_soc: 0.5274990057738058
    tau: 26.595940984620686
    phi: 45.06922869430868
    rho: 0.28960768406844883
    radius_factor: 0.45241122211953677
    max_speed_factor: 0.9024877638668986
    max_speed_floor: 0.007125826534208827
    neighbor_dist: 4.695173751192014
    time_horizon: 9.759081714148126
    eps: 0.13132130671999723
    steer: 0.7944640899157934
    vertical_scale: 5.966837272216274
tuned:
  motion: simcai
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
  value: 0.10880197744618125
  command: harness tune --motion simcai --dataset traf --train-sequences TRAF29,TRAF53_1,TRAF53_2
    --test-sequences TRAF53_5,TRAF53_6,TRAF53_7 --objective prediction:10 --trials
    60 --seed 0 --data-root /work/shared/data --fps 30.0 --out results/tune13/simcai-traf-prediction.yaml
  date: '2026-12-25T07:55:29'
