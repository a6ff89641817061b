#pragma once
// The GOHOME network in Eigen (docs/architecture.md, "Layers" and "Forward").
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "gohome/config.hpp"
#include "gohome/featurizer.hpp"
#include "gohome/heatmap.hpp"
#include "gohome/sampler.hpp"
#include "gohome/weights.hpp"

namespace gohome {

// Buffers of one forward pass, allocated once for the config's maxima and reused. Public so that
// tests and the parity check can read intermediate activations. Matrices keep their maximum row
// count (max_lanes, max_agents, top_k*raster_cells): only the first L, N or k*h*w rows of the
// last forward() are valid. Copies of a Workspace share its scratch: use one per thread.
struct Workspace {
  RowMatrixXf lane_enc;   // (L, C) after LaneEncoder
  RowMatrixXf graph1;     // (L, C) after GraphEncoder1
  RowMatrixXf agent_enc;  // (N, C) after TrajEncoder
  RowMatrixXf agents;     // (N, C) after Lanes2Agents and Agents2Agents
  RowMatrixXf graph2;     // (L, C) after Ego2Agents and GraphEncoder2
  Eigen::VectorXf lane_scores;  // (L)
  std::vector<int> top_lanes;   // (k) lane indices, by descending score
  RasterCells cells;            // geometry of the top-k lanes (the caller's, see Model::heatmap)
  RowMatrixXf cell_feats;       // (k*h*w, Rc) R_features
  RowMatrixXf cell_prob;        // (k*h*w, 1)
  Heatmap heatmap;
  struct Scratch;               // private buffers of the implementation
  std::shared_ptr<Scratch> scratch;
};

class Model {
 public:
  // Checks every tensor against expected_tensors(file.config()).
  explicit Model(const WeightsFile& file);
  // Random weights of the right shapes (benchmarks, tests before training).
  static std::map<std::string, Tensor> random_tensors(const ModelConfig& cfg, unsigned seed);

  const ModelConfig& config() const { return cfg_; }
  // lane_frame "lane": the lane encoder's output depends on the map only, so it can be computed
  // once per map for every piece (rows by piece index) and handed to rank().
  bool encodes_lanes_per_map() const { return cfg_.lane_frame == "lane"; }
  // The lane encoder over every piece of graph, each in its own frame: out (pieces, C). Once per
  // map (allocates). ConfigError for a lane_frame "target" model.
  void encode_pieces(const LaneGraph& graph, RowMatrixXf& out) const;
  // The forward in two steps, with the lanes' raster cells computed in between by the caller
  // (Featurizer::raster_cells of ws.top_lanes), so that the network never sees the map:
  // rank: encoders, graph, lane scores and the top-k lanes (fills ws up to top_lanes).
  // piece_encodings: encode_pieces() of the graph f was featurized on (lane_frame "lane"); null
  // encodes f.lane_local instead (the same values, per target). Ignored for lane_frame "target".
  void rank(const Features& f, Workspace& ws, const RowMatrixXf* piece_encodings = nullptr) const;
  // heatmap: the rasters of the ranked lanes, the image connection, the cell head and the
  // heatmap (fills cell_feats, cell_prob, heatmap). cells: the cells of ws.top_lanes, in that
  // order; ws must hold the rank() of the same features.
  void heatmap(const RasterCells& cells, Workspace& ws) const;
  // Trajectory completion for end points (target frame): out (n, future_steps) points, target frame.
  void complete(const Features& f, const std::vector<EndPoint>& ends, int n,
                std::vector<Eigen::MatrixX2d>& out) const;

 private:
  struct Impl;
  ModelConfig cfg_;
  std::shared_ptr<const Impl> impl_;
};

}  // namespace gohome
