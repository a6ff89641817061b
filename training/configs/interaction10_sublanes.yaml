# Stage 2 with wide lanelets split into sub-lanes (model.lane_max_width: 8): as
# interaction10_laneframe_long.yaml (stage 1's final weights, a fresh Adam at 2.5e-4 halved after
# epochs 14, 24, 32, 36 of 40, windows every 0.5 s), with every lanelet whose median width is above
# 8 m split across into parallel sub-lanes at most 8 m wide (LaneGraph::build). Why: at
# DR_USA_Roundabout_FT, a quarter of the validation windows, lanelets are up to 18 m wide; a lane
# raster reaches 2 m to each side of its centerline, so the ground-truth end of 18 % of FT's
# windows lay more than 1 m from the heatmap's support, and 41 of its 42 misses in 308 windows
# were of those (docs/training.md, "Wide lanelets split into sub-lanes"). Split so, the support
# holds all but 1.3 %; the other maps change little (MA 133 -> 152 pieces, FT 60 -> 91).
#   cd training && torchrun --standalone --nproc_per_node 2 -m gohome_training.train \
#     --config configs/interaction10_sublanes.yaml \
#     init_from=../models/runs/interaction10_laneframe/checkpoint_last.pt \
#     out_dir=../models/runs/interaction10_sublanes resume=auto train.progress=false \
#     train.budget_minutes=45
base: interaction10_laneframe_long.yaml
model:
  lane_max_width: 8.0
