# The learned motion model trained on TRAF (make train-traf: harness train-motion --dataset traf
# --train-sequences TRAF29,TRAF53_1 --val-sequences TRAF53_2 --horizons 1 --window 22 --history 22
# --seed 0). The weights are not committed (they derive from the TRAF annotations): make train-traf
# writes them to results/models/learned-traf.npz, which this fragment names (relative to the
# repository root, where make runs). TRAF53_2 chose the epoch, so it counts as tuned on.
motion:
  learned: {weights: results/models/learned-traf.npz}
tuned:
  motion: learned
  dataset: traf
  objective: train-motion (one-step loss, early stopping on TRAF53_2)
  train_sequences: [TRAF29, TRAF53_1, TRAF53_2]
  test_sequences: [TRAF53_5, TRAF53_6, TRAF53_7]
  seed: 0
  command: make train-traf
