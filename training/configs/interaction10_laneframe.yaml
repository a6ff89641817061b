# The bundled model's recipe (scripts/train_default_model.sh): interaction10_summed.yaml with
# every lane encoded in its own frame and joined with its pose (model.lane_frame: lane;
# docs/architecture.md, Forward, step 1): the same data, windows, seed, loss and schedule, so the
# two runs differ in the lane encoder's frame only. Each distinct lane piece of a batch is encoded
# once; in the vehicle the Predictor encodes a map's pieces once, which takes the lane encoder
# (about 80 % of a target's multiply-adds) out of the per-target cost. It beat the target-frame
# recipe (docs/training.md, "Lanes encoded in their own frame"). By hand:
#   cd training && torchrun --standalone --nproc_per_node 2 -m gohome_training.train \
#     --config configs/interaction10_laneframe.yaml out_dir=../models/runs/interaction10_laneframe \
#     resume=auto train.progress=false train.budget_minutes=45
base: interaction10_summed.yaml   # everything but the lane encoder's frame
model:
  lane_frame: lane
