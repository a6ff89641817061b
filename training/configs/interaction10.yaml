# The bundled default model's training run (scripts/train_default_model.sh; docs/training.md):
# INTERACTION, all 10 locations (whole-file split, datasets/splits.py), plus the CommonRoad NGSIM
# and ScenarioNet training files, windows every 1 s, from the on-disk feature cache. Only what
# differs from default.yaml is listed. An "epoch" is 50000 windows: epochs walk through one random
# permutation of the ~250k training windows after another, and each ends with a validation pass.
# 48 epochs = 2.4M windows seen, about 9.6 passes (the paper: 16 epochs of 447k); batch 32 per
# process, 2 processes (torchrun, gloo) on the 2-core machine.
seed: 0
data: splits:train
val_data: splits:val
samples:
  stride: 10
train:
  epochs: 48
  samples_per_epoch: 50000
  batch_size: 32
  lr: 1.0e-3
  lr_milestones: [24, 32, 40, 44]
  num_workers: 0
  threads: 1
  checkpoint_minutes: 5
eval:
  windows: 2000         # evenly spaced over the 46k validation windows: every file keeps its share
  max_samples: 2000
