#pragma once
// The public API of the gohome core. No ROS in here.
//
//   gohome::Predictor predictor({"models/gohome_interaction.safetensors"});
//   predictor.set_map(lanelets);                        // once per map
//   auto preds = predictor.predict(agents, t_now, {42}); // K trajectories per target
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "gohome/config.hpp"
#include "gohome/heatmap.hpp"
#include "gohome/input_check.hpp"
#include "gohome/lane_graph.hpp"
#include "gohome/scene.hpp"

namespace gohome {

struct Trajectory {
  Eigen::MatrixX2d points;  // (future_steps, 2), world frame, at t_now + (i+1)*dt
  double probability = 0;
};

struct Prediction {
  int64_t agent_id = 0;
  bool fallback = false;        // true: physics fallback, not the network
  std::string fallback_reason;  // why, when fallback
  Pose2 frame;                  // target frame used (world pose of the target at t_now)
  std::vector<Trajectory> modes;  // exactly num_modes, by descending probability
  std::optional<Heatmap> heatmap; // when requested and not fallback; target frame
};

struct PredictOptions {
  bool return_heatmap = false;
  // A target farther than this from every lane uses the fallback (m).
  double max_lane_distance = 10.0;
  // A target slower than this (m/s) whose nearest lane is beyond the lane rasters' reach
  // (raster_width / 2 of the model) uses the fallback: a car parked off the lanes, whose position
  // the heatmap (on the lane rasters only) cannot hold. 0 turns the rule off.
  double parked_speed = 0.5;
  // A target with fewer valid states than this at t_now, t_now - dt, ... (the model's
  // hist_steps times) uses the fallback: a track that has just appeared. The network learned
  // from full histories; on validation windows cut to 7 states the bundled model did worse than
  // the physics fallback at two of three locations, with 8 better at all (bench/short_history.py,
  // docs/architecture.md, "Fallback"). 1 turns the rule off; more than hist_steps is an error.
  int min_history = 8;

  // Throws InputError naming the first bad option (negative or NaN: a NaN would silently turn
  // its rule off). Predictor::predict calls it; hosts call it once at start-up too.
  void validate() const;
  // The same, and the bounds that depend on the model (min_history <= hist_steps).
  void validate(const ModelConfig& cfg) const;
};

// Per target: fallback (physics_fallback) when the target's class is not in config().classes,
// the map is empty, the target is farther than max_lane_distance from every lane, it is parked
// off the lanes (slower than parked_speed and beyond raster_width / 2 of every lane), it has fewer
// than min_history states in the model's history window, no lane lies in
// the input square, or the heatmap is empty; fallback_reason says which. Otherwise: featurize,
// forward every model, ensemble the heatmaps (one model: its heatmap as is), sample K end points,
// complete them with the FIRST model's trajectory MLP (the end points already carry the ensemble;
// averaging trajectories of different MLPs would move them off their end points), and transform
// to the world frame. When the sampler finds fewer than K end points (the heatmap's mass ran out),
// the remaining modes are the first physics modes at probability 0.
//
// Not thread-safe: predict() reuses one set of buffers (features, workspaces, heatmap, sampler)
// per Predictor so that the hot path does not allocate. Use one Predictor per thread.
class Predictor {
 public:
  // One or more weights files; several are ensembled by weighted heatmap averaging. All must
  // share hist_steps, future_steps, dt, heatmap geometry and num_modes (WeightsError otherwise).
  explicit Predictor(const std::vector<std::string>& weights_paths,
                     const std::vector<double>& ensemble_weights = {});
  ~Predictor();
  Predictor(Predictor&&) noexcept;
  Predictor& operator=(Predictor&&) noexcept;

  const ModelConfig& config() const;  // of the first model
  // Replaces the map. Returns the warnings of LaneGraph::build (skipped lanelets, broken links).
  // A lane_frame "lane" model encodes every lane piece of the map here, once (Model::encode_pieces).
  std::vector<std::string> set_map(const std::vector<Lanelet>& lanelets);
  const LaneGraph& graph() const;

  // Predicts each target id at t_now; each gets a Prediction (network or fallback). Throws
  // InputError when a target id is absent from agents, or when any agent fails check_agents()
  // or a target has no valid state at t_now (the message lists every such agent).
  std::vector<Prediction> predict(const std::vector<Agent>& agents, double t_now,
                                  const std::vector<int64_t>& target_ids,
                                  const PredictOptions& options = {});
  // The same, serving what is safe to serve: agents that fail check_agents() are left out of the
  // scene before anything is featurized, so a bad agent changes no other prediction (each
  // prediction equals the one made without the bad agent). Bad targets, and targets without a
  // valid state at t_now, get no Prediction. `rejected` is cleared, then gets one entry per agent
  // left out, in agent order. An id absent from agents still throws InputError: that is the
  // caller's fault, not the input's.
  std::vector<Prediction> predict(const std::vector<Agent>& agents, double t_now,
                                  const std::vector<int64_t>& target_ids, const PredictOptions& options,
                                  std::vector<Rejection>& rejected);
  // Convenience: sets the map from scene.lanelets when it differs from the current one.
  std::vector<Prediction> predict(const Scene& scene, const std::vector<int64_t>& target_ids,
                                  const PredictOptions& options = {});

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace gohome
