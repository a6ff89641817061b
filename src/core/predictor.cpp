// The public API: weights -> models, map -> lane graph, agents -> K trajectories per target.
#include "gohome/predictor.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <utility>

#include "gohome/ensemble.hpp"
#include "gohome/errors.hpp"
#include "gohome/fallback.hpp"
#include "gohome/featurizer.hpp"
#include "gohome/model.hpp"
#include "gohome/sampler.hpp"
#include "gohome/weights.hpp"

namespace gohome {

namespace {

template <typename T>
std::string str(const T& v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string str(const std::vector<std::string>& v) {
  std::string out = "[";
  for (size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + v[i];
  return out + "]";
}

// The fields every ensembled model must share: those that shape the features and the lane
// graph (one Featurizer and one LaneGraph serve all models), the heatmap and the outputs.
// Channels, heads, top_k and hidden sizes may differ.
void check_consistent(const ModelConfig& a, const std::string& path_a, const ModelConfig& b,
                      const std::string& path_b) {
  auto check = [&](const char* field, const auto& va, const auto& vb) {
    if (!(va == vb))
      throw WeightsError("weights file '" + path_b + "': " + field + " = " + str(vb) +
                         " differs from '" + path_a + "' (" + str(va) + "); ensembled models must agree");
  };
#define GOHOME_CHECK_FIELD(f) check(#f, a.f, b.f)
  GOHOME_CHECK_FIELD(hist_steps);
  GOHOME_CHECK_FIELD(future_steps);
  GOHOME_CHECK_FIELD(dt);
  GOHOME_CHECK_FIELD(input_range);
  GOHOME_CHECK_FIELD(max_lanes);
  GOHOME_CHECK_FIELD(max_agents);
  GOHOME_CHECK_FIELD(lane_points);
  GOHOME_CHECK_FIELD(lane_split_length);
  GOHOME_CHECK_FIELD(lane_max_width);  // one LaneGraph: the same lanes for every model
  GOHOME_CHECK_FIELD(raster_length);
  GOHOME_CHECK_FIELD(raster_width);
  GOHOME_CHECK_FIELD(raster_resolution);
  GOHOME_CHECK_FIELD(heatmap_rows);
  GOHOME_CHECK_FIELD(heatmap_cols);
  GOHOME_CHECK_FIELD(heatmap_resolution);
  GOHOME_CHECK_FIELD(heatmap_origin_x);
  GOHOME_CHECK_FIELD(heatmap_origin_y);
  GOHOME_CHECK_FIELD(sampler_radius);
  GOHOME_CHECK_FIELD(sampler_mean_shift_steps);
  GOHOME_CHECK_FIELD(num_modes);
  GOHOME_CHECK_FIELD(feature_scale);
  GOHOME_CHECK_FIELD(classes);
#undef GOHOME_CHECK_FIELD
}

bool same_polyline(const Polyline& a, const Polyline& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (a[i] != b[i]) return false;
  return true;
}

bool same_lanelets(const std::vector<Lanelet>& a, const std::vector<Lanelet>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    const Lanelet &x = a[i], &y = b[i];
    const bool same_width = x.width == y.width || (std::isnan(x.width) && std::isnan(y.width));
    if (x.id != y.id || !same_width || !same_polyline(x.centerline, y.centerline) ||
        !same_polyline(x.left_bound, y.left_bound) || !same_polyline(x.right_bound, y.right_bound) ||
        x.predecessors != y.predecessors || x.successors != y.successors ||
        x.left_neighbors != y.left_neighbors || x.right_neighbors != y.right_neighbors)
      return false;
  }
  return true;
}

}  // namespace

struct Predictor::Impl {
  std::vector<std::string> paths;
  std::vector<Model> models;
  std::vector<double> ensemble_weights;
  Featurizer featurizer;
  LaneGraph graph;
  std::vector<Lanelet> lanelets;  // the current map, for predict(Scene)
  bool has_map = false;

