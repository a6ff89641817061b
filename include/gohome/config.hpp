#pragma once
// Model configuration. It travels inside the weights file (safetensors metadata, key
// "gohome_config"); the values below are the defaults used when *creating* a model (training,
// random-weight benchmarks), never when reading one.
#include <cstdint>
#include <string>
#include <vector>

namespace gohome {

constexpr int kFormatVersion = 1;
constexpr int kMaxMeanShiftSteps = 50;  // ModelConfig::sampler_mean_shift_steps
// Upper bounds of the sizes a config may give, far above any real model. The buffers a Predictor
// allocates follow from these sizes, so a corrupt or crafted weights file must not name 1e9 lanes.
struct ConfigLimits {
  static constexpr int max_width = 4096;         // channels, cell_hidden, mlp_hidden
  static constexpr int max_steps = 1000;         // hist_steps, future_steps
  static constexpr int max_lanes = 4096;         // max_lanes and top_k
  static constexpr int max_agents = 1024;
  static constexpr int max_lane_points = 256;
  static constexpr int max_raster_cells = 65536;  // raster rows x cols
  static constexpr int max_raster_channels = 256;
  static constexpr long long max_heatmap_pixels = 2048LL * 2048;
  static constexpr int max_modes = 64;
};
constexpr int kLanePointDim = 5;   // x, y, tx, ty, width
constexpr int kAgentStepDim = 6;   // x, y, speed, cos(yaw), sin(yaw), valid
constexpr int kTargetStepDim = 3;  // x, y, valid
constexpr int kCellGeomDim = 6;    // x, y, cos(heading), sin(heading), curvature, occupancy
constexpr int kNumRelations = 4;   // pred, succ, left, right
// Names of the relations in their order (Relation in lane_graph.hpp, weight names graph*.{name}).
inline constexpr const char* kRelationNames[kNumRelations] = {"pred", "succ", "left", "right"};

struct ModelConfig {
  int format_version = kFormatVersion;
  int channels = 64;
  int num_heads = 4;
  int hist_steps = 10;      // includes the current step
  int future_steps = 30;
  double dt = 0.1;          // seconds between steps
  double input_range = 128.0;   // side of the square around the target that is encoded (m)
  int max_lanes = 256;
  int max_agents = 64;
  int lane_points = 10;
  double lane_split_length = 10.0;  // target mean lanelet length after splitting (m)
  // Lanelets wider than this (m, their median width) are split across into parallel sub-lanelets
  // at most this wide (LaneGraph::build), so that the lane rasters reach across them; 0 = never. Optional on read
  // (absent: 0) and written only when set, so configs from before it read and hash the same.
  double lane_max_width = 0.0;
  double raster_length = 20.0;
  double raster_width = 4.0;
  double raster_resolution = 0.5;
  int raster_channels = 8;
  int cell_hidden = 16;
  int heatmap_rows = 384;
  int heatmap_cols = 384;
  double heatmap_resolution = 0.5;
  double heatmap_origin_x = -96.0;  // target frame, metres, lower-left corner
  double heatmap_origin_y = -96.0;
  int top_k = 20;
  double sampler_radius = 1.8;
  int sampler_mean_shift_steps = 0;  // moves of each end point towards its mode (sampler.hpp)
  int num_modes = 6;
  int mlp_hidden = 64;
  double feature_scale = 0.1;  // metres -> model units
  std::vector<std::string> classes = {"vehicle"};  // agent classes the model covers
  // Where the lane encoder sees each lane: "target" (the paper: in the target's frame, so every
  // target encodes its lanes anew) or "lane" (in the lane's own frame, a function of the map only,
  // then joined with the lane's pose in the target's frame; docs/architecture.md). Optional on
  // read: files written before it have "target".
  std::string lane_frame = "target";

  int raster_rows() const { return static_cast<int>(raster_length / raster_resolution + 0.5); }
  int raster_cols() const { return static_cast<int>(raster_width / raster_resolution + 0.5); }
  int raster_cells() const { return raster_rows() * raster_cols(); }
  int heatmap_pixels() const { return heatmap_rows * heatmap_cols; }

  // Throws gohome::ConfigError naming the first inconsistent field.
  void validate() const;
  std::string to_json() const;
  // Every key must be present; unknown keys are rejected too; integer keys must be JSON
  // integers. The result is validate()d. Throws ConfigError naming the offending key.
  static ModelConfig from_json(const std::string& json);
};

}  // namespace gohome
