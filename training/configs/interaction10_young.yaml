# A fine-tune of the bundled model's run (interaction10.yaml, epoch 48) for young tracks: the same
# data and windows, a quarter of them with the target's history cut to its k most recent states
# (samples.history_cut; docs/training.md), at the run's last learning rate, for 4 epochs of 50000
# windows. Run once (2026-12-22, models/runs/interaction10_young, resume state committed): with
# the network forced on every history length it beats the physics fallback from 1 state on, but
# on full histories it is 2 % worse in minFDE6 and 9 % in minADE6 than the bundled model, which
# stays the default (models/MODEL_CARD.md, "New tracks").
#   cd training && torchrun --standalone --nproc_per_node 2 -m gohome_training.train \
#     --config configs/interaction10_young.yaml out_dir=../models/runs/interaction10_young resume=auto
base: interaction10.yaml   # its data, windows and evaluation
seed: 1
init_from: ../models/runs/interaction10/checkpoint_last.pt
samples:
  history_cut: 0.25
train:
  epochs: 4
  lr: 6.25e-5
  lr_milestones: []