  // Hot-path buffers, reused by every prediction.
  Features features;
  std::vector<Workspace> workspaces;  // one per model: their heatmaps are ensembled
  std::vector<RowMatrixXf> piece_encodings;  // per model, lane_frame "lane": its lane encoder on the map
  std::vector<const Heatmap*> heatmap_ptrs;
  Heatmap ensembled;
  GreedySampler sampler;
  std::vector<EndPoint> ends;
  std::vector<Eigen::MatrixX2d> completions;
  std::vector<int64_t> id_scratch;
  std::vector<Rejection> rejections;  // of the strict predict()

  Impl(std::vector<std::string> weights_paths, std::vector<Model> loaded, std::vector<double> weights)
      : paths(std::move(weights_paths)),
        models(std::move(loaded)),
        ensemble_weights(std::move(weights)),
        featurizer(models.front().config()),
        workspaces(models.size()),
        piece_encodings(models.size()),
        sampler(models.front().config().sampler_radius, models.front().config().sampler_mean_shift_steps) {
    for (const Workspace& ws : workspaces) heatmap_ptrs.push_back(&ws.heatmap);
    ends.reserve(models.front().config().num_modes);
  }

  // Empty when the network can serve the target.
  std::string fallback_reason(const Agent& agent, const AgentState& now, double t_now,
                              const PredictOptions& options) const {
    const ModelConfig& cfg = models.front().config();
    const std::string cls = to_string(agent.cls);
    if (std::find(cfg.classes.begin(), cfg.classes.end(), cls) == cfg.classes.end())
      return "class '" + cls + "' not covered by the model (classes: " + str(cfg.classes) + ")";
    if (graph.empty()) return "empty map";
    const double d = graph.distance_to_nearest_lane(Vec2(now.x, now.y));
    if (d > options.max_lane_distance)
      return "nearest lane " + str(d) + " m away (max_lane_distance " + str(options.max_lane_distance) + " m)";
    const double speed = std::hypot(now.vx, now.vy), reach = 0.5 * cfg.raster_width;
    if (speed < options.parked_speed && d > reach)
      return "parked off the lanes: speed " + str(speed) + " m/s (parked_speed " + str(options.parked_speed) +
             "), nearest lane " + str(d) + " m away, beyond the lane rasters' " + str(reach) + " m";
    if (options.min_history > 1) {
      int states = 1;  // now
      AgentState s;
      for (int k = 1; k < cfg.hist_steps; ++k) states += featurizer.state_at(agent, t_now - k * cfg.dt, s);
      if (states < options.min_history)
        return "history of " + std::to_string(states) + " of " + std::to_string(cfg.hist_steps) +
               " states (min_history " + std::to_string(options.min_history) + "): a track this new";
    }
    return {};
  }

  void fill_fallback(const AgentState& now, Prediction& p) const {
    const ModelConfig& cfg = models.front().config();
    for (FallbackMode& m : physics_fallback(now, cfg.num_modes, cfg.future_steps, cfg.dt))
      p.modes.push_back(Trajectory{std::move(m.points), m.probability});
  }

