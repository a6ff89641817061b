# Stage 1 of the bundled model's recipe (interaction10.yaml) trained from the start with the heatmap
# loss summed over each sample's pixels (loss.heatmap_reduction: sample_sum): everything else,
# the seed and so the initial weights and the window order included, is interaction10.yaml's, so
# the two runs differ in the loss's reduction only. The recipe's second stage re-aimed encoders
# that had learnt 48 epochs mostly from the lane BCE (docs/training.md, "The heatmap loss's share
# of the gradient"); this run tests whether training so from the start does better. About 7 hours
# of epochs on 2 cores: run in budgeted chunks, resume state committed in
# models/runs/interaction10_summed:
#   cd training && torchrun --standalone --nproc_per_node 2 -m gohome_training.train \
#     --config configs/interaction10_summed.yaml out_dir=../models/runs/interaction10_summed \
#     resume=auto train.progress=false train.budget_minutes=45
seed: 0
data: splits:train
val_data: splits:val
samples:
  stride: 10
loss:
  heatmap_reduction: sample_sum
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
