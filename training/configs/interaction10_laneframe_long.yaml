# Stage 2 of the bundled model's recipe (scripts/train_default_model.sh): the lane-frame run
# (interaction10_laneframe.yaml, 48 epochs, 2.4M windows seen) goes on from its final weights
# with a fresh optimizer, at a quarter of stage 1's initial learning rate, over windows taken
# every 0.5 s instead of 1 s (about twice as many distinct windows). Why: the paper trained on
# 16 epochs of 447k samples (7.2M windows seen), most of them at the middle learning rates,
# where stage 1 spent 0.4M windows each; stage 1's validation curve was still falling slowly
# (docs/training.md, "Stage 2: more windows at the middle learning rates"). 40 epochs of 50000
# windows, about 3 hours on 2 cores. By hand:
#   cd training && torchrun --standalone --nproc_per_node 2 -m gohome_training.train \
#     --config configs/interaction10_laneframe_long.yaml \
#     init_from=../models/runs/interaction10_laneframe/checkpoint_last.pt \
#     out_dir=../models/runs/interaction10_laneframe_long \
#     resume=auto train.progress=false train.budget_minutes=45
base: interaction10_laneframe.yaml   # the same model, data, loss and seed
samples:
  stride: 5
train:
  epochs: 40
  lr: 2.5e-4
  lr_milestones: [14, 24, 32, 36]
