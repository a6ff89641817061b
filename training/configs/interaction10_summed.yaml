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
base: interaction10.yaml   # everything but the loss's reduction
loss:
  heatmap_reduction: sample_sum
