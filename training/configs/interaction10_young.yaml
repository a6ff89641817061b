# A fine-tune of the bundled model's run (interaction10.yaml, epoch 48) for young tracks: the same
# data and windows, a quarter of them with the target's history cut to its k most recent states
# (samples.history_cut; docs/training.md), at the run's last learning rate, for 4 epochs of 50000
# windows. Run once (2026-12-22, models/runs/interaction10_young, resume state committed): with
# the network forced on every history length it beats the physics fallback from 1 state on, but
# on full histories it is 2 % worse in minFDE6 and 9 % in minADE6 than the bundled model, which
# stays the default (models/MODEL_CARD.md, "New tracks").
#   cd training && torchrun --standalone --nproc_per_node 2 -m gohome_training.train \
#     --config configs/interaction10_young.yaml out_dir=../models/runs/interaction10_young resume=auto
seed: 1
data: splits:train
val_data: splits:val
init_from: ../models/runs/interaction10/checkpoint_last.pt
samples:
  stride: 10
  history_cut: 0.25
train:
  epochs: 4
  samples_per_epoch: 50000
  batch_size: 32
  lr: 6.25e-5
  lr_milestones: []
  num_workers: 0
  threads: 1
  checkpoint_minutes: 5
eval:
  windows: 2000
  max_samples: 2000
