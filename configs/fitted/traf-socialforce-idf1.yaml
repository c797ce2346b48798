# harness tune fragment: socialforce on traf, objective IDF1 (higher is better)
# command: harness tune --motion socialforce --dataset traf --train-sequences TRAF29,TRAF53_1,TRAF53_2 --test-sequences TRAF53_5,TRAF53_6,TRAF53_7 --objective IDF1 --trials 40 --seed 0 --data-root /work/shared/data --detections gt-noise:paper-traf --seeds 2 --fps 30.0 --out results/tune13/socialforce-traf-idf1.yaml
# date: 2026-12-25T08:09:57
# split: train (tuned on) TRAF29, TRAF53_1, TRAF53_2; test (held out) TRAF53_5, TRAF53_6, TRAF53_7
# best of 40 trials: trial 5, IDF1 63.3684
# scores (tuned / defaults / constvel):
#   train (tuned on) MOTA: 64.09 / 64.02 / 64.00
#   train (tuned on) IDF1: 63.37 / 59.89 / 61.28
#   train (tuned on) HOTA: 38.65 / 37.42 / 37.96
#   test (held out) MOTA: 78.49 / 78.54 / 78.49
#   test (held out) IDF1: 80.03 / 79.06 / 79.16
#   test (held out) HOTA: 48.71 / 48.58 / 48.63
# use: harness run --config configs/paper.yaml --config THIS_FILE (later files win key by key)
motion:
  socialforce:
    v0: 0.00019042071927315822
    sigma: 0.1605921559340443
    step_time: 10.8951864917041
    fov_half_angle_deg: 43.19852219280766
    fov_weight: 0.10455248706718923
    neighbor_dist: 0.8218510919953474
    max_speed_factor: 1.7564745096148295
    vertical_scale: 3.553157158033703
tracker:
  n_init: 2
  max_age: 63
  gate: 5.289969665980504
  max_cost: 0.6906327265258059
  low_max_cost: 0.5625633492738551
  iou_buffer: 0.2627798761785947
  motion_max_misses: 32
tuned:
  motion: socialforce
  dataset: traf
  split: train
  objective: IDF1
  train_sequences:
  - TRAF29
  - TRAF53_1
  - TRAF53_2
  test_sequences:
  - TRAF53_5
  - TRAF53_6
  - TRAF53_7
  trials: 40
  seed: 0
  value: 63.368367267940904
  command: harness tune --motion socialforce --dataset traf --train-sequences TRAF29,TRAF53_1,TRAF53_2
    --test-sequences TRAF53_5,TRAF53_6,TRAF53_7 --objective IDF1 --trials 40 --seed
    0 --data-root /work/shared/data --detections gt-noise:paper-traf --seeds 2 --fps
    30.0 --out results/tune13/socialforce-traf-idf1.yaml
  date: '2026-12-25T08:09:57'
