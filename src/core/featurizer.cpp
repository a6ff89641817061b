// Scene to model inputs (docs/architecture.md, "Features").
#include "gohome/featurizer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "gohome/errors.hpp"
#include "gohome/heatmap.hpp"

namespace gohome {
namespace {


bool finite(const AgentState& s) {
  return std::isfinite(s.x) && std::isfinite(s.y) && std::isfinite(s.yaw) && std::isfinite(s.vx) &&
         std::isfinite(s.vy);
}

double wrap_angle(double a) { return std::remainder(a, 2.0 * kPi); }

// Keeps the `cap` smallest (distance, index) keys of a stream in `heap` (capacity reserved).
void push_bounded(std::vector<std::pair<double, int>>& heap, size_t cap, std::pair<double, int> key) {
  if (cap == 0) return;
  if (heap.size() < cap) {
    heap.push_back(key);
    std::push_heap(heap.begin(), heap.end());
  } else if (key < heap.front()) {
    std::pop_heap(heap.begin(), heap.end());
    heap.back() = key;
    std::push_heap(heap.begin(), heap.end());
  }
}

std::string agent_name(const Agent& a) { return "agent " + std::to_string(a.id); }

}  // namespace

Featurizer::Featurizer(const ModelConfig& cfg) : cfg_(cfg) { cfg_.validate(); }

int Featurizer::pixel_index(double x, double y) const {
  return HeatmapGeometry::from_config(cfg_).index(x, y);
}

Vec2 Featurizer::pixel_center(int index) const {
  return HeatmapGeometry::from_config(cfg_).center(index);
}

double Featurizer::max_interpolation_gap(const ModelConfig& cfg) { return 2.0 * cfg.dt; }

double Featurizer::history_needed(const ModelConfig& cfg) {
  return (cfg.hist_steps - 1) * cfg.dt + max_interpolation_gap(cfg);
}

bool Featurizer::state_at(const Agent& agent, double t, AgentState& out) const {
  const auto& h = agent.history;
  if (h.empty() || !std::isfinite(t)) return false;
  const auto by_time = [](const AgentState& s, double v) { return s.t < v; };
  const auto first = std::lower_bound(h.begin(), h.end(), t - kTimeMatchTolerance, by_time);

  // Exact match: the closest valid sample within 1 ms.
  auto best = h.end();
  auto after_window = first;
  for (; after_window != h.end() && after_window->t <= t + kTimeMatchTolerance; ++after_window)
    if (after_window->valid && (best == h.end() || std::abs(after_window->t - t) < std::abs(best->t - t)))
      best = after_window;
  if (best != h.end()) {
    out = *best;
    return true;
  }

  // Interpolation between the nearest valid samples on either side, at most one gap apart.
  const double max_gap = max_interpolation_gap(cfg_) + 1e-9;
  const AgentState* before = nullptr;
  for (auto it = first; it != h.begin();) {
    --it;
    if (it->t < t - max_gap) break;
    if (it->valid) {
      before = &*it;
      break;
    }
  }
  if (!before) return false;
  const AgentState* after = nullptr;
  for (auto it = after_window; it != h.end() && it->t <= before->t + max_gap; ++it)
    if (it->valid && it->t > t) {
      after = &*it;
      break;
    }
  if (!after) return false;
  const double u = (t - before->t) / (after->t - before->t);
  out.t = t;
  out.x = before->x + u * (after->x - before->x);
  out.y = before->y + u * (after->y - before->y);
  out.vx = before->vx + u * (after->vx - before->vx);
  out.vy = before->vy + u * (after->vy - before->vy);
  out.yaw = wrap_angle(before->yaw + u * wrap_angle(after->yaw - before->yaw));
  out.valid = true;
  return true;
}

namespace {

// Fixed-size buffers of a Features, sized once for the config's maxima.
void reserve_features(const ModelConfig& cfg, const LaneGraph& graph, Features& out) {
  const int P = cfg.lane_points, Th = cfg.hist_steps;
  if (out.lane_points.rows() != cfg.max_lanes || out.lane_points.cols() != P * kLanePointDim)
    out.lane_points.resize(cfg.max_lanes, P * kLanePointDim);
  if (cfg.lane_frame == "lane" && (out.lane_local.rows() != cfg.max_lanes || out.lane_local.cols() != P * kLanePointDim))
    out.lane_local.resize(cfg.max_lanes, P * kLanePointDim);
  if (out.agent_feats.rows() != cfg.max_agents || out.agent_feats.cols() != Th * kAgentStepDim)
    out.agent_feats.resize(cfg.max_agents, Th * kAgentStepDim);
  if (out.target_hist.size() != Th * kTargetStepDim) out.target_hist.resize(Th * kTargetStepDim);
  const size_t max_ranked = static_cast<size_t>(std::max(cfg.max_lanes, cfg.max_agents));
  if (out.scratch.ranked.capacity() < max_ranked) out.scratch.ranked.reserve(max_ranked);
  if (out.scratch.lane_of_piece.size() < graph.pieces().size()) out.scratch.lane_of_piece.resize(graph.pieces().size(), -1);
  if (out.scratch.candidates.capacity() < graph.pieces().size()) out.scratch.candidates.reserve(graph.pieces().size());
  if (out.lane_piece.capacity() < static_cast<size_t>(cfg.max_lanes)) out.lane_piece.reserve(cfg.max_lanes);
  if (out.agent_ids.capacity() < static_cast<size_t>(cfg.max_agents)) out.agent_ids.reserve(cfg.max_agents);
  // Up to 8 neighbours per lane and relation before a list grows (once).
  for (auto& r : out.relations)
    if (r.capacity() < static_cast<size_t>(cfg.max_lanes) * 8) r.reserve(static_cast<size_t>(cfg.max_lanes) * 8);
}

// The target frame and the input square around it.
struct TargetFrame {
  Pose2 pose;
  double co, si, half;
  TargetFrame(const Pose2& p, double input_range)
      : pose(p), co(std::cos(p.yaw)), si(std::sin(p.yaw)), half(0.5 * input_range) {}
  void local(double wx, double wy, double& lx, double& ly) const {
    const double dx = wx - pose.x, dy = wy - pose.y;
    lx = co * dx + si * dy;
    ly = -si * dx + co * dy;
  }
  bool inside(double lx, double ly) const { return std::abs(lx) <= half && std::abs(ly) <= half; }
};

// One lane's P points as [x*s, y*s, tx, ty, width*s] in the frame tf: lane_points (target frame)
// and piece_local_points (the piece's own frame) both come from here.
void write_lane_points(const LanePiece& piece, const TargetFrame& tf, int P, double s, float* row) {
  for (int k = 0; k < P; ++k) {
    double lx, ly;
    tf.local(piece.points(k, 0), piece.points(k, 1), lx, ly);
    const double tx = piece.tangents(k, 0), ty = piece.tangents(k, 1);
    float* v = row + k * kLanePointDim;
    v[0] = static_cast<float>(lx * s);
    v[1] = static_cast<float>(ly * s);
    v[2] = static_cast<float>(tf.co * tx + tf.si * ty);
    v[3] = static_cast<float>(-tf.si * tx + tf.co * ty);
    v[4] = static_cast<float>(piece.widths[k] * s);
  }
}

// Lanes: the pieces with a resampled point inside the square, nearest first, as lane_points.
void select_lanes(const ModelConfig& cfg, const LaneGraph& graph, const TargetFrame& tf, Features& out) {
  const int P = cfg.lane_points;
  const double s = cfg.feature_scale;
  auto& ranked = out.scratch.ranked;
  ranked.clear();
  graph.pieces_near(Vec2(tf.pose.x, tf.pose.y), tf.half * (std::abs(tf.co) + std::abs(tf.si)),
                    out.scratch.candidates);
  for (int q : out.scratch.candidates) {
    const auto& pts = graph.pieces()[q].points;
    bool inside = false;
    double best2 = std::numeric_limits<double>::infinity();
    for (int k = 0; k < P; ++k) {
      double lx, ly;
      tf.local(pts(k, 0), pts(k, 1), lx, ly);
      inside = inside || tf.inside(lx, ly);
      best2 = std::min(best2, lx * lx + ly * ly);
    }
    if (inside) push_bounded(ranked, static_cast<size_t>(cfg.max_lanes), {std::sqrt(best2), q});
  }
  std::sort_heap(ranked.begin(), ranked.end());
  out.num_lanes = static_cast<int>(ranked.size());
  out.lane_piece.clear();
  for (int l = 0; l < out.num_lanes; ++l) {
    const int q = ranked[l].second;
    out.lane_piece.push_back(q);
    write_lane_points(graph.pieces()[q], tf, P, s, out.lane_points.row(l).data());
  }
}

// Relations between the kept lanes: the graph's piece relations whose both ends were kept.
void lane_relations(const LaneGraph& graph, Features& out) {
  // A table over the map's pieces (all -1 between calls) instead of a search per relation.
  auto& lane_of = out.scratch.lane_of_piece;
  for (int l = 0; l < out.num_lanes; ++l) lane_of[out.lane_piece[l]] = l;
  for (int r = 0; r < kNumRelations; ++r) {
    auto& pairs = out.relations[r];
    pairs.clear();
    for (int dst = 0; dst < out.num_lanes; ++dst)
      for (int src_piece : graph.pieces()[out.lane_piece[dst]].relations[r]) {
        const int src = lane_of[src_piece];
        if (src >= 0) pairs.emplace_back(dst, src);
      }
  }
  for (int l = 0; l < out.num_lanes; ++l) lane_of[out.lane_piece[l]] = -1;
}

// One agent's history, sampled at t_now - (Th-1-k) dt, as agent_feats row `slot`.
void write_agent(const Featurizer& fz, const TargetFrame& tf, double t_now, const Agent& a, int slot,
                 Features& out) {
  const ModelConfig& cfg = fz.config();
  const int Th = cfg.hist_steps;
  const double s = cfg.feature_scale;
  float* row = out.agent_feats.row(slot).data();
  for (int k = 0; k < Th; ++k) {
    float* v = row + k * kAgentStepDim;
    AgentState st;
    if (fz.state_at(a, t_now - (Th - 1 - k) * cfg.dt, st) && finite(st)) {
      double lx, ly;
      tf.local(st.x, st.y, lx, ly);
      const double yaw_rel = st.yaw - tf.pose.yaw;
      v[0] = static_cast<float>(lx * s);
      v[1] = static_cast<float>(ly * s);
      v[2] = static_cast<float>(std::hypot(st.vx, st.vy) * s);
      v[3] = static_cast<float>(std::cos(yaw_rel));
      v[4] = static_cast<float>(std::sin(yaw_rel));
      v[5] = 1.0f;
    } else {
      std::fill_n(v, kAgentStepDim, 0.0f);
    }
  }
}

// Agents: the target, then the nearest others with a valid, finite state inside the square.
void select_agents(const Featurizer& fz, const TargetFrame& tf, const std::vector<Agent>& agents,
                   size_t target_index, double t_now, Features& out) {
  const ModelConfig& cfg = fz.config();
  out.agent_ids.clear();
  out.agent_ids.push_back(agents[target_index].id);
  write_agent(fz, tf, t_now, agents[target_index], 0, out);
  auto& ranked = out.scratch.ranked;
  ranked.clear();
  for (size_t j = 0; j < agents.size(); ++j) {
    if (j == target_index) continue;
    AgentState st;
    if (!fz.state_at(agents[j], t_now, st) || !finite(st)) continue;
    double lx, ly;
    tf.local(st.x, st.y, lx, ly);
    if (!tf.inside(lx, ly)) continue;
    push_bounded(ranked, static_cast<size_t>(cfg.max_agents - 1), {std::hypot(lx, ly), static_cast<int>(j)});
  }
  std::sort_heap(ranked.begin(), ranked.end());
  for (const auto& [dist, j] : ranked) {
    (void)dist;
    write_agent(fz, tf, t_now, agents[j], static_cast<int>(out.agent_ids.size()), out);
    out.agent_ids.push_back(agents[j].id);
  }
  out.num_agents = static_cast<int>(out.agent_ids.size());
}

}  // namespace

void Featurizer::featurize(const LaneGraph& graph, const std::vector<Agent>& agents, size_t target_index,
                           double t_now, Features& out, LaneLocal lane_local) const {
  const ModelConfig& cfg = cfg_;
  out.lane_local_valid = false;
  if (target_index >= agents.size())
    throw InputError("featurize: target index " + std::to_string(target_index) + " out of range (" +
                     std::to_string(agents.size()) + " agents)");
  const Agent& target = agents[target_index];
  AgentState now;
  if (!state_at(target, t_now, now))
    throw InputError(agent_name(target) + ": no valid state at t=" + std::to_string(t_now));
  if (!finite(now))
    throw InputError(agent_name(target) + ": non-finite state at t=" + std::to_string(t_now));
  if (!graph.empty() && (graph.pieces()[0].points.rows() != cfg.lane_points ||
                         graph.pieces()[0].cell_xy.rows() != cfg.raster_cells()))
    throw InputError("featurize: lane graph was built with another lane_points/raster config");

  reserve_features(cfg, graph, out);
  out.frame = Pose2{now.x, now.y, now.yaw};
  const TargetFrame tf(out.frame, cfg.input_range);
  select_lanes(cfg, graph, tf, out);
  if (cfg.lane_frame == "lane" && lane_local == LaneLocal::kFill) {
    for (int l = 0; l < out.num_lanes; ++l) piece_local_points(graph, out.lane_piece[l], out.lane_local.row(l).data());
    out.lane_local_valid = true;
  }
  lane_relations(graph, out);
  select_agents(*this, tf, agents, target_index, t_now, out);
  // Target history for trajectory completion: [x, y, valid] of agent 0.
  const int Th = cfg.hist_steps;
  for (int k = 0; k < Th; ++k) {
    out.target_hist[k * kTargetStepDim + 0] = out.agent_feats(0, k * kAgentStepDim + 0);
    out.target_hist[k * kTargetStepDim + 1] = out.agent_feats(0, k * kAgentStepDim + 1);
    out.target_hist[k * kTargetStepDim + 2] = out.agent_feats(0, k * kAgentStepDim + 5);
  }
}

void Featurizer::keep_recent_target_states(int keep, float* target_agent_row, float* target_hist) const {
  const int Th = cfg_.hist_steps;
  if (keep < 1 || keep > Th)
    throw InputError("keep_recent_target_states: keep " + std::to_string(keep) + " outside [1, " +
                     std::to_string(Th) + "]");
  std::fill_n(target_agent_row, static_cast<size_t>(Th - keep) * kAgentStepDim, 0.0f);
  std::fill_n(target_hist, static_cast<size_t>(Th - keep) * kTargetStepDim, 0.0f);
}

void Featurizer::piece_local_points(const LaneGraph& graph, int piece, float* out) const {
  if (piece < 0 || piece >= static_cast<int>(graph.pieces().size()))
    throw InputError("piece_local_points: piece " + std::to_string(piece) + " outside the " +
                     std::to_string(graph.pieces().size()) + " pieces of the lane graph");
  const LanePiece& p = graph.pieces()[piece];
  if (p.points.rows() != cfg_.lane_points)
    throw InputError("piece_local_points: lane graph was built with another lane_points");
  const Pose2 frame{p.points(0, 0), p.points(0, 1), std::atan2(p.tangents(0, 1), p.tangents(0, 0))};
  write_lane_points(p, TargetFrame(frame, cfg_.input_range), cfg_.lane_points, cfg_.feature_scale, out);
}

void Featurizer::raster_cells(const LaneGraph& graph, const Features& f, const int* lanes, int n,
                              RasterCells& out) const {
  const int cells = cfg_.raster_cells();
  const Eigen::Index rows_needed = static_cast<Eigen::Index>(std::max(n, cfg_.top_k)) * cells;
  if (out.geom.rows() < rows_needed || out.geom.cols() != kCellGeomDim) out.geom.resize(rows_needed, kCellGeomDim);
  if (out.pixel.size() < static_cast<size_t>(rows_needed)) out.pixel.resize(rows_needed);
  const HeatmapGeometry hm = HeatmapGeometry::from_config(cfg_);
  const Pose2& frame = f.frame;
  const double co = std::cos(frame.yaw), si = std::sin(frame.yaw);
  const double s = cfg_.feature_scale;
  out.num_lanes = n;
  for (int a = 0; a < n; ++a) {
    const int l = lanes[a];
    if (l < 0 || l >= f.num_lanes)
      throw InputError("raster_cells: lane " + std::to_string(l) + " out of range (" +
                       std::to_string(f.num_lanes) + " lanes)");
    const LanePiece& piece = graph.pieces()[f.lane_piece[l]];
    if (piece.cell_xy.rows() != cells)
      throw InputError("raster_cells: lane graph was built with another raster config");
    // Cells across the lane share their heading: the trigonometry is redone only when it changes.
    double last_heading = std::numeric_limits<double>::quiet_NaN();
    float hc = 0, hs = 0;
    for (int c = 0; c < cells; ++c) {
      const Eigen::Index row = static_cast<Eigen::Index>(a) * cells + c;
      const double dx = piece.cell_xy(c, 0) - frame.x, dy = piece.cell_xy(c, 1) - frame.y;
      const double lx = co * dx + si * dy, ly = -si * dx + co * dy;
      if (!(piece.cell_heading[c] == last_heading)) {
        last_heading = piece.cell_heading[c];
        hc = static_cast<float>(std::cos(last_heading - frame.yaw));
        hs = static_cast<float>(std::sin(last_heading - frame.yaw));
      }
      float* g = out.geom.row(row).data();
      g[0] = static_cast<float>(lx * s);
      g[1] = static_cast<float>(ly * s);
      g[2] = hc;
      g[3] = hs;
      g[4] = static_cast<float>(piece.cell_curvature[c]);
      g[5] = piece.cell_occupancy[c];
      out.pixel[row] = hm.index(lx, ly);
    }
  }
}

}  // namespace gohome