  // Network path. Returns false (with a reason) when the scene gives the network nothing to work on.
  bool run_network(const std::vector<Agent>& agents, size_t target_index, double t_now,
                   const AgentState& now, const PredictOptions& options, Prediction& p,
                   std::string& reason) {
    const ModelConfig& cfg = models.front().config();
    // Lane-frame models read the map's piece encodings (set_map), never lane_local.
    featurizer.featurize(graph, agents, target_index, t_now, features, LaneLocal::kSkip);
    if (features.num_lanes == 0) {
      reason = "no lane inside the input square";
      return false;
    }
    // featurize -> rank -> raster cells of the top-k -> heatmap, per model (each ranks its own lanes)
    for (size_t m = 0; m < models.size(); ++m) {
      Workspace& ws = workspaces[m];
      models[m].rank(features, ws, models[m].encodes_lanes_per_map() ? &piece_encodings[m] : nullptr);
      featurizer.raster_cells(graph, features, ws.top_lanes.data(), static_cast<int>(ws.top_lanes.size()),
                              ws.cells);
      models[m].heatmap(ws.cells, ws);
    }
    const Heatmap* heatmap = &workspaces.front().heatmap;
    if (models.size() > 1) {
      ensemble_heatmaps(heatmap_ptrs, ensemble_weights, ensembled);
      heatmap = &ensembled;
    }
    const int n = sampler.sample(*heatmap, cfg.num_modes, ends);
    if (n == 0) {
      reason = "empty heatmap (no raster cell inside the image)";
      return false;
    }
    // Completion uses the first model's MLP only: the end points already carry the ensemble, and
    // averaging trajectories of different MLPs would move them off their end points.
    models.front().complete(features, ends, n, completions);
    p.frame = features.frame;
    for (int i = 0; i < n; ++i) {
      const Eigen::MatrixX2d& local = completions[i];
      Trajectory t;
      t.probability = ends[i].probability;
      t.points.resize(local.rows(), 2);
      for (Eigen::Index k = 0; k < local.rows(); ++k)
        t.points.row(k) = features.frame.to_world(Vec2(local(k, 0), local(k, 1))).transpose();
      p.modes.push_back(std::move(t));
    }
    if (n < cfg.num_modes) {  // the heatmap's mass ran out: physics modes at probability 0
      auto pad = physics_fallback(now, cfg.num_modes - n, cfg.future_steps, cfg.dt);
      for (FallbackMode& m : pad) p.modes.push_back(Trajectory{std::move(m.points), 0.0});
    }
    if (options.return_heatmap) p.heatmap = *heatmap;
    return true;
  }
};

Predictor::Predictor(const std::vector<std::string>& weights_paths,
                     const std::vector<double>& ensemble_weights) {
  if (weights_paths.empty()) throw InputError("Predictor: no weights file given");
  if (!ensemble_weights.empty() && ensemble_weights.size() != weights_paths.size())
    throw InputError("Predictor: " + std::to_string(ensemble_weights.size()) + " ensemble weights for " +
                     std::to_string(weights_paths.size()) + " weights files");
  std::vector<double> weights = ensemble_weights;
  if (weights.empty()) weights.assign(weights_paths.size(), 1.0);
  double total = 0;
  for (size_t i = 0; i < weights.size(); ++i) {
    if (!(weights[i] >= 0) || !std::isfinite(weights[i]))
      throw InputError("Predictor: ensemble weight " + std::to_string(i) + " (" + weights_paths[i] +
                       ") = " + std::to_string(weights[i]) + " is negative or not finite");
    total += weights[i];
  }
  if (!(total > 0)) throw InputError("Predictor: the ensemble weights sum to 0");

  std::vector<Model> models;
  models.reserve(weights_paths.size());
  ModelConfig first;
  for (size_t i = 0; i < weights_paths.size(); ++i) {
    const WeightsFile file = WeightsFile::load(weights_paths[i]);
    if (i == 0)
      first = file.config();
    else
      check_consistent(first, weights_paths[0], file.config(), weights_paths[i]);
    models.emplace_back(file);
  }
  impl_ = std::make_unique<Impl>(weights_paths, std::move(models), std::move(weights));
}

Predictor::~Predictor() = default;
Predictor::Predictor(Predictor&&) noexcept = default;
Predictor& Predictor::operator=(Predictor&&) noexcept = default;

const ModelConfig& Predictor::config() const { return impl_->models.front().config(); }
const LaneGraph& Predictor::graph() const { return impl_->graph; }

void PredictOptions::validate() const {
  if (!(max_lane_distance >= 0))
    throw InputError("PredictOptions: max_lane_distance must be >= 0, got " + std::to_string(max_lane_distance));
  if (!(parked_speed >= 0))
    throw InputError("PredictOptions: parked_speed must be >= 0, got " + std::to_string(parked_speed));
  if (min_history < 1)
    throw InputError("PredictOptions: min_history must be >= 1, got " + std::to_string(min_history));
}

void PredictOptions::validate(const ModelConfig& cfg) const {
  validate();
  if (min_history > cfg.hist_steps)
    throw InputError("PredictOptions: min_history " + std::to_string(min_history) +
                     " is more than the model's history of " + std::to_string(cfg.hist_steps) + " states");
}

std::vector<std::string> Predictor::set_map(const std::vector<Lanelet>& lanelets) {
  // Built aside and swapped in together, so that a throw leaves the old map and its encodings.
  LaneGraph graph = LaneGraph::build(lanelets, config());
  std::vector<RowMatrixXf> encodings(impl_->models.size());
  for (size_t m = 0; m < impl_->models.size(); ++m)  // once per map, not per target
    if (impl_->models[m].encodes_lanes_per_map()) impl_->models[m].encode_pieces(graph, encodings[m]);
  impl_->graph = std::move(graph);
  impl_->piece_encodings = std::move(encodings);
  impl_->lanelets = lanelets;
  impl_->has_map = true;
  return impl_->graph.warnings();
}

std::vector<Prediction> Predictor::predict(const std::vector<Agent>& agents, double t_now,
                                           const std::vector<int64_t>& target_ids,
                                           const PredictOptions& options) {
  std::vector<Rejection>& rejected = impl_->rejections;
  std::vector<Prediction> out = predict(agents, t_now, target_ids, options, rejected);
  if (!rejected.empty()) {
    std::string msg = "predict: " + std::to_string(rejected.size()) + " bad agent(s): ";
    for (size_t i = 0; i < rejected.size(); ++i) msg += (i ? "; " : "") + to_string(rejected[i]);
    throw InputError(msg);
  }
  return out;
}

std::vector<Prediction> Predictor::predict(const std::vector<Agent>& agents, double t_now,
                                           const std::vector<int64_t>& target_ids,
                                           const PredictOptions& options,
                                           std::vector<Rejection>& rejected) {
  options.validate(config());
  Impl& im = *impl_;
  rejected.clear();
  const size_t num_bad = [&] {
    check_agents(agents, rejected, im.id_scratch);
    return rejected.size();
  }();
  // Bad agents leave the scene before anything reads it. The copy is made on bad input only.
  std::vector<Agent> kept;
  if (num_bad > 0) {
    kept.reserve(agents.size() - std::min(agents.size(), num_bad));
    // Rejections come one per bad agent in agent order, and agents sharing an id are all bad,
    // so a lockstep walk pairs them.
    size_t r = 0;
    for (const Agent& a : agents) {
      if (r < num_bad && rejected[r].agent_id == a.id) {
        ++r;
        continue;
      }
      kept.push_back(a);
    }
  }
  const std::vector<Agent>& scene = num_bad > 0 ? kept : agents;
  const auto is_rejected = [&](int64_t id) {
    for (size_t r = 0; r < num_bad; ++r)
      if (rejected[r].agent_id == id) return true;
    return false;
  };

  std::vector<Prediction> out;
  out.reserve(target_ids.size());
  for (int64_t id : target_ids) {
    size_t index = scene.size();
    for (size_t j = 0; j < scene.size() && index == scene.size(); ++j)
      if (scene[j].id == id) index = j;
    if (index == scene.size()) {
      if (is_rejected(id)) continue;
      throw InputError("predict: target id " + std::to_string(id) + " is not among the " +
                       std::to_string(agents.size()) + " agents");
    }
    AgentState now;
    if (!im.featurizer.state_at(scene[index], t_now, now)) {
      char t[32];
      std::snprintf(t, sizeof t, "t = %.3f", t_now);
      rejected.push_back(Rejection{id, InputFault::NoStateNow, t});
      continue;
    }

    Prediction p;
    p.agent_id = id;
    p.frame = Pose2{now.x, now.y, now.yaw};
    p.modes.reserve(config().num_modes);
    std::string reason = im.fallback_reason(scene[index], now, t_now, options);
    if (reason.empty() && !im.run_network(scene, index, t_now, now, options, p, reason)) p.modes.clear();
    if (!reason.empty()) {
      p.fallback = true;
      p.fallback_reason = reason;
      p.heatmap.reset();
      im.fill_fallback(now, p);
    }
    // Greedy picks already come in non-increasing mass; a stable sort keeps that order on ties.
    std::stable_sort(p.modes.begin(), p.modes.end(),
                     [](const Trajectory& a, const Trajectory& b) { return a.probability > b.probability; });
    out.push_back(std::move(p));
  }
  return out;
}

std::vector<Prediction> Predictor::predict(const Scene& scene, const std::vector<int64_t>& target_ids,
                                           const PredictOptions& options) {
  if (!impl_->has_map || !same_lanelets(impl_->lanelets, scene.lanelets)) set_map(scene.lanelets);
  return predict(scene.agents, scene.current_time, target_ids, options);
}

}  // namespace gohome
