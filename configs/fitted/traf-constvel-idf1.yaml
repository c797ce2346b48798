# harness tune fragment: constvel on traf, objective IDF1 (higher is better)
# command: harness tune --motion constvel --dataset traf --train-sequences TRAF29,TRAF53_1,TRAF53_2 --test-sequences TRAF53_5,TRAF53_6,TRAF53_7 --objective IDF1 --trials 40 --seed 0 --data-root /work/shared/data --detections gt-noise:paper-traf --seeds 2 --fps 30.0 --out results/tune13/constvel-traf-idf1.yaml
# date: 2026-12-25T08:02:22
# split: train (tuned on) TRAF29, TRAF53_1, TRAF53_2; test (held out) TRAF53_5, TRAF53_6, TRAF53_7
# best of 40 trials: trial 39, IDF1 63.9629
# scores (tuned / defaults / constvel):
#   train (tuned on) MOTA: 64.08 / 64.00 / 64.00
#   train (tuned on) IDF1: 63.96 / 61.28 / 61.28
#   train (tuned on) HOTA: 38.86 / 37.96 / 37.96
#   test (held out) MOTA: 78.55 / 78.49 / 78.49
#   test (held out) IDF1: 80.57 / 79.16 / 79.16
#   test (held out) HOTA: 48.86 / 48.63 / 48.63
# use: harness run --config configs/paper.yaml --config THIS_FILE (later files win key by key)
motion:
  constvel: {}
tracker:
  n_init: 2
  max_age: 87
  gate: 5.508841281884783
  max_cost: 0.741249415597415
  low_max_cost: 0.6170203387216115
  iou_buffer: 0.059446630104969325
  motion_max_misses: 44
tuned:
  motion: constvel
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
  value: 63.96294772011879
  command: harness tune --motion constvel --dataset traf --train-sequences TRAF29,TRAF53_1,TRAF53_2
    --test-sequences TRAF53_5,TRAF53_6,TRAF53_7 --objective IDF1 --trials 40 --seed
    0 --data-root /work/shared/data --detections gt-noise:paper-traf --seeds 2 --fps
    30.0 --out results/tune13/constvel-traf-idf1.yaml
  date: '2026-12-25T08:02:22'
