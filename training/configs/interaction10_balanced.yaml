# The second stage of the bundled model's recipe (scripts/train_default_model.sh): 6 epochs from
# the end of interaction10.yaml (epoch 48) with the heatmap loss summed over each sample's pixels
# (loss.heatmap_reduction: sample_sum) instead of Eq. 1's pixel mean. With the pixel mean, the
# lane BCE (weight 1e-2) gave the shared encoders 13 to 27 times the heatmap loss's gradient
# (docs/training.md, "The heatmap loss's share of the gradient"); summed, the heatmap loss drives
# them. Same data and windows; a fresh Adam; 6 epochs of 50000 windows, the learning rate 2.5e-4
# halved after epochs 2 and 4. Run 2026-12-22 (models/runs/interaction10_balanced, resume state
# committed): validation minFDE6 0.765 -> 0.699 m pooled (docs/results.md). By hand:
#   cd training && torchrun --standalone --nproc_per_node 2 -m gohome_training.train \
#     --config configs/interaction10_balanced.yaml out_dir=../models/runs/interaction10_balanced resume=auto
base: interaction10.yaml   # its data, windows and evaluation
seed: 2
init_from: ../models/runs/interaction10/checkpoint_last.pt
loss:
  heatmap_reduction: sample_sum
train:
  epochs: 6
  lr: 2.5e-4
  lr_milestones: [2, 4]
