#pragma once
// The single implementation of "scene to model inputs" (docs/architecture.md, "Features").
// Training calls it through the Python bindings; the predictor calls it directly.
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "gohome/config.hpp"
#include "gohome/lane_graph.hpp"
#include "gohome/scene.hpp"

namespace gohome {

using RowMatrixXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// A track sample this close to a requested time (s) is taken as is, without interpolation.
inline constexpr double kTimeMatchTolerance = 1e-3;

struct Features {
  Pose2 frame;  // target frame in the world
  int num_lanes = 0;
  int num_agents = 0;
  RowMatrixXf lane_points;   // (max_lanes, lane_points*5); rows >= num_lanes unused
  // lane_frame "lane" only (else empty): the same lanes each in its own frame (piece_local_points),
  // written unless featurize() was told LaneLocal::kSkip; lane_local_valid says whether it was.
  RowMatrixXf lane_local;
  bool lane_local_valid = false;
  std::vector<int> lane_piece;  // (num_lanes) index into LaneGraph::pieces()
  std::array<std::vector<std::pair<int, int>>, kNumRelations> relations;  // (dst, src)
  RowMatrixXf agent_feats;   // (max_agents, hist_steps*6)
  std::vector<int64_t> agent_ids;  // (num_agents), [0] is the target
  Eigen::VectorXf target_hist;     // (hist_steps*3)

  // Working buffers of Featurizer::featurize, kept here so that repeated calls do not allocate.
  struct Scratch {
    std::vector<int> candidates;                  // pieces near the target
    std::vector<std::pair<double, int>> ranked;   // (distance, index), bounded heap
    std::vector<int> lane_of_piece;               // (pieces) a piece's lane slot, -1 if not kept
  } scratch;
};

struct RasterCells {
  int num_lanes = 0;
  RowMatrixXf geom;            // (max rows, 6): row = lane_slot*raster_cells + cell
  std::vector<int32_t> pixel;  // same rows; -1 outside the heatmap
};

// Whether featurize() writes Features::lane_local (lane_frame "lane"). A caller that encodes the
// map's pieces once (Model::encode_pieces, as the Predictor does) does not read it.
enum class LaneLocal { kFill, kSkip };

class Featurizer {
 public:
  explicit Featurizer(const ModelConfig& cfg);
  const ModelConfig& config() const { return cfg_; }

  // Allocates the fixed-size buffers of `out` once (first call); later calls reuse them.
  // Throws InputError if target_index is out of range, or the target has no valid state at t_now,
  // or that state is not finite. Other agents with a non-finite state are left out.
  // Lanes and agents are ordered by distance, ties to the lower piece (agent) index.
  void featurize(const LaneGraph& graph, const std::vector<Agent>& agents, size_t target_index,
                 double t_now, Features& out, LaneLocal lane_local = LaneLocal::kFill) const;
  // Raster cell geometry for lanes lanes[0..n) (indices into Features lanes, not pieces).
  // Buffers are sized for max(n, top_k) lanes once. Throws InputError on a lane out of range.
  void raster_cells(const LaneGraph& graph, const Features& f, const int* lanes, int n,
                    RasterCells& out) const;
  // One piece's lane_points row in the piece's own frame (origin at its first point, x along its
  // first tangent): lane_points of a target whose pose is that point and heading, a function of
  // the map only, so it can be computed once per map. out: lane_points * 5 floats. Throws
  // InputError on a piece out of range.
  void piece_local_points(const LaneGraph& graph, int piece, float* out) const;
  // Training augmentation for young tracks: the features as if the target's track had begun
  // keep - 1 steps before t_now (keep in [1, hist_steps]). Its older steps are cleared in row 0
  // of agent_feats and in target_hist, as featurize() writes states it cannot find; the lanes and
  // the other agents do not depend on the target's history. Throws InputError on keep out of range.
  void keep_recent_target_states(int keep, float* target_agent_row, float* target_hist) const;
  void keep_recent_target_states(int keep, Features& f) const {
    keep_recent_target_states(keep, f.agent_feats.row(0).data(), f.target_hist.data());
  }
  // Heatmap pixel index of a target-frame point, -1 outside.
  int pixel_index(double x, double y) const;
  Vec2 pixel_center(int index) const;  // target frame
  // The agent's state at time t (interpolated as in the spec); false if not available.
  // A valid sample within 1 ms is returned as is (the closest one); otherwise the nearest valid
  // samples before and after t, at most max_interpolation_gap() apart, are interpolated (yaw on
  // the shorter arc). history must be sorted by t.
  bool state_at(const Agent& agent, double t, AgentState& out) const;
  // Widest gap between two samples that state_at() interpolates across (s): 2*dt.
  static double max_interpolation_gap(const ModelConfig& cfg);
  // How much history before t_now featurize() can read (s): the history steps plus one
  // interpolation gap before the first. Track buffers keep at least this much.
  static double history_needed(const ModelConfig& cfg);

 private:
  ModelConfig cfg_;
};

}  // namespace gohome
